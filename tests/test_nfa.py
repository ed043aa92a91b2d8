"""swarm-abm nfa: the diagram shows every state and transition of the executed graph."""

import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
from matplotlib.colors import to_rgba
from PIL import Image

from swarm_abm.cli import main
from swarm_abm.drawing import make_model, state_label
from swarm_abm.nfa import draw_state_machine, transitions
from swarm_abm.statemachine import when

SVG = "{http://www.w3.org/2000/svg}"


def svg_groups(path):
    """Text of every <g id=...> group of the SVG."""
    root = ET.parse(path).getroot()
    groups = {}
    for g in root.iter(f"{SVG}g"):
        texts = [" ".join(t.itertext()).strip() for t in g.iter(f"{SVG}text")]
        if g.get("id"):
            groups[g.get("id")] = " ".join(t for t in texts if t)
    return groups


def test_the_svg_has_every_state_and_every_transition_label(tmp_path):
    out = tmp_path / "nfa.svg"
    assert main(["nfa", "--out", str(out)]) == 0
    graph = make_model(robots=3, boxes=0, ticks=1).machine.graph
    groups = svg_groups(out)
    assert len(graph.nodes) == 6
    for state in graph.nodes:
        assert groups[f"state-{state}"] == state_label(state)
    labels = [groups[g] for g in groups if g.startswith("rule-")]
    assert sorted(labels) == sorted(label for _, _, label in transitions(graph))
    assert len(labels) == graph.number_of_edges() == 8
    for expected in (
        "P1 = f(t)",
        "P3 = 0.001",
        "P4 = f(t)/tanh(n/λ)/(λκ)",
        "t >= 20",
        "t >= 100",
        "neighbours >= 2",
        "in base",
    ):
        assert expected in labels
    assert "near landmark" in labels  # the study's join rule, the default


def test_nfa_builds_no_swarm_so_it_warns_of_no_cluster_larger_than_one(tmp_path, capsys):
    out = tmp_path / "nfa.svg"
    assert main(["nfa", "--out", str(out)]) == 0
    assert main(["nfa", "--cluster-size", "40", "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "warning" not in captured.err and "larger than the swarm" not in captured.err
    assert captured.out.count("wrote") == 2


def test_the_drawn_graph_is_the_one_a_model_executes():
    from swarm_abm.composition import load_composition

    composition = load_composition()
    params = composition.controller_params(join="formula", cluster_size=5)
    graph = composition.state_machine(params)
    model = make_model(robots=5, cluster_size=5, join="formula", boxes=0, ticks=1)
    assert list(graph.nodes) == list(model.machine.graph.nodes)
    assert transitions(graph) == transitions(model.machine.graph)


def test_join_and_cluster_size_are_drawn_as_they_run(tmp_path):
    out = tmp_path / "nfa.svg"
    assert main(["nfa", "--join", "always", "--cluster-size", "5", "--out", str(out)]) == 0
    labels = set(svg_groups(out).values())
    assert "near landmark" in labels and "neighbours >= 4" in labels
    assert not any("P2" in label for label in labels)


def test_a_controller_file_is_drawn_as_it_would_run(tmp_path):
    from importlib import resources

    study = resources.files("swarm_abm.behaviours").joinpath("study.toml").read_text()
    controller = tmp_path / "mine.toml"
    assert "\ncluster_size = 3\n" in study
    controller.write_text(study.replace("\ncluster_size = 3\n", "\ncluster_size = 6\n"))
    out = tmp_path / "nfa.svg"
    assert main(["nfa", "--controller", str(controller), "--out", str(out)]) == 0
    labels = set(svg_groups(out).values())
    assert "neighbours >= 5" in labels and "near landmark" in labels
    # --join on the command line overrides the file's
    assert (
        main(["nfa", "--controller", str(controller), "--join", "formula", "--out", str(out)]) == 0
    )
    assert any(t.startswith("near landmark, P2") for t in svg_groups(out).values())


def test_an_edge_added_to_the_graph_is_drawn(tmp_path):
    graph = make_model(robots=3, boxes=0, ticks=1).machine.graph.copy()
    graph.add_edge("returning", "exploring", rule=when("lost"), order=99)
    graph.add_edge(
        "exploring", "resting", rule=when("tired"), order=100
    )  # the reverse of resting -> exploring: drawn curved
    draw_state_machine(graph, tmp_path / "g.svg")
    labels = [t for g, t in svg_groups(tmp_path / "g.svg").items() if g.startswith("rule-")]
    assert "lost" in labels and "tired" in labels and len(labels) == 10


def test_the_png_colours_the_states_as_the_robots_leds(tmp_path):
    out = tmp_path / "nfa.png"
    assert main(["nfa", "--out", str(out)]) == 0
    rgb = np.asarray(Image.open(out).convert("RGB")).astype(int)
    leds = make_model(robots=3, boxes=0, ticks=1).machine.leds
    for led in leds:
        want = np.round(np.asarray(to_rgba(led)[:3]) * 255)
        assert (np.abs(rgb - want).max(axis=-1) <= 3).sum() > 2000, led


def test_bad_output_suffix_is_one_line_and_exit_2(tmp_path):
    res = subprocess.run(
        [sys.executable, "-m", "swarm_abm.cli", "nfa", "--out", "nfa.pdf"],  # before any model
        capture_output=True,
        text=True,
        cwd=tmp_path,
    )
    assert res.returncode == 2
    assert res.stderr.strip().startswith("swarm-abm: error: --out")
    assert ".png or .svg" in res.stderr and "Traceback" not in res.stderr
