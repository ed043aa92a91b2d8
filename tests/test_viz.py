"""The picture of a run and the browser app, rendered headless (no browser, no server)."""

import importlib.util
import io
import os

import numpy as np
import pytest
from malformed import STUDY_STATES
from matplotlib.colors import to_rgba
from PIL import Image

from swarm_abm import drawing
from swarm_abm.cli import main
from swarm_abm.drawing import arena_figure, make_model

try:
    import ipyvuetify as v
    import ipywidgets
    import solara

    from swarm_abm import app
except ImportError:  # the viz extra is not installed
    solara = None

needs_app = pytest.mark.skipif(solara is None, reason="the app needs the viz extra: "
                               "pip install -e '.[viz]'")  # fmt: skip


def pixel(painter, rgba, xy):
    """The RGB colour at data point ``xy`` in a rendered frame."""
    x, y = painter.ax.transData.transform(xy)
    height = rgba.shape[0]
    return rgba[int(round(height - y)), int(round(x)), :3]


def close(rgb, colour, tol=12):
    want = np.round(np.asarray(to_rgba(colour)[:3]) * 255)
    return np.abs(rgb.astype(int) - want).max() <= tol


def count_colour(png_or_rgb, colour, tol=6):
    rgb = png_or_rgb
    if isinstance(rgb, bytes | memoryview):
        rgb = np.asarray(Image.open(io.BytesIO(bytes(rgb))).convert("RGB"))
    want = np.round(np.asarray(to_rgba(colour)[:3]) * 255)
    return int((np.abs(rgb[..., :3].astype(int) - want).max(axis=-1) <= tol).sum())


# -- the picture -------------------------------------------------------------------


def test_robots_are_drawn_in_their_states_led_colour_where_they_are():
    model = make_model(robots=6, boxes=0, ticks=10, seed=2)
    names = list(model.machine.names)
    xy = np.array([[-1.2, -1.2], [-0.6, -1.2], [0.0, -1.2], [0.6, -1.2], [1.2, -1.2],
                   [1.2, -0.4]])  # fmt: skip
    model.place(xy, np.zeros(6), names)
    fig, painter = arena_figure(model, height_px=480)
    rgba = painter.render()
    for (x, y), name in zip(xy, names, strict=True):
        led = model.machine.leds[model.machine.code[name]]
        # left of the centre: the heading mark points right (+x)
        assert close(pixel(painter, rgba, (x - 0.04, y)), led), name


def lab(colour) -> np.ndarray:
    """CIE L*a*b* (D65) of a Matplotlib colour: distances there are what the eye sees."""
    rgb = np.asarray(to_rgba(colour)[:3])
    linear = np.where(rgb <= 0.04045, rgb / 12.92, ((rgb + 0.055) / 1.055) ** 2.4)
    to_xyz = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722],
                       [0.0193, 0.1192, 0.9505]])  # fmt: skip
    xyz = to_xyz @ linear / np.array([0.9505, 1.0, 1.089])
    f = np.where(xyz > 0.008856, np.cbrt(xyz), 7.787 * xyz + 16 / 116)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


def test_every_landmark_colour_differs_from_every_state_colour():
    model = make_model(robots=2, boxes=0, ticks=10, seed=1)
    states = {drawing.state_label(n): c for n, c in zip(model.machine.names, model.machine.leds,
                                                        strict=True)}  # fmt: skip
    landmarks = {"landmark": drawing.UNEXPLORED, "landmark, explored": drawing.EXPLORED}
    # Delta E 76 of 30 or more: colours no one takes for one another at a glance
    for lm, lm_colour in landmarks.items():
        for state, led in states.items():
            distance = np.linalg.norm(lab(lm_colour) - lab(drawing.led_colour(led)))
            assert distance >= 30, f"{lm} ({lm_colour}) looks like {state} ({led}): {distance:.0f}"
    assert np.linalg.norm(lab(drawing.UNEXPLORED) - lab(drawing.EXPLORED)) >= 30


def test_landmarks_change_colour_when_explored():
    model = make_model(robots=2, boxes=0, ticks=10, seed=2)
    fig, painter = arena_figure(model)
    lm = model.layout.landmarks[0]
    assert close(pixel(painter, painter.render(), lm), drawing.UNEXPLORED)
    model.landmark_explored[0] = True
    assert close(pixel(painter, painter.render(), lm), drawing.EXPLORED)
    assert close(pixel(painter, painter.render(), model.layout.landmarks[1]), drawing.UNEXPLORED)


