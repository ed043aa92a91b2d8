"""The swarm model: a Mesa model whose tick works on all robots at once.

A tick (0.1 s; docs/model.md §8 lists its steps) runs, all but the data collection, in
one compiled call (:mod:`swarm_abm.tick`); a behaviour without a compiled form (a plugin)
is called back in Python from there.
"""

from __future__ import annotations

import os
import signal
import threading
from typing import Any

import mesa
import numpy as np

from swarm_abm.agents import Landmark, Robot
from swarm_abm.arena import ArenaSpec, build_layout, load_arena
from swarm_abm.composition import Composition, load_composition, parse_walk
from swarm_abm.controller import ControllerParams
from swarm_abm.coverage import CoverageGrid
from swarm_abm.datacollection import make_datacollector
from swarm_abm.errors import SwarmConfigError, warn
from swarm_abm.geometry import compile_world
from swarm_abm.metrics import goodness_rows
from swarm_abm.noise import Noise, parse_noise
from swarm_abm.parameters import PARAMETERS, fresh_seed, keywords, with_keywords
from swarm_abm.robot import RobotSpec
from swarm_abm.schema import whole
from swarm_abm.sensors import LANDMARK_SIGNAL, Sensors
from swarm_abm.space import make_space, position_array
from swarm_abm.statemachine import StateMachine
from swarm_abm.tick import CompiledTick, send

TICK_SECONDS = 0.1


def seed_of(rng: int | np.random.SeedSequence | np.random.Generator | None) -> int:
    """The integer seed a model runs from (see :class:`SwarmModel`'s ``rng``)."""
    if rng is None:
        return fresh_seed()
    if isinstance(rng, np.random.SeedSequence):
        return int(rng.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))
    if isinstance(rng, np.random.Generator):
        return int(rng.integers(0, 2**63))
    if isinstance(rng, bool) or not isinstance(rng, int | np.integer):
        raise TypeError("rng must be an int, a numpy SeedSequence or Generator, or None; "
                        f"got {type(rng).__name__}")  # fmt: skip
    return whole(rng, "seed", 0)


#: Bytes a run keeps per tick of model data, per agent row of agent data, per m² of
#: floor (coverage and lookup grids): generous estimates, for the check below.
_BYTES_PER_TICK, _BYTES_PER_AGENT_ROW, _BYTES_PER_SQUARE_METRE = 600, 400, 1200


