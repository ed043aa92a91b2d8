"""The tick: one :meth:`SwarmModel.step <swarm_abm.model.SwarmModel.step>` in one compiled call.

A tick is a fixed sequence of phases (docs/model.md §8), each one compiled function
that lives with its concept: :func:`swarm_abm.sensors.rab.heard`,
:func:`swarm_abm.controller.transitions`, each built-in behaviour's kernel under
``behaviours/``, :mod:`swarm_abm.physics`. :func:`run_tick` runs them in one call
(:func:`run_bundled`, on the model's :class:`TickArguments`). A behaviour without a
compiled form (a plugin, see :meth:`swarm_abm.behaviour.Behaviour.compiled_form`) is
called back in Python from there (Numba's object mode) through its ``forces``, with the
same sensors and generator; so is every behaviour of a model built with
``compiled=False``, whose built-in behaviours' ``forces`` call the same kernels.

No rule, constant or random draw is written twice, so both roads give the same run for
a seed, bit for bit (``tests/test_tick.py`` checks every registered behaviour): the
draws come from the model's generator (Numba's ``Generator`` methods produce NumPy's
streams) in the order docs/model.md §8 gives.
"""

from __future__ import annotations

import inspect
import signal
from contextlib import contextmanager, nullcontext

import numba
import numpy as np
from numba import objmode, types
from numba.experimental import structref

from swarm_abm import physics
from swarm_abm.behaviour import RobotView, checked_forces
from swarm_abm.behaviours.avoidance import ring_field
from swarm_abm.behaviours.ballistic import ballistic_forces
from swarm_abm.behaviours.phototaxis import phototaxis_forces
from swarm_abm.behaviours.walks import walk_forces
from swarm_abm.compiling import HELPER, cache_lock, is_cached, njit
from swarm_abm.controller import entry_ticks, transitions
from swarm_abm.coverage import mark_visited
from swarm_abm.physics import add_force, resultant_of
from swarm_abm.sensors import EXPLORED_NOTIFICATION, LANDMARK_SIGNAL
from swarm_abm.sensors.light import light as light_readings
from swarm_abm.sensors.proximity import near_obstacle, proximity
from swarm_abm.sensors.rab import heard
from swarm_abm.spatial import fill_grid
from swarm_abm.statemachine import groups, select

#: Kernel codes of the compiled behaviours (the names ``Behaviour.compiled_form`` returns);
#: 0 is a behaviour called back in Python.
KERNELS = {"ballistic": 1, "ring_field": 2, "phototaxis": 3, "walk": 4}
_PYTHON, _BALLISTIC, _RING_FIELD, _PHOTOTAXIS, _WALK = 0, 1, 2, 3, 4


def compiled_form(behaviour):
    """The compiled form ``(kernel name, params)`` of a behaviour, or None (NumPy only).

    A class declares its form with a ``compiled_form()`` method. A subclass that
    overrides any method of the class that declared it (its ``forces``, ``bind``,
    ``reset`` or any other) runs its own code: the form is then None.
    """
    cls = type(behaviour)
    owner = next((c for c in cls.__mro__ if "compiled_form" in c.__dict__), None)
    if owner is None:
        return None
    names = {"forces", "bind", "reset"}
    names.update(k for k, v in vars(owner).items()
                 if inspect.isfunction(v) or isinstance(v, staticmethod | classmethod))  # fmt: skip
    for name in names:
        if inspect.getattr_static(cls, name, None) is not inspect.getattr_static(owner, name, None):
            return None
    form = behaviour.compiled_form()
    return form if form is not None and form[0] in KERNELS else None


