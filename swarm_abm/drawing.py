"""The picture of a run: the arena to scale, landmarks and robots coloured by state.

One :class:`ArenaPainter` draws a :class:`~swarm_abm.model.SwarmModel` on a
Matplotlib axes: the floor, walls, obstacles, base and lights once; landmarks and
robots (discs with a heading mark, in the LED colour of their state) as a few
collections whose data :meth:`ArenaPainter.update` replaces in place. The same
figure serves the browser app (:mod:`swarm_abm.app`) and the animations
(:mod:`swarm_abm.animate`). No ``pyplot``: figures can be drawn from any thread.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import EllipseCollection, LineCollection, PatchCollection
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon as PolygonPatch
from matplotlib.patches import Rectangle

FLOOR = "#e9e6df"
WALL = "#4d4d4d"
OBSTACLE = "#9c6b3c"
BASE = "#8c8c8c"
LIGHT = "#ffb000"
#: Landmarks: purple until explored, cyan after. Neither is near any state's LED
#: colour (the ``led`` of each state in swarm_abm.controller; tests/test_viz.py
#: checks), so a landmark is never read as a robot's state nor a robot as a landmark.
UNEXPLORED = "#9467bd"
EXPLORED = "#17becf"
OUTLINE = "#202020"

#: How an LED colour name is shown where a line must stand out on white (plots).
_ON_WHITE = {"white": "#b0b0b0", "yellow": "#d4b000"}


def led_colour(led: str) -> tuple[float, float, float, float]:
    """The RGBA colour of an LED name (``"grey"`` for one Matplotlib does not know)."""
    try:
        return to_rgba(led)
    except ValueError:
        return to_rgba("grey")


def line_colour(led: str) -> tuple[float, float, float, float]:
    """The colour a state's line gets in a plot on a white background."""
    return led_colour(_ON_WHITE.get(led, led))


def state_label(name: str) -> str:
    """A state name as shown in legends: ``biased_exploration`` → ``biased exploration``."""
    return name.replace("_", " ")


def _patches(polygons, **style) -> PatchCollection:
    """The exteriors of (multi)polygons as one collection."""
    parts = [part for poly in polygons for part in getattr(poly, "geoms", [poly])]
    patches = [PolygonPatch(np.asarray(part.exterior.coords), closed=True) for part in parts]
    return PatchCollection(patches, **style)


def _discs(ax, offsets, diameter: float, **style) -> EllipseCollection:
    """Circles of one ``diameter`` (data units) centred at ``offsets``, added to ``ax``."""
    d = np.full(len(offsets), diameter)
    discs = EllipseCollection(
        d, d, np.zeros(len(d)), units="xy", offsets=offsets, offset_transform=ax.transData, **style
    )
    ax.add_collection(discs)
    return discs


def _marker(face, label: str, marker: str = "o", size: float = 8) -> Line2D:
    """A legend handle: one marker outlined like the picture's discs."""
    look = {"markerfacecolor": face, "markeredgecolor": OUTLINE, "markeredgewidth": 0.6}
    return Line2D([], [], linestyle="none", marker=marker, markersize=size, label=label, **look)


def state_legend_handles(leds: Sequence[str], names: Sequence[str]) -> list[Line2D]:
    """Legend handles: one disc per state in its LED colour, then the landmarks."""
    states = [_marker(led_colour(c), state_label(n)) for n, c in zip(names, leds, strict=True)]
    return [*states, _marker(UNEXPLORED, "landmark", size=10),
            _marker(EXPLORED, "landmark, explored", size=10)]  # fmt: skip


