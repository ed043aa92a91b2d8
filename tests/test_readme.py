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


def test_ci_runs_both_readme_commands_verbatim_one_after_the_other():
    ci = (ROOT / ".ci" / "run").read_text()
    run = re.search(r"^RUN_COMMAND='(.*)'$", ci, flags=re.M).group(1)
    test = re.search(r"^TEST_COMMAND='(.*)'$", ci, flags=re.M).group(1)
    assert [run, test] == first_blocks(2)
    assert ci.index('bash -c "$RUN_COMMAND"') < ci.index('run_suite "$TEST_COMMAND"')
    assert ci.index('run_suite "$TEST_COMMAND"') < ci.index("swarm-abm --help")


def test_python_examples_in_the_readme_run():
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)\n```", text, flags=re.S)
    assert blocks
    from swarm_abm import registry

    shorter = {"robots=40": "robots=10", "rng=42,": "rng=42, ticks=100,"}
    try:
        for block in blocks:
            for long, short in shorter.items():  # same code, a shorter run
                block = block.replace(long, short)
            exec(compile(block, "README.md", "exec"), {})
    finally:
        registry.REGISTRY.unregister("outward_spiral")
