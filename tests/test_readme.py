"""The README's set-up commands are the ones CI runs; its lists are the package's."""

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


def test_the_readme_lists_every_built_in_arena_and_no_other():
    from swarm_abm.arena import list_builtin_arenas

    text = (ROOT / "README.md").read_text()
    sentence = re.search(r"`swarm-abm arenas` lists the built-ins:(.*?)\. ", text, flags=re.S)
    assert sentence, "the Arenas section's list of built-ins"
    assert sorted(re.findall(r"`([^`]+)`", sentence.group(1))) == sorted(list_builtin_arenas())


def test_the_readme_command_table_has_a_row_for_every_subcommand_and_no_other():
    from swarm_abm.cli import _build_parser

    parser = _build_parser()
    (sub,) = [a for a in parser._actions if a.dest == "command"]
    text = (ROOT / "README.md").read_text()
    table = text.split("## Commands", 1)[1].split("\n\n", 2)[1]
    rows = re.findall(r"^\| `swarm-abm ([a-z]+)", table, flags=re.M)
    assert sorted(rows) == sorted(sub.choices)