class ArenaPainter:
    """Draws one model on one axes; :meth:`update` moves the robots and recolours.

    Args:
        ax: the axes to draw on (its limits and aspect are set here).
        model: the :class:`~swarm_abm.model.SwarmModel` to draw.
        ranges: also draw each robot's proximity range (body radius + ray
            reach) and, faintly, its range-and-bearing range.
        legend: put a legend of the states' LED colours beside the arena.
        caption: show tick, landmarks explored and goodness above the arena.

    """

    def __init__(self, ax, model, *, ranges: bool = False, legend: bool = True,
                 caption: bool = True) -> None:  # fmt: skip
        self.ax = ax
        self.model = model
        layout = model.layout
        xmin, xmax, ymin, ymax = layout.bounds
        ax.set(xlim=(xmin, xmax), ylim=(ymin, ymax), aspect="equal", xticks=[], yticks=[])
        ax.spines[:].set_visible(False)
        ax.add_patch(Rectangle((xmin, ymin), xmax - xmin, ymax - ymin, facecolor=FLOOR,
                               edgecolor="none", zorder=0))  # fmt: skip
        ax.add_collection(_patches([layout.base], facecolor=BASE, edgecolor="none", zorder=1))
        ax.add_collection(_patches(layout.walls, facecolor=WALL, edgecolor="none", zorder=2))
        if layout.obstacles:
            ax.add_collection(_patches(layout.obstacles, facecolor=OBSTACLE, edgecolor=OUTLINE,
                                       linewidth=0.4, zorder=2))  # fmt: skip
        lights = np.array([li.position for li in layout.lights], dtype=float).reshape(-1, 2)
        ax.scatter(lights[:, 0], lights[:, 1], marker="*", s=160, color=LIGHT,
                   edgecolors=OUTLINE, linewidths=0.6, zorder=6, label="light")  # fmt: skip

        sites = np.asarray(layout.landmarks)
        self.landmarks = _discs(ax, sites, 2 * layout.landmark_radius, facecolors=UNEXPLORED,
                                edgecolors=OUTLINE, linewidths=2.0, zorder=3)  # fmt: skip
        _discs(ax, sites, 2 * model.params.landmark_range, facecolors="none", edgecolors=OUTLINE,
               linewidths=0.7, linestyles="--", zorder=3)  # fmt: skip

        n, spec, at = model.n_robots, model.robot, model.positions
        self._led = np.array([led_colour(c) for c in model.machine.leds])
        # heading marks: dark on light discs, white on dark ones (biased exploration)
        luminance = self._led[:, :3] @ np.array([0.299, 0.587, 0.114])
        self._mark = np.where((luminance < 0.35)[:, None], to_rgba("white"), to_rgba(OUTLINE))
        rings = ((spec.radius + spec.proximity.range, 0.55, 0.6), (spec.rab.range, 0.12, 0.5))
        self.ranges = [_discs(ax, at, 2 * reach, facecolors="none", linewidths=width,
                              edgecolors=(0.2, 0.2, 0.6, alpha), zorder=3.5)
                       for reach, alpha, width in rings if ranges]  # fmt: skip
        self.robots = _discs(ax, at, 2 * spec.radius, edgecolors=OUTLINE, linewidths=0.6, zorder=4)
        self._radius = spec.radius
        self._segments = np.zeros((n, 2, 2))
        self.headings = LineCollection(self._segments, colors=OUTLINE, linewidths=1.2, zorder=5)
        ax.add_collection(self.headings)
        self.caption = ax.text(0.0, 1.01, "", transform=ax.transAxes, ha="left", va="bottom",
                               fontsize=10, family="monospace") if caption else None  # fmt: skip
        if legend:
            handles = state_legend_handles(model.machine.leds, model.machine.names)
            handles.append(_marker(LIGHT, "light", "*", 12))
            handles.append(Rectangle((0, 0), 1, 1, facecolor=OBSTACLE, edgecolor=OUTLINE,
                                     linewidth=0.4, label="box"))  # fmt: skip
            handles.append(Rectangle((0, 0), 1, 1, facecolor=BASE, label="base"))
            ax.legend(
                handles=handles,
                loc="upper left",
                bbox_to_anchor=(1.01, 1.0),
                frameon=False,
                fontsize=9,
                handletextpad=0.3,
                borderaxespad=0.0,
            )
        # what changes between frames; everything else is drawn once, as the background
        dynamic = (self.landmarks, *self.ranges, self.robots, self.headings, self.caption)
        self.dynamic = [artist for artist in dynamic if artist is not None]
        for artist in self.dynamic:
            artist.set_animated(True)
        self._background = None
        self.update()

    def colours(self) -> list[tuple[float, float, float, float]]:
        """Every colour the picture can show, and each LED blended with floor and base."""
        plain = [to_rgba(c) for c in (FLOOR, WALL, OBSTACLE, BASE, LIGHT, UNEXPLORED, EXPLORED,
                                      OUTLINE, "white", "black")]  # fmt: skip
        blends = [tuple(0.5 * np.add(led, to_rgba(bg))) for led in self._led
                  for bg in (FLOOR, BASE)]  # fmt: skip
        return [*map(tuple, self._led), *plain, *blends]

    def caption_text(self) -> str:
        """``tick 120  explored 1/4  goodness 0.123`` for the model's current state."""
        m = self.model
        return (f"tick {m.steps:>4}  explored {m.n_explored}/{m.n_landmarks}  "
                f"goodness {m.goodness:.3f}")  # fmt: skip

    def update(self) -> None:
        """Show the model as it is now: robot poses and states, landmarks explored."""
        m = self.model
        pos = m.positions
        self.robots.set_offsets(pos)
        self.robots.set_facecolor(self._led[m.state])
        for coll in self.ranges:
            coll.set_offsets(pos)
        seg = self._segments
        seg[:, 0] = pos
        seg[:, 1, 0] = pos[:, 0] + self._radius * np.cos(m.heading)
        seg[:, 1, 1] = pos[:, 1] + self._radius * np.sin(m.heading)
        self.headings.set_segments(seg)
        self.headings.set_color(self._mark[m.state])
        self.landmarks.set_facecolor(
            np.where(m.landmark_explored[:, None], to_rgba(EXPLORED), to_rgba(UNEXPLORED))
        )
        if self.caption is not None:
            self.caption.set_text(self.caption_text())

    def render(self) -> np.ndarray:
        """Draw the figure as the model is now; its ``(height, width, 4)`` RGBA pixels.

        The static part is rendered once and kept; a frame draws only the dynamic
        artists on top (blitting). The array is a view of the canvas buffer: copy it
        to keep it.
        """
        self.update()
        fig = self.ax.figure
        canvas = fig.canvas
        if not isinstance(canvas, FigureCanvasAgg):
            canvas = FigureCanvasAgg(fig)
        if self._background is None or self._background_size != canvas.get_width_height():
            canvas.draw()  # animated (dynamic) artists are left out of a full draw
            self._background = canvas.copy_from_bbox(fig.bbox)
            self._background_size = canvas.get_width_height()
        else:
            canvas.restore_region(self._background)
        for artist in self.dynamic:
            self.ax.draw_artist(artist)
        return np.asarray(canvas.buffer_rgba())

    def png(self) -> bytes:
        """The current picture as PNG bytes."""
        return png_bytes(self.render())