class CompiledTick:
    """The arrays and constants :func:`run_tick` takes for one model, gathered once.

    Build it with :meth:`for_model`. The walk behaviours' step memory becomes views
    into one array that the compiled tick updates.

    Attributes:
        compiled: whether every behaviour runs its compiled form (none is called back).

    """

    #: The tick being run, whose Python behaviours the compiled tick calls back.
    running: CompiledTick | None = None

    def __init__(self, model, args: tuple, key: tuple, terms: list, compiled: bool) -> None:
        self.model = model
        self.args = args
        self.key = key
        self.behaviours = [t[4] for t in terms]
        self.compiled = compiled
        # the arguments as Numba holds them (TickArguments), and the generator they were
        # made with: the structure points into that Generator's state, so it is kept alive
        self._bundle = self._rng = None

    @staticmethod
    def schema_key(machine) -> list:
        """What the plan was built from: each state's behaviour instances, weights and gain.

        With each behaviour, its step memory (``remaining``, which the plan makes a view).
        Lists, not generators: the model compares it every tick.
        """
        return [None if schema is None else
                (schema.gain, [(id(b), w, id(b.__dict__.get("remaining")))
                               for b, w in schema.behaviours])
                for schema in machine.schemas]  # fmt: skip

    def current(self, machine) -> bool:
        """Whether the motor schemas are still those the plan was built from.

        A behaviour swapped into a live model (``schema.behaviours[0] = (walk, 1.0)``)
        or bound again makes the model build its plan again.
        """
        return self.schema_key(machine) == self.key

    @classmethod
    def for_model(cls, model, python: bool = False) -> CompiledTick:
        """The tick of ``model``; ``python``: call every behaviour's Python ``forces``."""
        from swarm_abm.controller import compiled_rules

        sensors = model.sensors
        machine = model.machine
        n = model.n_robots
        terms = []  # (state, code, params, scale, behaviour)
        for s, schema in enumerate(machine.schemas):
            for behaviour, weight in schema.behaviours if schema is not None else ():
                form = None if python else compiled_form(behaviour)
                code = _PYTHON if form is None else KERNELS[form[0]]
                terms.append((s, code, () if form is None else tuple(form[1]),
                              weight * schema.gain, behaviour))  # fmt: skip
        # the terms of state s are start[s]:start[s + 1] (terms are in state order)
        start = np.searchsorted([t[0] for t in terms], np.arange(len(machine.names) + 1))
        code = np.array([t[1] for t in terms], np.int64)
        par = np.zeros((len(terms), 4))
        scale = np.array([t[3] for t in terms], np.float64)
        spec = model.robot
        basis = np.zeros((len(terms), 2, spec.proximity.count))
        walks = list({id(t[4]): t[4] for t in terms if t[1] == _WALK}.values())
        mem = np.zeros((max(len(walks), 1), 2, n))
        for w, behaviour in enumerate(walks):  # one memory per walk instance
            mem[w, 0] = behaviour.remaining
            mem[w, 1] = behaviour.target
            behaviour.remaining = mem[w, 0]  # views: both roads share the step memory
            behaviour.target = mem[w, 1]
        slot = np.full(len(terms), -1, np.int64)
        for k, (_, c, params, _, behaviour) in enumerate(terms):
            par[k, : len(params)] = params
            if c == _RING_FIELD:
                from swarm_abm.behaviours.avoidance import basis as ring_basis

                basis[k, 0], basis[k, 1] = ring_basis(spec, params[1])
            elif c == _WALK:
                slot[k] = next(w for w, b in enumerate(walks) if b is behaviour)

        codes, rules = compiled_rules(model.params, machine, sensors)
        swarm = (model.state, model.t_in_state, model.state_ticks, model.transitions,
                 model.join_distance, model._v, model._omega, model._moving, model.distance,
                 model.collisions, model._motor_state)  # fmt: skip
        radio = (sensors.broadcast, model.sent_state, machine.broadcast, model.landmark_explored,
                 model.landmark_time, sensors.reach(model.params.explored_range))  # fmt: skip
        motors = (start, code, par, scale, basis, mem, slot, float(spec.wheel_separation),
                  float(spec.max_wheel_speed), float(model.dt), spec.friction)  # fmt: skip
        args = (n, codes, rules, sensors.body, sensors.kernel_world, sensors.prox,
                sensors.light_sensors, sensors.ground_sensors, swarm, radio, motors,
                model.coverage.kernel_args, sensors.noise)  # fmt: skip
        compiled = all(t[1] != _PYTHON for t in terms)
        return cls(model, args, cls.schema_key(machine), terms, compiled)

    def step(self, rng, tick: int) -> int:
        """Run tick ``tick``; return the coverable cells it newly visited."""
        model = self.model
        if not self.args[7][6]:  # a base that is not an ellipse: read with shapely, in Python
            model.sensors.noise[1][0] = tick  # its noise draws are this tick's (as run_tick's)
            model.sensors.ground(np.flatnonzero(model.state == model.machine.code["returning"]))
        model.sensors.expire()
        self.compile(rng)  # before Ctrl-C is held back for the tick: a compile may be stopped
        CompiledTick.running = self
        try:
            with nullcontext() if self.compiled else _interrupt_after_the_tick():
                return run_bundled(self._bundled(rng), tick)
        finally:
            CompiledTick.running = None
            model.sensors.expire()

    def compile(self, rng) -> None:
        """Load the compiled tick for ``rng`` in this process, or compile it first.

        :meth:`step` and :meth:`SwarmModel.run <swarm_abm.model.SwarmModel.run>` call it
        before they hold Ctrl-C back until the end of a tick, so that a compile can be
        interrupted.
        """
        if run_bundled.overloads:
            return
        with cache_lock() as held:
            if held and not is_cached(run_bundled):
                _compile_phases_in_two_processes()
            self._bundled(rng)  # its constructor too, outside the tick
            fields = [("rng", numba.typeof(rng)), ("args", numba.typeof(self.args))]
            run_bundled.compile((_TickArgumentsType(fields), types.int64))

    def _bundled(self, rng) -> TickArguments:
        """The arguments as Numba takes them, converted once (again if the generator changed)."""
        if self._bundle is None or self._rng is not rng:
            self._bundle, self._rng = TickArguments(rng, self.args), rng
        return self._bundle


