"""The browser app: a Mesa page that shows a run as it happens.

``swarm-abm viz`` serves it (from the flags it passes in :data:`CONTROLS_ENV`);
``solara run swarm_abm.app`` does too. The page shows the arena (drawn by
:mod:`swarm_abm.drawing`), live plots of E(t) and of the robots in each state, and
the goodness so far; the sidebar's controls are the run parameters and the seed.
Needs the ``viz`` extra: ``pip install "swarm-abm[viz]"``.

The page is laid out from Mesa's parts (its ``ModelController`` runs Reset, Step
and Play) rather than by ``SolaraViz``, whose sidebar adds controls meaningless
here ("Use Threads", a play interval) and whose views sit under a "Page 0" tab;
and the arena by a component of our own, as Mesa's space renderer keeps only the
agents it portrays after the first step (walls, boxes and the base would vanish).
"""

from __future__ import annotations

import json
import os

import mesa
import numpy as np
import solara
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from mesa.visualization.solara_viz import ModelController
from mesa.visualization.utils import update_counter

from swarm_abm import drawing
from swarm_abm.drawing import CONTROLS_ENV, arena_figure, line_colour, make_model, state_label
from swarm_abm.errors import SwarmConfigError
from swarm_abm.parameters import PARAMETERS

__all__ = ["CONTROLS_ENV", "Page", "SwarmApp", "model_params", "page"]
CONTROLLER_WALK = "(the controller's walk)"
#: Ticks one press of *Step*, or one frame of *Play*, advances at first. A frame (some
#: 40 ms) costs far more than a tick (some 0.05 ms): at 50 ticks a frame, Play runs a
#: few hundred ticks/s (tests/test_browser.py measures it).
TICKS_PER_STEP = 50
#: Pause between two frames of *Play* (ms): about ten frames a second at most.
PLAY_INTERVAL_MS = 50
#: The top of a slider at first (it reaches further when its value does).
SLIDER_MAX = {"robots": 100, "cluster_size": 10, "boxes": 40}


def initial_controls() -> dict:
    """The controls' first values: the run the study's defaults make, or what ``viz`` passes.

    A value :data:`CONTROLS_ENV` does not give (or gives as None) is resolved as
    ``swarm-abm run`` resolves it (:func:`swarm_abm.parameters.run_config`).
    """
    from swarm_abm.parameters import run_config, values_of

    given = json.loads(os.environ.get(CONTROLS_ENV) or "{}")
    config = run_config(**{k: v for k, v in given.items() if k in PARAMETERS})
    return {**values_of(config), "seed": given.get("seed") or 0}


def parse_seed(text) -> int:
    """A seed typed in the app: a whole number >= 0 (the text field gives a string)."""
    try:
        value = int(str(text).strip())
    except ValueError:
        value = -1
    if value < 0:
        raise SwarmConfigError("invalid seed", key="seed", value=text,
                               allowed="a whole number >= 0")  # fmt: skip
    return value


class SwarmApp(mesa.Model):
    """The app's model: its keyword arguments are the controls, a swarm inside.

    Mesa's ModelController rebuilds it on *Reset* from the controls; ``swarm`` is the
    :class:`~swarm_abm.model.SwarmModel` of :func:`~swarm_abm.drawing.make_model`, or
    None on bad controls, with the reason in ``error``, which the page shows.
    """

    def __init__(self, seed: int | str = 0, scenario=None, **run) -> None:
        # Mesa 3.5's controller passes the model's ``scenario`` to a constructor that
        # takes keywords; the run's parameters are the controls, so it is not used
        super().__init__()
        self.error: str | None = None
        self.swarm = None
        if run.get("walk") in ("", CONTROLLER_WALK):
            run["walk"] = None
        if run.get("noise") == "":
            run["noise"] = None
        try:
            self.swarm = make_model(seed=parse_seed(seed), **run)
        except SwarmConfigError as err:
            self.error = str(err)
            self.running = False

    def step(self) -> None:
        """One tick of the swarm; none once it has finished (a press of Step may ask for more)."""
        if self.swarm is None or not self.swarm.running:
            self.running = False
            return
        self.swarm.step()
        self.running = self.swarm.running


