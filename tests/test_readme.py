"""The README's set-up commands are the ones CI runs."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def first_blocks(n):
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```bash\n(.*?)\n```", text, flags=re.S)[:n]


def test_readme_opens_with_an_install_and_run_command_and_an_install_and_test_command():
    run, test = first_blocks(2)
    assert "pip install" in run and run.endswith("swarm-abm run")
    assert "pip install" in test and "pytest" in test


def test_ci_runs_the_readme_test_command_verbatim():
    ci = (ROOT / ".ci" / "run").read_text()
    command = re.search(r"^TEST_COMMAND='(.*)'$", ci, flags=re.M).group(1)
    assert command == first_blocks(2)[1]