def _phases(half: int) -> None:
    """Compile half of :func:`run_tick`'s phases (into the cache) by calling them from Python.

    The halves take about as long to compile (about 15 s each after an install, on
    the development machine; the helper process of half 1 also starts Python). The
    calls give each phase the argument types it has inside :func:`run_tick`, on a
    throw-away two-robot model, so that compiling :func:`run_bundled` afterwards
    loads them from the cache (a phase given other types would only be compiled
    again there: ``tests/test_tick.py`` checks none is).
    """
    from swarm_abm.model import SwarmModel

    model = SwarmModel(robots=2, cluster_size=1, boxes=1, ticks=2, rng=0)
    n, codes, rules, body, world, prox, light, ground, swarm, radio, motors, _, noise = (
        model._tick.args
    )
    rng, idx, near, f = model.rng, np.arange(n), np.zeros(n, np.bool_), np.zeros((n, 2))
    # named as run_tick and _move name them
    pos, heading, radius = body
    _, segs, disc_grid = world
    v, omega, moving = swarm[5], swarm[6], swarm[7]
    broadcast, explored_range = radio[0], radio[5]
    _, _, par, _, _, mem, _, separation, max_wheel, dt, friction = motors
    calls = [
        (heard, idx, EXPLORED_NOTIFICATION, explored_range, body, world, broadcast, noise),
        (transitions, rng, codes, rules, body, world, ground, swarm, broadcast, noise),
        (ballistic_forces, rng, near, par[0, 0], par[0, 1], f),
        (walk_forces, rng, idx, near, heading, prox[7], idx, prox[0], mem[0, 0], mem[0, 1],
         par[0], dt, f),
        (light_readings, idx, body, world, light, noise),
        (near_obstacle, idx, body, world, prox, noise),
        (physics.drive, f, idx, v, omega, separation, max_wheel, noise),
        (physics.move_and_collide, pos, heading[:n], v, omega, dt, moving, radius,
         physics.CONTACT_SWEEPS, physics.CONTACT_TOLERANCE, friction, swarm[8], swarm[9],
         disc_grid, segs),
        (_bundle, rng, model._tick.args),
    ]  # fmt: skip
    for function, *arguments in calls[:4] if half == 0 else calls[4:]:
        function(*arguments)


def _compile_phases_in_two_processes() -> None:
    """Compile :func:`run_tick`'s phases on two cores: half 1 in a helper process.

    Numba compiles on one core; after an install this halves the wait before the
    first tick. A helper that fails (or cannot start) leaves its half to
    :func:`run_bundled`'s compile, which then compiles it as it would have anyway.
    """
    import os
    import subprocess
    import sys

    helper = None
    # a Python that runs -c (not a frozen app or a host program embedding Python, which
    # would start its own main program), and not a helper itself
    if sys.executable and not getattr(sys, "frozen", False) and not os.environ.get(HELPER):
        try:
            quiet = subprocess.DEVNULL
            # -P: not the working directory first on the path, where a clone's own
            # swarm_abm/ (without its behaviours/ mapped in) would shadow the install
            helper = subprocess.Popen([sys.executable, "-P", "-c", "from swarm_abm import "
                                       "tick; tick._phases(1)"], stdin=quiet, stdout=quiet,
                                      stderr=quiet, env={**os.environ, HELPER: "1"})  # fmt: skip
        except OSError:
            pass
    try:
        _phases(0)
        if helper is not None:
            helper.wait(timeout=600)
    except Exception:  # a half that failed, or a helper past 10 minutes (TimeoutExpired):
        pass  # what they have not compiled, the compile that follows does
    finally:
        if helper is not None and helper.poll() is None:  # Ctrl-C, or the timeout
            helper.kill()
            helper.wait()