def model_params(controls: dict | None = None) -> dict:
    """The model parameters, in SolaraViz's format: one per run parameter and the seed.

    A parameter declared with a ``control`` (:data:`swarm_abm.parameters.PARAMETERS`)
    is an input: the arenas are the built-in ones (and a file given on the command
    line), the walks every registered walk (plugins included), the join rules those
    declared; the others stay fixed. ``controls``: values over :func:`initial_controls`.
    """
    from swarm_abm import registry
    from swarm_abm.arena import list_builtin_arenas

    c = {**initial_controls(), **(controls or {})}
    walks = [spec.name for spec in registry.available() if spec.kind == "walk"]
    if c["controller"]:
        walks.insert(0, CONTROLLER_WALK)
    c["walk"] = c["walk"] or (CONTROLLER_WALK if c["controller"] else "ballistic")
    options = {"arena": list(list_builtin_arenas()), "walk": walks}
    out = {}
    for name, p in PARAMETERS.items():
        value, label = c[name], p.label or p.name.replace("_", " ")
        if p.control == "SliderInt":
            out[name] = {"type": "SliderInt", "value": int(value), "min": p.minimum,
                         "max": max(SLIDER_MAX.get(name, 10), int(value)), "step": 1,
                         "label": label}  # fmt: skip
        elif p.control == "Select":
            values = list(p.choices or options[name])
            out[name] = {"type": "Select", "value": value, "label": label,
                         "values": values if value in values else [value, *values]}  # fmt: skip
        elif p.control == "InputText":
            out[name] = {"type": "InputText", "value": value or "", "label": label}
        else:
            out[name] = value
    out["seed"] = {"type": "InputText", "value": str(c["seed"]), "label": "seed (whole number)"}
    return out


def first_values(params: dict) -> dict:
    """The keyword arguments the controls start with (what *Reset* passes untouched)."""
    return {k: v["value"] if isinstance(v, dict) else v for k, v in params.items()}


def _status(swarm) -> str:
    return (f"tick {swarm.steps} · {swarm.n_robots} robots · explored {swarm.n_explored}/"
            f"{swarm.n_landmarks} · goodness {swarm.goodness:.3f}")  # fmt: skip


@solara.component
def ArenaView(model: SwarmApp):
    """The arena, landmarks and robots as they are now, with a legend of the states."""
    update_counter.get()
    ranges, set_ranges = solara.use_state(False)
    swarm = model.swarm
    painter = solara.use_memo(
        lambda: None if swarm is None else arena_figure(swarm, ranges=ranges, height_px=464)[1],
        [swarm, ranges],
    )
    with solara.Column(classes=["swarm-arena"]):
        if swarm is None:
            solara.Error(f"swarm-abm: error: {model.error}", classes=["swarm-error"])
            return
        solara.Checkbox(label="show proximity and RAB ranges", value=ranges,
                        on_value=set_ranges)  # fmt: skip
        solara.Image(painter.png(), width="100%", classes=["swarm-arena-image"])
        solara.Text(_status(swarm), classes=["swarm-status"])


class PlotPainter:
    """E(t) and robots per state of one swarm, on one reused figure."""

    def __init__(self, swarm) -> None:
        self.swarm = swarm
        self.fig = Figure(figsize=(5.6, 4.6), dpi=90)
        FigureCanvasAgg(self.fig)
        self.ax_e, self.ax_s = self.fig.subplots(2, 1, sharex=True)
        names, leds = swarm.machine.names, swarm.machine.leds
        (self.e_line,) = self.ax_e.step([], [], where="post", color="black", lw=1.5)
        m = swarm.n_landmarks
        self.ax_e.set(ylabel="landmarks explored E(t)", ylim=(-0.1, m + 0.1), yticks=range(m + 1))
        self.state_lines = [self.ax_s.plot([], [], color=line_colour(c), lw=1.3,
                                           label=state_label(n))[0]
                            for n, c in zip(names, leds, strict=True)]  # fmt: skip
        self.ax_s.set(ylabel="robots", xlabel="tick", ylim=(0, swarm.n_robots * 1.02 + 0.5))
        # the whole run from the start: the axes (and so the room their labels
        # take) never change, and the lines show how far the run has come
        self.ax_s.set_xlim(0, swarm.horizon)
        self.ax_s.legend(fontsize=7, ncol=3, loc="upper right", frameon=False)
        self.fig.tight_layout()

    def png(self) -> bytes:
        """The plots up to the current tick, as PNG bytes."""
        vars_ = self.swarm.datacollector.model_vars
        e = vars_["landmarks_explored"]
        t = np.arange(len(e))
        self.e_line.set_data(t, e)
        for line, name in zip(self.state_lines, self.swarm.machine.names, strict=True):
            line.set_data(t, vars_[name])
        self.fig.canvas.draw()
        return drawing.png_bytes(np.asarray(self.fig.canvas.buffer_rgba()))