def _check_memory(spec: ArenaSpec, robots: int, ticks: int, agent_every: int) -> None:
    """Refuse, before allocating anything, a run whose data or grids exceed the machine's memory."""
    xmin, xmax, ymin, ymax = spec.bounds
    need = _BYTES_PER_SQUARE_METRE * (xmax - xmin) * (ymax - ymin) + _BYTES_PER_TICK * ticks
    if agent_every:
        need += _BYTES_PER_AGENT_ROW * (robots + spec.landmark_count) * (ticks // agent_every)
    try:
        have = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not a POSIX system
        return
    if need > have:
        raise SwarmConfigError(
            f"this run would need about {need / 2**30:.0f} GiB of memory for its arena grids "
            f"and collected data, more than this machine has ({have / 2**30:.0f} GiB)",
            key="ticks", value=ticks,
            allowed="fewer ticks, a larger --agent-every, or a smaller arena",
        )  # fmt: skip


class SwarmModel(mesa.Model):
    """A foot-bot swarm exploring landmarks (see ``docs/model.md``).

    With no arguments it is the study's basic configuration: the side arena with
    its 10 boxes, 30 robots, cluster size 3, the study's controller (join rule
    "always"), 3000 ticks.

    Every argument is a keyword. The run parameters are those of
    :data:`swarm_abm.parameters.PARAMETERS`, under the names of the command line's
    flags, the run configuration's fields and the results' columns, each with its
    declared default and help (the signature lists them, ``swarm-abm run --help``
    explains them; :attr:`run_parameters` holds a model's). A None is the arena
    file's or the controller file's value. Beyond the command line's forms,
    ``arena`` may be an :class:`~swarm_abm.arena.ArenaSpec`, ``controller`` a
    :class:`~swarm_abm.composition.Composition` and ``noise`` (sensor and actuator
    noise as ARGoS has it, docs/model.md §4, *Noise*) a :class:`~swarm_abm.noise.Noise`.

    Args:
        params: every state-machine number as a
            :class:`~swarm_abm.controller.ControllerParams`, instead of the
            controller file's ``[parameters]`` (``cluster_size`` and ``join``
            still override it).
        robot: robot constants; the study's defaults when None.
        model_reporters: extra model reporters, in any form Mesa's
            ``DataCollector`` takes (a function of the model, an attribute name,
            ``[function, [args]]``), collected every tick.
        agent_reporters: extra agent reporters in Mesa's forms, collected with
            the built-in ones every ``agent_every`` ticks (every tick when
            ``agent_every`` is 0).
        rng: an int seed, a ``numpy.random.SeedSequence`` or a
            ``numpy.random.Generator``; a fresh seed when None. The model always
            runs from an integer seed, recorded in ``model.seed``: a sequence
            gives its first 63-bit word, a generator its next draw.
        compiled: None (the default): each behaviour with a compiled form (the
            built-in ones) runs it, the others are called back in Python; True to
            insist that all do (an error otherwise); False to call every
            behaviour's Python ``forces``. All give the same run for a seed.
        **run: the run parameters.

    Attributes:
        seed: the seed the run can be reproduced with.
        run_parameters: every run parameter of this model, given or its default.
        noise: the noise the devices make (a :class:`~swarm_abm.noise.Noise`).
        layout: the concrete arena of this run.
        positions: ``(n, 2)`` robot positions, a view of the Mesa space's array.
        heading: ``(n,)`` robot headings.
        state: ``(n,)`` state index per robot (see ``machine.names``).
        t_in_state: ticks each robot has spent in its state.
        transitions: ``(S, S)`` count of robots that went from state ``i`` to ``j``.
        landmark_time: tick each landmark was explored (-1: not yet).
        counts: robots per state at the end of the last tick (a list).

    """

    @with_keywords
    def __init__(
        self,
        *,
        params: ControllerParams | None = None,
        robot: RobotSpec | None = None,
        model_reporters: dict | None = None,
        agent_reporters: dict | None = None,
        rng: int | np.random.SeedSequence | np.random.Generator | None = None,
        compiled: bool | None = None,
        **run: Any,
    ) -> None:
        run = self.run_parameters = keywords(run)
        for name in ("ticks", "agent_every", "robots"):  # each in its declared range
            run[name] = whole(run[name], name, PARAMETERS[name].minimum)
        self.seed = seed_of(rng)
        super().__init__(rng=self.seed)
        #: what the model was built from, which a copy replays (:meth:`__reduce__`)
        self._built = dict(params=params, robot=robot, model_reporters=model_reporters,
                           agent_reporters=agent_reporters, rng=self.seed, compiled=compiled,
                           **run)  # fmt: skip
        self.dt = TICK_SECONDS
        self.horizon, self.agent_every, n_robots = run["ticks"], run["agent_every"], run["robots"]
        if params is not None and not isinstance(params, ControllerParams):
            raise TypeError(f"params must be a ControllerParams, not {type(params).__name__}")
        composition = run["controller"]
        if not isinstance(composition, Composition):
            composition = load_composition(composition)
        if run["walk"] is not None:
            composition = composition.with_walk(parse_walk(run["walk"]))
        self.composition = composition
        noise = run["noise"]
        if noise is None:
            noise = composition.noise
        elif not isinstance(noise, Noise):
            noise = parse_noise(noise)
        self.noise = noise.active()
        overrides = {k: v for k in ("cluster_size", "join")
                     if (v := run[k]) is not None}  # fmt: skip
        base = params if params is not None else composition.controller_params()
        self.params = base.replace(**overrides)
        if self.params.cluster_size > n_robots:
            warn(f"cluster size {self.params.cluster_size} is larger than the swarm "
                 f"({n_robots} robots): no landmark can be explored")  # fmt: skip
        self.robot = robot or RobotSpec()
        spec = run["arena"] if isinstance(run["arena"], ArenaSpec) else load_arena(run["arena"])
        _check_memory(spec, n_robots, self.horizon, self.agent_every)
        self.layout = build_layout(spec, n_robots=n_robots, n_boxes=run["boxes"], rng=self.rng,
                                   robot_radius=self.robot.radius,
                                   argos_seed=run["argos_seed"])  # fmt: skip
        self.n_robots = n_robots
        self.n_landmarks = len(self.layout.landmarks)

        reach = self.robot.radius + self.robot.proximity.range + 0.05
        self.world = compile_world(self.layout, reach=reach)
        self.space = make_space(self.layout.bounds, n_robots + self.n_landmarks, self.random)
        self.robots = Robot.create_agents(self, n_robots, self.space, index=list(range(n_robots)))
        self.landmarks = Landmark.create_agents(
            self, self.n_landmarks, self.space, index=list(range(self.n_landmarks))
        )
        self.bodies = position_array(self.space)
        self.bodies[:n_robots] = self.layout.robot_positions
        self.bodies[n_robots:] = self.layout.landmarks
        self.positions = self.bodies[:n_robots]
        self.radius = np.repeat(
            [self.robot.radius, self.layout.landmark_radius], [n_robots, self.n_landmarks]
        )
        self.body_heading = np.zeros(n_robots + self.n_landmarks)
        self.heading = self.body_heading[:n_robots]
        self.heading[:] = self.layout.robot_headings

        axes = self.layout.spec.base_axes
        base_ellipse = None if axes is None else (*self.layout.base_centre, *axes)
        lights = np.array([[*li.position, li.height, li.intensity] for li in self.layout.lights],
                          dtype=np.float64).reshape(-1, 4)  # fmt: skip
        self.sensors = Sensors(self.world, self.robot, self.bodies, self.body_heading, self.radius,
                               self.robot.height, lights, self.layout.base, base_ellipse,
                               n_robots, self.noise, self.seed)  # fmt: skip

        self.machine = StateMachine(composition.state_machine(self.params), initial="resting")
        for schema in self.machine.schemas:
            if schema is not None:
                schema.bind(n_robots)
        self.state = np.full(n_robots, self.machine.initial, dtype=np.int64)
        self.t_in_state = np.zeros(n_robots, dtype=np.int64)
        lo, hi = self.params.join_interval()
        self.join_distance = (
            self.rng.uniform(lo, hi, n_robots) if hi > lo else np.full(n_robots, lo)
        )

        self.landmark_explored = np.zeros(self.n_landmarks, dtype=bool)
        self.landmark_time = np.full(self.n_landmarks, -1, dtype=np.int64)
        self.state_ticks = np.zeros((n_robots, len(self.machine.names)), dtype=np.int64)
        self.transitions = np.zeros((len(self.machine.names),) * 2, dtype=np.int64)
        self.collisions = np.zeros(n_robots, dtype=np.int64)
        self.distance = np.zeros(n_robots)
        self.coverage = CoverageGrid(self.layout.free_space, self.layout.bounds, cell=0.1)
        self.coverage.update(self.positions)
        self._v = np.zeros(n_robots)
        self._omega = np.zeros(n_robots)
        self._moving = np.zeros(n_robots, dtype=bool)
        #: the state whose motor schema each robot drove with last tick (swarm_abm.tick)
        self._motor_state = self.state.copy()
        #: the states the robots' broadcasts were last set from
        self.sent_state = self.state.copy()
        self._broadcast(everyone=True)
        self.sensors.begin_tick()  # readings are valid before the first step too
        self.counts = self.state_counts().tolist()
        self.datacollector = make_datacollector(self, model_reporters, agent_reporters)
        self.datacollector.collect(self)
        self._python = compiled is False
        self._tick = CompiledTick.for_model(self, python=self._python)
        if compiled and not self._tick.compiled:
            raise SwarmConfigError(
                "this model cannot run every behaviour compiled", key="compiled", value=True,
                allowed="None or False: a behaviour without a compiled form (a plugin) "
                "is called back in Python",
            )  # fmt: skip

    # -- the tick -----------------------------------------------------------------

    def step(self) -> None:
        """Advance the swarm by one tick (0.1 s)."""
        tick = self.steps
        if self.space.agent_positions is not self.bodies:
            raise RuntimeError(
                "agents were added to or removed from the model's space, so Mesa moved its "
                "position array: a swarm-abm model has a fixed set of robots and landmarks"
            )
        if not self._tick.current(self.machine):  # a behaviour was swapped in
            self._tick = CompiledTick.for_model(self, python=self._python)
        self.coverage.add_visited(self._tick.step(self.rng, tick))
        self.counts = self.state_counts().tolist()
        self.datacollector.collect(self)
        if tick >= self.horizon:
            self.running = False

    def __reduce__(self):
        """A copy or a pickle of a model is its run replayed from its seed to this tick.

        Its arrays share memory (views into one another and into the compiled tick's
        arguments), which a copy attribute by attribute would tear apart, so that the
        copy ran differently. The replay is the same run, bit for bit
        (``copy.deepcopy(model)`` branches a run in a notebook; ``pickle`` saves one).
        A model changed by hand since it was built (:meth:`place`, a swapped
        behaviour, an edited array) replays differently, and copying it raises
        :class:`SwarmConfigError` instead of giving another run.
        """
        return (_replayed, (self._built, self.steps, _fingerprint(self)))

    @property
    def compiled(self) -> bool:
        """Whether every behaviour runs compiled (none is called back in Python: swarm_abm.tick)."""
        return self._tick.compiled

    def _broadcast(self, everyone: bool = False) -> None:
        """What every body sends this tick, heard by the others next tick (:func:`send`)."""
        send(self.n_robots, self.state, self.sent_state, self.machine.broadcast,
             self.sensors.broadcast, self.landmark_explored, self.landmark_time, self.steps,
             everyone)  # fmt: skip

    def place(
        self,
        positions: np.ndarray,
        headings: np.ndarray | None = None,
        states: list[str] | None = None,
    ) -> None:
        """Put the robots where an experiment needs them (crafted situations, tests).

        Args:
            positions: ``(n, 2)`` robot positions (m).
            headings: ``(n,)`` headings (rad); unchanged when None.
            states: a state name per robot; unchanged when None. Robots placed in a
                state start with 0 ticks spent in it, and broadcast accordingly
                from the next tick on.

        """
        positions = np.asarray(positions, dtype=float)
        if positions.shape != (self.n_robots, 2):
            raise SwarmConfigError("wrong shape of robot positions", key="positions",
                                   value=positions.shape,
                                   allowed=f"({self.n_robots}, 2)")  # fmt: skip
        self.positions[:] = positions
        if headings is not None:
            self.heading[:] = headings
        if states is not None:
            unknown = [s for s in states if s not in self.machine.code]
            if unknown or len(states) != self.n_robots:
                raise SwarmConfigError(
                    "bad robot states", key="states", value=unknown or states,
                    allowed=f"{self.n_robots} of " + ", ".join(self.machine.names),
                )  # fmt: skip
            self.state[:] = [self.machine.code[s] for s in states]
            self.t_in_state[:] = 0
            self._motor_state[:] = self.state
            self.counts = self.state_counts().tolist()
        self._broadcast()
        self.sensors.begin_tick()

    # -- results ------------------------------------------------------------------

    def run(self, progress=None) -> SwarmModel:
        """Run to the horizon; ``progress`` is called with the tick after each step.

        Ctrl-C raises KeyboardInterrupt between two ticks, never inside one: raised
        while Numba converts a tick's arguments (it runs Python code for the
        generator), it crashed the process (SIGSEGV), losing the run.
        """
        self._tick.compile(self.rng)  # after an install: a compile Ctrl-C may interrupt
        with InterruptsHeld() as held:
            while self.running:
                self.step()
                if held.caught:
                    raise KeyboardInterrupt
                if progress is not None:
                    progress(self.steps)
        return self

    @property
    def exploration_times(self) -> np.ndarray:
        """Tick each landmark was explored; the horizon T when it was not (docs/model.md §7)."""
        return np.where(self.landmark_explored, self.landmark_time, self.horizon)

    @property
    def n_explored(self) -> int:
        """Landmarks explored so far."""
        return int(np.count_nonzero(self.landmark_explored))

    @property
    def goodness(self) -> float:
        """Goodness of the run so far (final once the horizon is reached; docs/model.md §7)."""
        return self._so_far()[2]

    def _so_far(self) -> tuple[int, tuple[int, ...], float]:
        """Landmarks explored, exploration times and goodness, computed again only when one was.

        (Landmarks are explored once and keep their time: the data collector asks
        for them every tick, and they change a few times a run.)
        """
        key = (self.n_explored, self.horizon)
        cached = self.__dict__.get("_so_far_cache")
        if cached is None or cached[0] != key:
            times = self.exploration_times
            value = float(goodness_rows(times, self.horizon)) if self.n_landmarks else 0.0
            cached = self._so_far_cache = (key, tuple(times.tolist()), value)
        return key[0], cached[1], cached[2]

    def state_counts(self) -> np.ndarray:
        """Number of robots in each state."""
        return np.bincount(self.state, minlength=len(self.machine.names))


def _fingerprint(model: SwarmModel) -> str:
    """A digest of a model's state: its tick, its robots, landmarks and generator."""
    import hashlib

    digest = hashlib.sha256(str((model.steps, model.rng.bit_generator.state)).encode())
    for a in (model.bodies, model.body_heading, model.state, model.t_in_state,
              model.landmark_time, model.state_ticks):  # fmt: skip
        digest.update(np.ascontiguousarray(a).tobytes())
    return digest.hexdigest()


def _replayed(built: dict, steps: int, fingerprint: str) -> SwarmModel:
    """The model built from ``built``, stepped to tick ``steps`` (:meth:`SwarmModel.__reduce__`)."""
    model = SwarmModel(**built)
    while model.steps < steps:
        model.step()
    if _fingerprint(model) != fingerprint:
        raise SwarmConfigError(
            "this model cannot be copied: it was changed by hand since it was built (place(), "
            "a swapped behaviour or an edited array), so replaying its seed gives another run",
            key="copy", value=f"tick {steps}",
            allowed="copy a model that has only stepped; or build the new one yourself",
        )  # fmt: skip
    return model


class InterruptsHeld:
    """Hold Ctrl-C (SIGINT) back while in the block: ``caught`` says one came.

    A run holds it during each tick, a sweep while it stores a finished run (so that
    a run is stored and counted, or neither).

    Only Python's own handler (the one that raises KeyboardInterrupt) is replaced,
    and it is back when the block ends: a SIGINT ignored (a sweep's workers) or
    handled by the user's own code stays so. Only the main thread can set
    handlers; elsewhere no signal arrives, and nothing is held.
    """

    caught = False

    def __enter__(self) -> InterruptsHeld:
        self.previous = None
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler):  # fmt: skip
            self.previous = signal.signal(signal.SIGINT, self._hold)
        return self

    def _hold(self, signum, frame) -> None:
        self.caught = True

    def __exit__(self, *exc) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)


def warm_up(compiled: bool | None = None, walk: str | None = None, controller=None) -> float:
    """Load (or, after an install, compile) the kernels a run needs; return the seconds it took.

    Numba compiles a kernel on its first call and caches the machine code on
    disk; this runs a two-robot model through the tick so that a timed run
    afterwards measures simulation only. ``compiled``, ``walk`` and
    ``controller`` are :class:`SwarmModel`'s: pass a run's to load the tick it
    will use (the compiled one when all its behaviours have a compiled form).
    A model with a plugin behaviour also loads the range-and-bearing listing
    plugins may ask for.
    """
    import time

    start = time.perf_counter()
    model = SwarmModel(robots=2, cluster_size=1, boxes=1, ticks=2, rng=0, compiled=compiled,
                       walk=walk, controller=controller)  # fmt: skip
    model.place(np.array([[-0.3, -0.3], [1.2, 0.0]]), states=["exploring", "returning"])
    model.run()
    if not model.compiled:
        model.sensors.rab(np.arange(2), LANDMARK_SIGNAL)  # a plugin may list messages
    return time.perf_counter() - start