@contextmanager
def _interrupt_after_the_tick():
    """Ctrl-C during a tick that calls Python back raises KeyboardInterrupt once it returned.

    Raised inside the callback, in Numba's object mode, the exception was lost or
    worse (another error, a crash): so SIGINT is held back during the tick.
    """
    if not hasattr(signal, "pthread_sigmask"):  # pragma: no cover - not a POSIX system
        yield
        return
    signal.pthread_sigmask(signal.SIG_BLOCK, (signal.SIGINT,))
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, (signal.SIGINT,))


def _python_forces(term: int, idx: np.ndarray, out: np.ndarray) -> None:
    """The forces of a behaviour called back from :func:`run_tick` (``term`` of the plan)."""
    plan = CompiledTick.running
    out[:] = checked_forces(plan.behaviours[term], RobotView(plan.model, idx))


def _python_reset(term: int, idx: np.ndarray) -> None:
    """A behaviour called back from :func:`run_tick` forgets robots ``idx`` (entering its state)."""
    CompiledTick.running.behaviours[term].reset(idx)


@njit
def _call_forces(term, idx, out):
    with objmode():
        _python_forces(term, idx, out)


@njit
def _call_reset(term, idx):
    with objmode():
        _python_reset(term, idx)


@njit(inline="always")  # its one caller: no library of its own to optimise and link again
def _move(rng, n, before, changed, body, world, prox, light, swarm, motors, noise):
    """Motor schemas → wheel speeds → kinematics with contacts.

    A robot that enters a moving state drives, on its transition tick, with the
    motor schema of the state it left (none: it stands still one more tick), as
    the study's state functions set no wheel speed on the tick they hand over.
    """
    state, v, omega, moving, last_motor = swarm[0], swarm[5], swarm[6], swarm[7], swarm[10]
    start, code, par, scale, basis, mem, slot, separation, max_wheel, dt, friction = motors
    pos, heading, radius = body
    discs, segs, disc_grid = world
    motor = state.copy()
    entering = np.zeros(n, np.bool_)
    for i in range(n):
        v[i] = 0.0
        omega[i] = 0.0
        moving[i] = False
        if changed[i] and start[state[i] + 1] > start[state[i]]:  # entering a moving state
            motor[i] = before[i]
        entering[i] = motor[i] != last_motor[i]
        last_motor[i] = motor[i]
    order, bounds = groups(motor, start.shape[0] - 1)
    for s in range(start.shape[0] - 1):
        lo, hi = start[s], start[s + 1]
        idx = order[bounds[s] : bounds[s + 1]].copy()  # one array type for every callee
        k = idx.shape[0]
        if hi == lo or k == 0:
            continue
        fresh = select(idx, entering[idx], True)
        for t in range(lo, hi):  # the memory of robots entering the schema is reset
            if code[t] == _WALK:
                for i in fresh:
                    mem[slot[t], 0, i] = 0.0
            elif code[t] == _PYTHON and fresh.shape[0]:
                _call_reset(t, fresh)
        near = np.zeros(k, np.bool_)
        for t in range(lo, hi):
            if code[t] == _BALLISTIC or code[t] == _WALK:
                near = near_obstacle(idx, body, world, prox, noise)
                break
        x = np.zeros(k)
        y = np.zeros(k)
        force = np.empty((k, 2))
        single = hi - lo == 1 and scale[lo] >= 0.0
        for t in range(lo, hi):
            c = code[t]
            f = np.empty((k, 2))
            if c == _BALLISTIC:
                ballistic_forces(rng, near, par[t, 0], par[t, 1], f)
            elif c == _RING_FIELD:
                proximity(idx, body, world, prox, noise)
                ring_field(prox[7], idx, basis[t, 0], basis[t, 1], par[t, 0], f)
            elif c == _PHOTOTAXIS:
                light_readings(idx, body, world, light, noise)
                phototaxis_forces(light[6], idx, light[2], f)
            elif c == _WALK:
                proximity(select(idx, near, True), body, world, prox, noise)
                w = slot[t]
                walk_forces(rng, idx, near, heading, prox[7], idx, prox[0], mem[w, 0], mem[w, 1],
                            par[t], dt, f)  # fmt: skip
            else:
                _call_forces(t, idx, f)
            add_force(f, scale[t], single, x, y, force)
        resultant_of(single, x, y, force)
        physics.drive(force, idx, v, omega, separation, max_wheel, noise)
        for i in idx:
            moving[i] = True
    physics.move_and_collide(pos, heading[:n], v, omega, dt, moving, radius,
                             physics.CONTACT_SWEEPS, physics.CONTACT_TOLERANCE, friction,
                             swarm[8], swarm[9], disc_grid, segs)  # fmt: skip