def test_boxes_walls_and_base_stay_drawn_after_steps():
    model = make_model(robots=10, boxes=10, ticks=50, seed=4)
    fig, painter = arena_figure(model)
    first = np.array(painter.render())
    boxes, walls = count_colour(first, drawing.OBSTACLE), count_colour(first, drawing.WALL)
    assert boxes > 500 and walls > 2000
    for _ in range(20):
        model.step()
    later = np.array(painter.render())
    assert not np.array_equal(first, later)  # the robots moved
    assert count_colour(later, drawing.OBSTACLE) > 0.8 * boxes
    assert count_colour(later, drawing.WALL) > 0.95 * walls


def test_ranges_are_drawn_only_when_asked():
    model = make_model(robots=3, boxes=0, ticks=10, seed=1)
    plain = arena_figure(model)[1]
    ranged = arena_figure(model, ranges=True)[1]
    assert plain.ranges == [] and len(ranged.ranges) == 2
    widths = [coll.get_widths()[0] / 2 for coll in ranged.ranges]  # diameters
    spec = model.robot
    assert np.allclose(sorted(widths), [spec.radius + spec.proximity.range, spec.rab.range])


def test_the_legend_names_every_state():
    model = make_model(robots=2, boxes=0, ticks=10, seed=1)
    painter = arena_figure(model)[1]
    labels = [t.get_text() for t in painter.ax.get_legend().get_texts()]
    for name in model.machine.names:
        assert drawing.state_label(name) in labels


# -- the app -----------------------------------------------------------------------


@pytest.fixture
def rendered():
    @solara.component
    def Wrapped():
        # the sidebar (controls, Step, Reset) is only rendered inside an app layout
        with solara.AppLayout():
            app.Page()

    box, rc = solara.render(Wrapped(), handle_error=False)
    yield rc
    rc.close()


def type_seed(rc, text):
    field = rc.find(v.TextField, label="seed (whole number)").widget
    field.v_model = text
    field.fire_event("keyup.enter", None)  # the text field commits on Enter or focus-out


def status(rc):
    return rc.find(v.Html, class_="swarm-status").widget.children[0]


def images(rc):
    return {cls: bytes(rc.find(ipywidgets.Image, _dom_classes=("solara-image", cls)).widget.value)
            for cls in ("swarm-arena-image", "swarm-plot-image")}  # fmt: skip


@needs_app
def test_the_app_renders_and_steps(rendered):
    rc = rendered
    assert status(rc).startswith("tick 0 · 30 robots")
    before = images(rc)
    step = rc.find(v.Btn, children=["Step"])
    for _ in range(3):
        step.widget.click()
    assert status(rc).startswith(f"tick {3 * app.TICKS_PER_STEP} ")
    after = images(rc)
    assert after["swarm-arena-image"] != before["swarm-arena-image"]
    assert after["swarm-plot-image"] != before["swarm-plot-image"]
    # the boxes are still there after the steps (Mesa's own renderer drops them)
    assert count_colour(after["swarm-arena-image"], drawing.OBSTACLE) > 300


@needs_app
def test_a_step_advances_as_many_ticks_as_the_ticks_per_step_slider_says(rendered):
    rc = rendered
    rc.find(v.Slider, label="ticks per step").widget.v_model = 1
    rc.find(v.Btn, children=["Step"]).widget.click()
    assert status(rc).startswith("tick 1 ")


@needs_app
def test_every_slider_shows_its_number(rendered):
    sliders = rendered.find(v.Slider).widgets
    labels = {s.label for s in sliders}
    assert {"ticks per step", "robots", "cluster size N", "boxes"} <= labels
    # Vuetify's default (True) shows the number only while the thumb is dragged
    assert all(s.thumb_label == "always" for s in sliders), labels


@needs_app
def test_the_app_has_no_page_tabs_and_no_use_threads_box(rendered):
    rc = rendered
    assert not rc.find(v.Tab).widgets and not rc.find(v.Tabs).widgets
    assert not rc.find(v.Checkbox, label="Use Threads").widgets
    assert not rc.find(v.Slider, label="Play Interval (ms)").widgets
    assert [c.label for c in rc.find(v.Checkbox).widgets] == ["show proximity and RAB ranges"]


