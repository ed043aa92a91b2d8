"""``swarm-abm bench``: standard scenarios, timed.

Each scenario runs in a fresh worker process (so its peak memory is its own)
after one short warm-up run in that process (so the on-disk kernel cache is
loaded and nothing is compiled inside the timing). The timing is the wall
time of ``model.run()`` on one core, data collection included, as a user's
``swarm-abm run`` does it; model construction is reported separately.
"""

from __future__ import annotations

import multiprocessing as mp
import resource
import statistics
import time
from dataclasses import dataclass, field

# This module imports nothing heavy at load time, so ``swarm-abm bench --help``
# can list the scenarios; the model is imported in the worker that times them.


@dataclass(frozen=True)
class Scenario:
    """A benchmark scenario: a run configuration, how many seeds, and a target."""

    name: str
    settings: dict = field(hash=False)
    repeats: int = 1
    target_seconds: float | None = None
    note: str = ""

    @property
    def config(self):
        """The scenario's :class:`~swarm_abm.runner.RunConfig`."""
        from swarm_abm.runner import RunConfig

        return RunConfig(**self.settings)


#: The study's heaviest run; the plugin-walk scenario is the same with a Python walk.
_HEAVIEST = dict(arena="side", robots=40, cluster_size=3, boxes=20, ticks=3000)

SCENARIOS = (
    Scenario(
        "study-heaviest",
        _HEAVIEST,
        repeats=5,
        target_seconds=1.5,
        note="the study's heaviest run: side layout, 40 robots, N=3, 20 boxes, 3000 ticks",
    ),
    Scenario(
        "plugin-walk",
        {**_HEAVIEST, "walk": "bench_outward_spiral"},
        repeats=3,
        note="study-heaviest with the README's outward_spiral, a Python plugin walk: the "
        "compiled tick, with the plugin's forces called back in Python",
    ),
    Scenario(
        "swarm-200",
        dict(arena="open_10x10", robots=200, cluster_size=3, boxes=40, ticks=1000),
        repeats=2,
        note="200 robots, 10 x 10 m, 40 boxes",
    ),
    Scenario(
        "swarm-1000",
        dict(arena="open_20x20", robots=1000, cluster_size=3, boxes=200, ticks=300),
        note="1000 robots, 20 x 20 m, 200 boxes",
    ),
    Scenario(
        "swarm-10000",
        dict(arena="open_60x60", robots=10000, cluster_size=3, boxes=2000, ticks=300),
        target_seconds=6.0,
        note="10,000 robots, 60 x 60 m, 2000 boxes (target: 50 ticks/s)",
    ),
)


def _register_plugin() -> None:
    """Register the README's example plugin walk (``outward_spiral``) as ``bench_outward_spiral``.

    Defined here, in the worker only, so that the scenario times what a user's own
    Python walk costs: every phase but the walk's forces runs as for built-ins.
    """
    import numpy as np

    from swarm_abm.behaviour import Behaviour, Param, polar
    from swarm_abm.registry import register

    @register
    class OutwardSpiral(Behaviour):
        """Outward spiral; a random turn at obstacles (the README's example)."""

        name = "bench_outward_spiral"
        kind = "walk"
        params = {"tightness": Param(1.5, 0.0, None, "initial turn, rad")}

        def forces(self, view):
            angle = self.values["tightness"] / (1.0 + 0.01 * view.t)
            angle = np.where(view.near_obstacle, view.rng.uniform(-np.pi, np.pi, view.size), angle)
            return polar(0.10, angle)


def _measure(config, seeds: list[int]) -> dict:
    """Worker: warm up, then time one run per seed."""
    from swarm_abm.model import warm_up

    if config.walk == "bench_outward_spiral":
        _register_plugin()

    warm_up(walk=config.walk, controller=config.controller)  # the tick the runs will use
    build, wall = [], []
    for seed in seeds:
        t0 = time.perf_counter()
        model = config.build(seed)
        t1 = time.perf_counter()
        model.run()
        wall.append(time.perf_counter() - t1)
        build.append(t1 - t0)
    peak_kib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return {"wall": wall, "build": build, "peak_mib": peak_kib / 1024.0}