@njit
def send(n, state, sent, table, broadcast, explored, explored_time, t, everyone):
    """What every body sends at the end of tick ``t`` (heard next tick).

    Robots whose ``state`` differs from what they last sent (all of them when
    ``everyone``) send its channels; the tick calls it with the states the robots
    were in when the tick began, as the study's states set their data in their
    own state function, which first runs the tick after the transition (others
    hear a new state two ticks after the transition tick). A landmark sends the
    landmark signal until the tick after it was explored.
    """
    for i in range(n):
        if everyone or sent[i] != state[i]:
            for ch in range(broadcast.shape[1]):
                broadcast[i, ch] = table[state[i], ch]
            sent[i] = state[i]
    for j in range(explored.shape[0]):
        broadcast[n + j, LANDMARK_SIGNAL] = 0 if explored[j] and explored_time[j] < t else 1


@njit(inline="always")  # its one caller, run_bundled: compiled once, into it
def run_tick(rng, t, n, codes, rules, body, world, prox, light, ground, swarm, radio, motors,
             coverage, noise):  # fmt: skip
    """One tick of the model (the steps of :meth:`SwarmModel.step`); returns new coverage cells.

    ``noise``: the devices' noise (:func:`swarm_abm.noise.kernel_noise`), whose draws
    are keyed by the tick ``t``.
    """
    pos = body[0]
    state, t_in_state, state_ticks, transitions_ = swarm[0], swarm[1], swarm[2], swarm[3]
    broadcast, sent, table, explored, explored_time, explored_range = radio
    noise[1][0] = t  # the noise draws of this tick
    fill_grid(pos, world[0])
    prox[-1][:] = False  # this tick's readings are yet to be read
    light[-1][:] = False
    if ground[6]:  # else the returning robots' readings were taken before the tick (step)
        ground[-1][:] = False

    # landmarks hear last tick's explored notifications
    if broadcast[:n, EXPLORED_NOTIFICATION].any():
        pending = select(np.arange(n, n + explored.shape[0]), explored, False)
        if pending.shape[0]:
            count = heard(pending, EXPLORED_NOTIFICATION, explored_range, body, world, broadcast,
                          noise)  # fmt: skip
            for j in pending:
                if count[j, 0] > 0:
                    explored[j - n] = True
                    explored_time[j - n] = t

    new = transitions(rng, codes, rules, body, world, ground, swarm, broadcast, noise)
    before = state.copy()
    changed = np.zeros(n, np.bool_)
    for i in range(n):
        if new[i] != state[i]:
            changed[i] = True
            transitions_[state[i], new[i]] += 1
        state[i] = new[i]
    _move(rng, n, before, changed, body, world, prox, light, swarm, motors, noise)
    for i in range(n):
        t_in_state[i] = entry_ticks(codes, state[i]) if changed[i] else t_in_state[i] + 1
        state_ticks[i, state[i]] += 1
    send(n, before, sent, table, broadcast, explored, explored_time, t, False)
    return mark_visited(pos[:n], *coverage)


@structref.register
class _TickArgumentsType(types.StructRef):
    """The Numba type of :class:`TickArguments`."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(t)) for name, t in fields)


class TickArguments(structref.StructRefProxy):
    """A model's generator and :func:`run_tick`'s arrays, converted for Numba once.

    Passed to a compiled function, a structure is one pointer: Numba converting
    the model's ``Generator`` and the 46 arrays of a study run on every call took
    about 15 µs a tick of the 80 µs that ``study-heaviest`` cost (``swarm-abm
    bench``); the draws still advance the model's own generator.
    """

    def __new__(cls, rng, args):
        """The structure of ``rng`` and the tuple ``args`` (:attr:`CompiledTick.args`)."""
        return _bundle(rng, args)


structref.define_proxy(TickArguments, _TickArgumentsType, ["rng", "args"])


@njit
def _bundle(rng, args):
    """A :class:`TickArguments`, built by cached compiled code.

    Numba's own constructor is compiled anew in every process: 1.5 s at each start.
    """
    return TickArguments(rng, args)


@njit
def run_bundled(bundle, t):
    """:func:`run_tick` of tick ``t`` on a model's :class:`TickArguments`."""
    n, codes, rules, body, world, prox, light, ground, swarm, radio, motors, coverage, noise = (
        bundle.args
    )
    return run_tick(bundle.rng, t, n, codes, rules, body, world, prox, light, ground, swarm,
                    radio, motors, coverage, noise)  # fmt: skip