@needs_app
def test_the_app_says_when_the_run_has_finished_and_reset_starts_anew(monkeypatch):
    import json

    monkeypatch.setenv(app.CONTROLS_ENV, json.dumps({"ticks": 120, "robots": 8}))

    @solara.component
    def Wrapped():
        with solara.AppLayout():
            app.Page()

    box, rc = solara.render(Wrapped(), handle_error=False)
    try:
        step = rc.find(v.Btn, children=["Step"])
        for _ in range(2):
            step.widget.click()
        assert not rc.find(class_="swarm-finished").widgets
        step.widget.click()  # asks for ticks 101 to 150: the run stops at its horizon
        assert status(rc).startswith("tick 120 ")
        rc.find(class_="swarm-finished").assert_single()
        assert "finished at tick 120" in str(rc.find(v.Alert).widget.children)
        assert step.widget.disabled and rc.find(v.Btn, children=["▶"]).widget.disabled
        rc.find(v.Btn, children=["Reset"]).widget.click()
        assert status(rc).startswith("tick 0 ") and not rc.find(class_="swarm-finished").widgets
        assert not step.widget.disabled
    finally:
        rc.close()


@needs_app
def test_the_plots_leave_room_for_every_tick_label():
    model = app.SwarmApp(robots=6, boxes=0, seed=1, ticks=3000)
    painter = app.PlotPainter(model.swarm)
    while model.running:  # the last label, "3000", is the widest
        model.step()
    painter.png()  # draws the figure
    renderer = painter.fig.canvas.get_renderer()
    figure = painter.fig.bbox
    for ax in (painter.ax_e, painter.ax_s):
        labels = [t for t in ax.get_xticklabels() + ax.get_yticklabels() if t.get_text()]
        for text in [*labels, ax.xaxis.label, ax.yaxis.label]:
            box = text.get_window_extent(renderer)
            assert figure.x0 <= box.x0 and box.x1 <= figure.x1, text.get_text()
            assert figure.y0 <= box.y0 and box.y1 <= figure.y1, text.get_text()
    assert "3000" in [t.get_text() for t in painter.ax_s.get_xticklabels()]


@needs_app
def test_reset_rebuilds_the_run_from_the_controls(rendered):
    rc = rendered
    rc.find(v.Btn, children=["Step"]).widget.click()
    rc.find(v.Slider, label="robots").widget.v_model = 12
    type_seed(rc, "5")
    rc.find(v.Btn, children=["Reset"]).widget.click()
    assert status(rc).startswith("tick 0 · 12 robots")
    first = images(rc)["swarm-arena-image"]
    type_seed(rc, "6")
    rc.find(v.Btn, children=["Reset"]).widget.click()
    assert images(rc)["swarm-arena-image"] != first  # another seed, another layout


@needs_app
def test_a_seed_that_is_not_a_number_is_shown_as_an_error(rendered):
    rc = rendered
    type_seed(rc, "seven")
    rc.find(v.Btn, children=["Reset"]).widget.click()
    text = str(rc.find(v.Alert).widget.children)
    assert "seed" in text and "seven" in text and "whole number" in text


@needs_app
def test_controls_come_from_the_runs_keyword_arguments():
    from swarm_abm import registry
    from swarm_abm.arena import list_builtin_arenas
    from swarm_abm.controller import JOIN_RULES

    params = app.model_params({"robots": 40, "join": "always", "seed": 9})
    walks = {s.name for s in registry.available() if s.kind == "walk"}
    assert walks <= set(params["walk"]["values"]) and "ballistic" in walks
    assert set(list_builtin_arenas()) <= set(params["arena"]["values"])
    assert params["join"]["values"] == list(JOIN_RULES) and params["join"]["value"] == "always"
    assert params["robots"]["value"] == 40 and params["seed"]["value"] == "9"
    model = app.SwarmApp(**app.first_values(params))  # what Reset does
    assert model.swarm.seed == 9 and isinstance(model.swarm.seed, int)
    assert model.swarm.n_robots == 40 and model.swarm.params.join == "always"


@needs_app
def test_plugin_walks_can_be_chosen():
    if importlib.util.find_spec("swarm_abm_example") is None:
        pytest.skip("the example plugin is not installed: pip install ./tests/plugin_example")
    assert {"spiral", "zigzag"} <= set(app.model_params()["walk"]["values"])
    model = app.SwarmApp(walk="zigzag", robots=4, boxes=0, seed=1)
    model.step()
    assert model.swarm.steps == 1


