"""The example notebooks run top to bottom, without Jupyter (stdlib json + exec)."""

import json
import traceback
from pathlib import Path

import matplotlib
import pytest

from swarm_abm.registry import REGISTRY

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
MAX_BYTES = 1_500_000


def read_notebook(path):
    path = Path(path)
    name = path.name
    nb = json.loads(path.read_text(encoding="utf-8"))
    assert nb["nbformat"] == 4, f"{name}: nbformat {nb['nbformat']}, expected 4"
    kinds = [cell["cell_type"] for cell in nb["cells"]]
    assert "markdown" in kinds and "code" in kinds, f"{name}: cell types {set(kinds)}"
    return nb


def source(cell):
    text = cell["source"]
    return "".join(text) if isinstance(text, list) else text


def run_notebook(path, cwd, monkeypatch):
    """Execute the code cells of a notebook in order in one namespace; return the namespace.

    IPython magics (lines starting with %) are skipped; figures use the Agg backend;
    matplotlib settings the notebook changes are restored afterwards.
    """
    nb = read_notebook(path)
    name = Path(path).name
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    monkeypatch.chdir(cwd)
    namespace = {"__name__": "__main__"}
    try:
        with matplotlib.rc_context():
            for number, cell in enumerate(nb["cells"]):
                if cell["cell_type"] != "code":
                    continue
                lines = [ln for ln in source(cell).splitlines() if not ln.lstrip().startswith("%")]
                code = compile("\n".join(lines), f"{name}, cell {number}", "exec")
                try:
                    exec(code, namespace)
                except Exception as err:  # noqa: BLE001 - report which cell failed
                    pytest.fail(
                        f"{name}: cell {number} raised {type(err).__name__}: {err}\n"
                        f"{traceback.format_exc()}"
                    )
    finally:
        plt.close("all")
    return namespace


def test_analysis_notebook_runs_top_to_bottom(tmp_path, monkeypatch):
    ns = run_notebook(NOTEBOOKS / "analysis.ipynb", tmp_path, monkeypatch)
    model = ns["model"]
    assert model.steps == model.horizon
    assert len(ns["ticks"]) == model.horizon + 1
    assert set(ns["runs"]["join"]) == {"formula", "always"}
    assert set(ns["summaries"]) == {"formula", "always"}
    assert list(tmp_path.iterdir()) == []  # it writes no files


def test_plugin_notebook_runs_top_to_bottom_and_leaves_the_registry_as_it_was(
    tmp_path, monkeypatch
):
    before = set(REGISTRY.names())
    try:
        ns = run_notebook(NOTEBOOKS / "plugin_authoring.ipynb", tmp_path, monkeypatch)
    finally:
        # whatever the notebook registered, even if a cell failed before it cleaned up
        for name in {*REGISTRY.names(), "notebook_spiral", "notebook_weave"} - before:
            REGISTRY.unregister(name)
    assert set(REGISTRY.names()) == before
    assert ns["NotebookSpiral"].name == "notebook_spiral"  # "spiral" is the example plugin's
    assert set(ns["frame"]["variant"]) == {"notebook_spiral", "ballistic"}
    assert ns["result"].complete
    assert list(tmp_path.iterdir()) == []


def test_study_notebook_runs_a_sweep_reads_the_store_and_draws_the_report(tmp_path, monkeypatch):
    ns = run_notebook(NOTEBOOKS / "study.ipynb", tmp_path, monkeypatch)
    assert ns["outcome"].succeeded == 16 and ns["outcome"].failed == 0
    assert ns["again"].skipped == 16 and ns["again"].succeeded == 0  # resumed: nothing to run
    assert len(ns["frame"]) == 16 and ns["frame"]["run_key"].is_unique
    assert len(ns["report"].table) == 8 and "worst-case goodness" in ns["report"].markdown
    assert list(tmp_path.iterdir()) == []  # the store was in a temporary folder


def test_tuning_notebook_tunes_writes_a_controller_and_tests_it_on_fresh_seeds(
    tmp_path, monkeypatch
):
    pytest.importorskip("optuna")
    ns = run_notebook(NOTEBOOKS / "tuning.ipynb", tmp_path, monkeypatch)
    assert ns["result"].runs_spent == 90 and (ns["result"].trials["race"] == "pruned").any()
    assert ns["result"].test.loc[0, "pairs"] == 10 and len(ns["rows"]) == 90 + 20
    assert list(tmp_path.iterdir()) == []  # the tuning was in a temporary folder


@pytest.mark.parametrize(
    "name", ["analysis.ipynb", "plugin_authoring.ipynb", "study.ipynb", "tuning.ipynb"]
)
def test_notebook_is_saved_with_its_figures_and_no_errors(name):
    nb = read_notebook(NOTEBOOKS / name)
    outputs = [out for cell in nb["cells"] if cell["cell_type"] == "code"
               for out in cell.get("outputs", [])]  # fmt: skip
    assert not [out for out in outputs if out["output_type"] == "error"]
    assert any("image/png" in out.get("data", {}) for out in outputs), "no saved figures"
    assert (NOTEBOOKS / name).stat().st_size < MAX_BYTES


def test_a_cell_that_raises_fails_the_notebook_run(tmp_path, monkeypatch):
    cells = [{"cell_type": "markdown", "metadata": {}, "source": ["# broken"]},
             {"cell_type": "code", "metadata": {}, "outputs": [], "execution_count": None,
              "source": ["%matplotlib inline\n", "x = 1\n"]},
             {"cell_type": "code", "metadata": {}, "outputs": [], "execution_count": None,
              "source": "y = x / 0"}]  # fmt: skip
    path = tmp_path / "broken.ipynb"
    path.write_text(json.dumps({"nbformat": 4, "nbformat_minor": 5, "metadata": {},
                                "cells": cells}))  # fmt: skip
    with pytest.raises(pytest.fail.Exception, match="cell 2 raised ZeroDivisionError"):
        run_notebook(path, tmp_path, monkeypatch)