def run_scenario(scenario: Scenario, repeats: int | None = None) -> dict:
    """Time one scenario in a fresh process and summarise it."""
    n = repeats or scenario.repeats
    config = scenario.config
    with mp.get_context("spawn").Pool(1) as pool:
        raw = pool.apply(_measure, (config, list(range(n))))
    wall = statistics.median(raw["wall"])
    return {
        "scenario": scenario.name,
        "robots": config.robots,
        "boxes": config.boxes,
        "arena": config.arena,
        "ticks": config.ticks,
        "runs": n,
        "median_s": wall,
        "min_s": min(raw["wall"]),
        "max_s": max(raw["wall"]),
        "ticks_per_s": config.ticks / wall,
        "ms_per_tick": 1000.0 * wall / config.ticks,
        "build_ms": 1000.0 * statistics.median(raw["build"]),
        "peak_mib": raw["peak_mib"],
        "target_s": scenario.target_seconds,
    }


def machine_speed(repeats: int = 5) -> dict:
    """A fixed reference workload (sorting and a matrix product in NumPy), timed.

    Its median time is printed beside every bench, so figures measured on
    different machines or days can be put side by side (divide by it).
    """
    import numpy as np

    rng = np.random.default_rng(0)
    a = rng.random(400_000)
    m = rng.random((300, 300))
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        np.sort(a)
        m @ m
        times.append(time.perf_counter() - t0)
    return {"reference_ms": 1000.0 * statistics.median(times),
            "spread_ms": 1000.0 * (max(times) - min(times))}  # fmt: skip


def read_results(path) -> dict:
    """A bench JSON file: ``{"machine": ..., "scenarios": [...]}`` (a bare list is accepted)."""
    import json

    from swarm_abm.errors import InvalidFileError

    try:
        data = json.loads(open(path, encoding="utf-8").read())
    except (OSError, ValueError) as err:
        raise InvalidFileError(f"cannot read it as a bench JSON file ({err})",
                               source=str(path)) from None  # fmt: skip
    if isinstance(data, list):
        data = {"machine": None, "scenarios": data}
    if not isinstance(data, dict) or not isinstance(data.get("scenarios"), list):
        raise InvalidFileError("not a bench results file", source=str(path),
                               allowed="the JSON written by swarm-abm bench --json")  # fmt: skip
    return data


def format_comparison(rows: list[dict], machine: dict, reference: dict) -> str:
    """Per scenario: this bench's median, the reference's, and the speed-up ratio."""
    theirs = {r.get("scenario"): r for r in reference["scenarios"]}
    ref_machine = (reference.get("machine") or {}).get("reference_ms")
    lines = ["scenario         now s    ref s    speed-up" +
             ("    speed-up per machine speed" if ref_machine else "")]  # fmt: skip
    for r in rows:
        other = theirs.get(r["scenario"])
        if other is None:
            lines.append(f"{r['scenario']:<15}  {r['median_s']:7.3f}  (not in the reference)")
            continue
        ratio = other["median_s"] / r["median_s"]
        text = f"{r['scenario']:<15}  {r['median_s']:7.3f}  {other['median_s']:7.3f}  {ratio:7.2f}x"
        if ref_machine:
            text += f"    {ratio * machine['reference_ms'] / ref_machine:7.2f}x"
        lines.append(text)
    return "\n".join(lines)


def format_table(rows: list[dict]) -> str:
    """The bench results as an aligned text table."""
    from swarm_abm.comparison import format_rows

    head = ("scenario", "robots", "boxes", "ticks", "runs", "median s", "spread", "ticks/s",
            "ms/tick", "build ms", "peak MiB", "target")  # fmt: skip
    lines = []
    for r in rows:
        target = ""
        if r["target_s"] is not None:
            ok = "met" if r["median_s"] <= r["target_s"] else "MISSED"
            target = f"<= {r['target_s']:g} s {ok} ({r['median_s'] / r['target_s']:.2f}x)"
        lines.append((r["scenario"], str(r["robots"]), str(r["boxes"]), str(r["ticks"]),
                      str(r["runs"]), f"{r['median_s']:.3f}",
                      f"{r['min_s']:.2f}-{r['max_s']:.2f}", f"{r['ticks_per_s']:.0f}",
                      f"{r['ms_per_tick']:.3f}", f"{r['build_ms']:.0f}", f"{r['peak_mib']:.0f}",
                      target))  # fmt: skip
    return format_rows(head, lines)