@solara.component
def Plots(model: SwarmApp):
    """Live E(t), robots per state and the goodness so far."""
    update_counter.get()
    swarm = model.swarm
    painter = solara.use_memo(lambda: None if swarm is None else PlotPainter(swarm), [swarm])
    with solara.Column(classes=["swarm-plots"]):
        if swarm is None:
            solara.Text("no run")
            return
        solara.Markdown(f"**goodness so far: {swarm.goodness:.3f}** · landmarks explored "
                        f"{swarm.n_explored} of {swarm.n_landmarks}")  # fmt: skip
        solara.Image(painter.png(), width="100%", classes=["swarm-plot-image"])


@solara.component
def RunEnd(model: SwarmApp):
    """Says so once the run has reached its horizon (Step and Play are greyed out then)."""
    update_counter.get()
    swarm = model.swarm
    if swarm is not None and not swarm.running:
        solara.Success(f"finished at tick {swarm.steps}: Reset starts a new run",
                       classes=["swarm-finished"])  # fmt: skip


@solara.component
def ParameterInputs(params: dict, values: solara.Reactive[dict]):
    """One input per adjustable entry of :func:`model_params`, each showing its value.

    A change goes into ``values``, the keyword arguments *Reset* builds the next
    run with. Sliders show their number at all times, not only while dragged.
    """

    def setter(name):
        return lambda value: values.set({**values.value, name: value})

    for name, spec in params.items():
        if not isinstance(spec, dict):
            continue  # fixed for the session (ticks, controller file)
        args = {k: v for k, v in spec.items() if k not in ("type", "label")}
        if spec["type"] == "SliderInt":
            args["thumb_label"] = "always"
        # the control types are Solara's input components (SliderInt, Select, InputText)
        getattr(solara, spec["type"])(spec["label"], on_value=setter(name), **args)


#: Keeps the always-shown numbers of the sliders clear of the control above them.
CSS = """
.swarm-sidebar .v-input__slider { margin-top: 26px; }
"""


@solara.component
def Page():
    """The whole app: the run's controls in the sidebar, the arena and the plots beside them."""
    params = solara.use_memo(model_params, [])
    first = solara.use_memo(lambda: first_values(params), [])
    model = solara.use_reactive(solara.use_memo(lambda: SwarmApp(**first), []))
    next_run = solara.use_reactive(first)  # what Reset builds the next run from
    ticks_per_step = solara.use_reactive(TICKS_PER_STEP)
    play_interval = solara.use_reactive(PLAY_INTERVAL_MS)
    no_threads = solara.use_reactive(False)
    solara.Style(CSS)
    with solara.AppBar():
        solara.AppBarTitle("swarm-abm")
    with solara.Sidebar(), solara.Column(classes=["swarm-sidebar"]):
        with solara.Card("Run"):
            solara.SliderInt("ticks per step", value=ticks_per_step, min=1, max=500,
                             thumb_label="always")  # fmt: skip
            ModelController(model, model_parameters=next_run, play_interval=play_interval,
                            render_interval=ticks_per_step, use_threads=no_threads)  # fmt: skip
            RunEnd(model.value)
        with solara.Card("Model parameters"):
            ParameterInputs(params, next_run)
    with solara.Columns([1, 1], classes=["swarm-views"]):
        ArenaView(model.value)
        Plots(model.value)


page = Page