def png_bytes(rgba: np.ndarray) -> bytes:
    """RGBA pixels as RGB PNG bytes, compressed fast (a frame of the app's Play waits on it)."""
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(rgba).convert("RGB").save(buf, format="png", compress_level=1)
    return buf.getvalue()


def arena_figure(model, *, height_px: int = 480, ranges: bool = False,
                 legend: bool = True) -> tuple[Figure, ArenaPainter]:  # fmt: skip
    """A new figure with the model drawn on it, sized ``height_px`` high.

    The arena takes a square of ``height_px``; the legend, when shown, a
    column to its right. Both pixel dimensions are multiples of 16 (what
    video encoders want). Every size is the 480-pixel picture scaled (its
    resolution is the height's share of 100 dpi at 480), so that the text
    fits at any height.
    """
    height_px = max(16, int(round(height_px / 16)) * 16)
    width_px = int(round(height_px * (1.45 if legend else 1.0) / 16)) * 16
    dpi = 100 * height_px / 480
    fig = Figure(figsize=(width_px / dpi, height_px / dpi), dpi=dpi)
    FigureCanvasAgg(fig)  # an Agg canvas of its own: no pyplot, no GUI backend
    frac = (height_px * 0.9) / width_px
    ax = fig.add_axes((0.02 * height_px / width_px, 0.02, frac, 0.9))
    return fig, ArenaPainter(ax, model, ranges=ranges, legend=legend)


#: Environment variable through which ``swarm-abm viz`` passes its flags to the app (JSON).
CONTROLS_ENV = "SWARM_ABM_VIZ_CONTROLS"


def make_model(*, seed: int = 0, **values):
    """The model a picture (the app, ``animate``, ``nfa``) shows, built as ``run`` builds it.

    The keyword arguments are run parameters (:data:`swarm_abm.parameters.PARAMETERS`;
    None or not given: as :func:`swarm_abm.parameters.resolve` decides).
    """
    from swarm_abm.parameters import run_config

    return run_config(**values).build(seed)