@needs_app
def test_the_app_module_is_a_solara_app():
    assert app.page is app.Page


def test_viz_without_solara_says_how_to_install_it(monkeypatch, capsys):
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == "solara" else real(name, *a)
    )
    assert main(["viz"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("swarm-abm: error:") and "\n" not in err
    assert "pip install 'swarm-abm[viz]'" in err


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["--arena", "nope"], "unknown built-in arena"),
        (["--walk", "nowhere"], "nowhere"),
        (["--port", "-1"], "--port"),
        (["--join", "sometimes"], "--join"),
        (["--robots", "500"], "placed only"),  # as run refuses it, before the server starts
    ],
)
def test_viz_bad_input_is_one_line_and_exit_2(args, expected, capsys):
    try:
        status = main(["viz", *args])
    except SystemExit as stop:  # argparse's errors
        status = stop.code
    assert status == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("swarm-abm: error:") and expected in lines[0]


@pytest.mark.parametrize("port", ["80000", "65536", "-1", "8.5", "http"])
def test_a_port_outside_0_to_65535_is_one_line_naming_it_and_exit_2(port, capsys):
    with pytest.raises(SystemExit) as stop:
        main(["viz", "--port", port])
    assert stop.value.code == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("swarm-abm: error: argument --port:")
    assert f"got '{port}'" in lines[0] and "from 0 to 65535" in lines[0]


def test_viz_on_a_busy_port_is_one_line_and_exit_2(capsys):
    import socket

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert main(["viz", "--port", str(port)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("swarm-abm: error: --port") and f"127.0.0.1:{port}" in err


CONTROLLER = STUDY_STATES + '[parameters]\ncluster_size = 5\njoin = "formula"\n'


@needs_app
def test_viz_starts_from_the_run_that_run_makes_of_the_same_flags_and_files(
    tmp_path, monkeypatch, capsys
):
    import json

    import solara.__main__

    from swarm_abm.parameters import axes

    controller = tmp_path / "c.toml"
    controller.write_text(CONTROLLER)
    flags = ["--arena", "open_10x10", "--controller", str(controller), "--seed", "3"]
    flags += ["--ticks", "2"]
    served = {}
    monkeypatch.setattr(solara.__main__, "cli", lambda *a, **k: served.update(
        json.loads(os.environ[app.CONTROLS_ENV])))  # fmt: skip
    monkeypatch.setenv(app.CONTROLS_ENV, "{}")  # restored afterwards; viz sets it
    assert main(["viz", "--port", "0", *flags]) == 0
    assert main(["run", "--quiet", "--out", str(tmp_path / "r.csv"), *flags]) == 0
    ran = json.loads((tmp_path / "r.csv.json").read_text())["config"]
    # the controller file's cluster size and join rule, the arena file's 40 boxes
    assert (ran["cluster_size"], ran["join"], ran["boxes"]) == (5, "formula", 40)
    assert {k: served[k] for k in axes()} == {k: ran[k] for k in axes()}
    swarm = app.SwarmApp(**app.first_values(app.model_params())).swarm  # what the page builds
    built = (swarm.params.cluster_size, swarm.params.join, swarm.layout.n_boxes)
    assert built == (5, "formula", 40)


@needs_app
def test_the_apps_first_controls_are_the_studys_run_when_no_flag_is_given(monkeypatch):
    import json

    from swarm_abm.app import CONTROLS_ENV, initial_controls

    monkeypatch.setenv(CONTROLS_ENV, json.dumps({"robots": 12, "cluster_size": None}))
    controls = initial_controls()
    assert controls["robots"] == 12
    assert [controls[k] for k in ("cluster_size", "boxes", "join")] == [3, 10, "always"]


@pytest.mark.parametrize("height", [160, 240, 480, 720])
def test_the_legend_and_caption_fit_in_a_picture_of_any_height(height):
    # animate --size 240 cut the legend's labels when the text kept its size in points
    model = drawing.make_model(robots=6, boxes=3, ticks=10, seed=1)
    fig, painter = drawing.arena_figure(model, height_px=height)
    painter.render()
    renderer = fig.canvas.get_renderer()
    legend = painter.ax.get_legend().get_window_extent(renderer)
    assert legend.x1 <= fig.bbox.width and legend.y0 >= 0
