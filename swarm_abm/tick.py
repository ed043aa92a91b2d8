"""The compiled tick: one :meth:`SwarmModel.step <swarm_abm.model.SwarmModel.step>` in one call.

A tick of the NumPy path makes a few hundred Python and NumPy calls, most of
them on arrays of a few dozen robots, so at the study's sizes it is call
overhead, not arithmetic. When every behaviour of every moving state has a
compiled form (:meth:`swarm_abm.behaviour.Behaviour.compiled`: all built-in
behaviours do), the model instead runs each tick through :func:`run_tick`:
the sensors the states read, the study's state machine, the motor schemas,
the wheels, the kinematics with contacts, and the tick's bookkeeping, in one
Numba function. A plugin without a compiled form needs nothing of this: the
model then runs the NumPy path, as before.

Both paths give the same run for a seed, bit for bit:

* they draw from the model's generator the same numbers in the same order
  (Numba's ``Generator`` methods produce NumPy's streams): per state in state
  order, per rule in rule order, one uniform per robot still in the state; then
  per moving state, per behaviour, what the behaviour draws;
* every transcendental function is computed by the same code
  (the kernels of :mod:`swarm_abm.physics`, :mod:`swarm_abm.sampling` and the
  behaviours), and the sensors and the physics are the same kernels.

``tests/test_tick.py`` checks this over many seeds and every built-in walk.
"""

from __future__ import annotations

import inspect
import math
import os

import numpy as np

from swarm_abm import physics
from swarm_abm.behaviours.avoidance import _ring_vector
from swarm_abm.compiling import njit
from swarm_abm.coverage import mark_visited
from swarm_abm.physics import _polar
from swarm_abm.sampling import _stable, _wrapped_cauchy
from swarm_abm.sensors import EXPLORED_NOTIFICATION as _EXPLORED
from swarm_abm.sensors import LANDMARK_SIGNAL as _LANDMARK
from swarm_abm.sensors import NEIGHBOUR_SIGNAL as _NEIGHBOUR
from swarm_abm.sensors.ground import ground_ellipse
from swarm_abm.sensors.light import light as light_readings
from swarm_abm.sensors.proximity import near_obstacle, proximity
from swarm_abm.sensors.rab import line_of_sight_summary
from swarm_abm.spatial import _wrap, fill_grid

#: Kernel codes of the compiled behaviours (the names ``Behaviour.compiled_form`` returns).
KERNELS = {"ballistic": 1, "ballistic_uniform": 2, "ring_field": 3, "phototaxis": 4, "walk": 5}
_BALLISTIC, _BALLISTIC_UNIFORM, _RING_FIELD, _PHOTOTAXIS, _WALK = 1, 2, 3, 4, 5

# mirrored from behaviours/walks.py (checked equal when a plan is built)
_MAX_STEP = 1e3
_MAX_TURN = 3.0
_ALIGNED = 0.05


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
    if form is None or form[0] not in KERNELS:
        return None
    return form


class CompiledTick:
    """The arrays and constants :func:`run_tick` takes for one model, gathered once.

    Build it with :meth:`for_model`, which returns None when the model cannot
    run compiled (a behaviour without a compiled form, a base that is not an
    ellipse). The walk behaviours' step memory becomes views into one array
    that the compiled tick updates.
    """

    def __init__(self, args: tuple, key: tuple) -> None:
        self.args = args
        self.key = key

    @staticmethod
    def schema_key(machine) -> tuple:
        """What the plan was built from: each state's behaviour instances, weights and gain."""
        return tuple(None if schema is None else
                     (schema.gain, tuple((id(b), b.__dict__.get("remaining") is not None and
                                          id(b.remaining), w) for b, w in schema.behaviours))
                     for schema in machine.schemas)  # fmt: skip

    def current(self, machine) -> bool:
        """Whether the motor schemas are still those the plan was built from.

        A behaviour swapped into a live model (``schema.behaviours[0] = (walk, 1.0)``)
        or bound again makes the model build its plan again.
        """
        return self.schema_key(machine) == self.key

    @classmethod
    def for_model(cls, model) -> CompiledTick | None:
        """The compiled tick of ``model``, or None when it must run the NumPy path."""
        from swarm_abm.controller import (
            BIASED,
            EXPLORING,
            RECONNAISSANCE,
            RESTING,
            RETURNING,
            WAITING,
        )

        sensors = model.sensors
        if sensors.base_ellipse is None:
            return None
        machine = model.machine
        n = model.n_robots
        n_states = len(machine.names)
        terms = []  # (state, code, params, scale, behaviour)
        for s, schema in enumerate(machine.schemas):
            if schema is None:
                continue
            for behaviour, weight in schema.behaviours:
                form = compiled_form(behaviour)
                if form is None:
                    return None
                terms.append((s, KERNELS[form[0]], tuple(form[1]), weight * schema.gain, behaviour))
        terms.sort(key=lambda t: t[0])  # stable: a state's behaviours keep their order
        n_terms = len(terms)
        start = np.zeros(n_states + 1, np.int64)
        for s, *_ in terms:
            start[s + 1] += 1
        start = np.cumsum(start)
        code = np.array([t[1] for t in terms], np.int64)
        par = np.zeros((n_terms, 4))
        scale = np.array([t[3] for t in terms], np.float64)
        spec = model.robot
        rays = spec.proximity_rays
        basis = np.zeros((n_terms, 2, rays))
        walks = list({id(t[4]): t[4] for t in terms if t[1] == _WALK}.values())
        mem = np.zeros((max(len(walks), 1), 2, n))
        for w, behaviour in enumerate(walks):  # one memory per walk instance
            mem[w, 0] = behaviour.remaining
            mem[w, 1] = behaviour.target
            behaviour.remaining = mem[w, 0]  # views: both paths share the step memory
            behaviour.target = mem[w, 1]
        slot = np.full(n_terms, -1, np.int64)
        for k, (_, c, params, _, behaviour) in enumerate(terms):
            par[k, : len(params)] = params
            if c == _RING_FIELD:
                from swarm_abm.behaviours.avoidance import basis as ring_basis

                basis[k, 0], basis[k, 1] = ring_basis(spec, params[1])
            elif c == _WALK:
                slot[k] = next(w for w, b in enumerate(walks) if b is behaviour)
        _check_walk_constants()
        key = cls.schema_key(machine)

        p = model.params
        order = (RESTING, EXPLORING, BIASED, WAITING, RECONNAISSANCE, RETURNING)
        codes = np.array([machine.code[s] for s in order], np.int64)
        rules = (float(p.shift), float(p.patience), float(p.lam), float(p.kappa),
                 float(p.p_return), p.p_return_rule == "time", p.join == "always",
                 int(p.cluster_size), int(p.reconnaissance_ticks), int(p.biased_ticks),
                 sensors._range(p.landmark_range), sensors._range(p.neighbour_range),
                 sensors._range(p.explored_range))  # fmt: skip
        prox = (np.ascontiguousarray(spec.proximity_angles, np.float64),
                float(spec.proximity_range), float(spec.proximity_saturation),
                float(spec.proximity_numerator), float(spec.proximity_offset),
                float(spec.near_obstacle), bool(sensors._near_kernel))  # fmt: skip
        light = (sensors.body_height, float(spec.light_ring_height),
                 np.ascontiguousarray(spec.light_angles, np.float64), sensors.lights,
                 float(spec.light_max_distance), float(spec.light_decay))  # fmt: skip
        cx, cy, a, b = sensors.base_ellipse
        ground = (sensors._ground_offsets, float(cx), float(cy), float(a), float(b),
                  float(spec.ground_threshold))  # fmt: skip
        world = (sensors._discs, model.world.segs, model.world.disc_grid.packed)
        swarm = (model.state, model.t_in_state, model.state_ticks, model.transitions,
                 model.join_distance, model._v, model._omega, model._moving, model.distance,
                 model.collisions)  # fmt: skip
        if model._sent_state is None:
            model._sent_state = model.state.copy()
        radio = (sensors.broadcast, model._sent_state, machine.broadcast,
                 model.landmark_explored, model.landmark_time)  # fmt: skip
        motors = (start, code, par, scale, basis, mem, slot, float(spec.wheel_separation),
                  float(spec.max_wheel_speed), float(model.dt), spec.friction)  # fmt: skip
        args = (n, codes, rules, (model.bodies, model.body_heading, model.radius), world, prox,
                light, ground, swarm, radio, motors, model.coverage.kernel_args)  # fmt: skip
        return cls(args, key)

    def step(self, rng, tick: int) -> int:
        """Run tick ``tick``; return the coverable cells it newly visited."""
        call = self.__dict__.get("_call")
        if call is None:
            added = run_tick(rng, tick, *self.args)  # compiles, or loads from the cache
            self._call = _entry_point(run_tick, (rng, tick, *self.args))
            _mark_ready()
            return added
        return call(rng, tick, *self.args)


#: The NumPy tick's cost, a76f10c's ``swarm-abm bench`` on the development machine:
#: 0.87 ms a tick at 40 robots, 3.3 ms at 1000, i.e. about this fixed part ...
NUMPY_TICK_SECONDS = 0.77e-3
#: ... and this much per robot.
NUMPY_ROBOT_TICK_SECONDS = 2.55e-6
#: Compiling the tick once costs about a minute on 2 cores (Numba, after an install), so
#: a single run that the NumPy tick finishes sooner than this runs in NumPy.
WORTH_COMPILING_SECONDS = 30.0


def cached() -> bool:
    """Whether this version's compiled tick has been compiled and cached on this machine."""
    return os.path.exists(_ready_file())


def worth_compiling(robots: int, ticks: int) -> bool:
    """Whether one run of ``robots`` for ``ticks`` should take the compiled tick.

    Yes when its machine code is cached (loading it takes a fraction of a
    second), or when the NumPy tick would take longer than compiling. Both
    ticks give the same run, so the choice changes the wall time only.
    """
    numpy_seconds = ticks * (NUMPY_TICK_SECONDS + NUMPY_ROBOT_TICK_SECONDS * robots)
    return cached() or numpy_seconds > WORTH_COMPILING_SECONDS


def _ready_file() -> str:
    """The marker :class:`CompiledTick` leaves in the kernel cache once it compiled.

    Numba's cache files are per Python version and dropped by another Numba, so
    the marker's name holds both (the folder is per version of the sources).
    """
    import sys

    import numba

    from swarm_abm.compiling import cache_folder

    name = f"compiled-tick-{sys.implementation.cache_tag}-numba{numba.__version__}.ready"
    return os.path.join(cache_folder(), name)


def _mark_ready() -> None:
    path = _ready_file()
    if os.path.exists(path):
        return
    try:
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w", encoding="utf-8") as f:
            f.write("swarm_abm.tick.run_tick is compiled and cached in this folder\n")
    except OSError:  # a read-only cache: the next run decides again, nothing is lost
        pass


def _entry_point(dispatcher, args):
    """The machine code a dispatcher runs for these argument types, called without dispatch.

    Numba's dispatcher types every argument on every call; for a ``Generator``
    that takes about 20 µs, a tenth of a study tick. The types of a model's
    arguments never change, so they are resolved once here. Falls back to the
    dispatcher itself if Numba's internals are not as expected.
    """
    try:
        types = tuple(dispatcher.typeof_pyval(a) for a in args)
        return dispatcher.overloads[types].entry_point
    except (AttributeError, KeyError, TypeError):
        return dispatcher


def _check_walk_constants() -> None:
    from swarm_abm.behaviours import walks

    if (walks.MAX_STEP, walks.MAX_TURN_ANGLE, walks.ALIGNED) != (_MAX_STEP, _MAX_TURN, _ALIGNED):
        raise RuntimeError("swarm_abm.tick's walk constants differ from behaviours/walks.py")


# ------------------------------------------------------------------ sensors


@njit
def _need_proximity(idx, body, world, prox, buf, valid):
    """Proximity readings of robots ``idx`` into rows of ``buf`` (once per tick each)."""
    pos, heading, radius = body
    discs, segs, _ = world
    angles, ray_len, sat, num, off, _, _ = prox
    count = 0
    for i in idx:
        if not valid[i]:
            count += 1
    if count == 0:
        return
    missing = np.empty(count, np.int64)
    count = 0
    for i in idx:
        if not valid[i]:
            missing[count] = i
            valid[i] = True
            count += 1
    proximity(missing, pos, heading, radius, angles, ray_len, discs, segs, sat, num,
                      off, buf)  # fmt: skip


@njit
def _near(idx, body, world, prox, buf, valid):
    """Whether some proximity reading of each robot of ``idx`` exceeds the near threshold."""
    pos, heading, radius = body
    discs, segs, _ = world
    angles, ray_len, sat, num, off, threshold, use_kernel = prox
    k = idx.shape[0]
    out = np.zeros(k, np.bool_)
    if use_kernel:
        flags = np.zeros(pos.shape[0], np.bool_)
        near_obstacle(idx, pos, heading, radius, angles, ray_len, discs, segs, sat, num,
                              off, threshold, flags)  # fmt: skip
        for q in range(k):
            out[q] = flags[idx[q]]
        return out
    _need_proximity(idx, body, world, prox, buf, valid)
    for q in range(k):
        for r in range(buf.shape[1]):
            if buf[idx[q], r] > threshold:
                out[q] = True
                break
    return out


@njit
def _rab(receivers, channel, max_range, body, world, broadcast):
    """Per receiver (count, nearest range) of last tick's messages on ``channel``."""
    pos, _, radius = body
    discs, segs, _ = world
    m = 0
    for j in range(broadcast.shape[0]):
        if broadcast[j, channel] != 0:
            m += 1
    emitters = np.empty(m, np.int64)
    m = 0
    for j in range(broadcast.shape[0]):
        if broadcast[j, channel] != 0:
            emitters[m] = j
            m += 1
    summary = np.empty((pos.shape[0], 2))
    line_of_sight_summary(receivers, emitters, max_range, pos, radius, discs, segs,
                                  summary)  # fmt: skip
    return summary


# ------------------------------------------------------------------ the tick


@njit
def _groups(state, n_states):
    """Robot indices per state in increasing order (the NumPy path's stable sort)."""
    counts = np.zeros(n_states + 1, np.int64)
    for i in range(state.shape[0]):
        counts[state[i] + 1] += 1
    for s in range(n_states):
        counts[s + 1] += counts[s]
    order = np.empty(state.shape[0], np.int64)
    fill = counts[:-1].copy()
    for i in range(state.shape[0]):
        order[fill[state[i]]] = i
        fill[state[i]] += 1
    return order, counts


@njit
def _select(idx, mask, keep):
    """The entries of ``idx`` where ``mask`` is ``keep``, in order."""
    m = 0
    for q in range(idx.shape[0]):
        if mask[q] == keep:
            m += 1
    out = np.empty(m, np.int64)
    m = 0
    for q in range(idx.shape[0]):
        if mask[q] == keep:
            out[m] = idx[q]
            m += 1
    return out


@njit(inline="always")
def _f(t, shift, patience):
    """The time response f(t) = tanh((t − shift)/patience) + 1, as controller.f computes it."""
    return math.tanh((t - shift) * (1.0 / patience)) + 1.0


@njit
def _fire(rng, idx, prob, new, dest):
    """A stochastic rule: one uniform per robot of ``idx``, in order; below ``prob[q]``: ``dest``.

    Returns the robots that stayed, for the state's next rule.
    """
    u = rng.random(idx.shape[0])
    fired = np.zeros(idx.shape[0], np.bool_)
    for q in range(idx.shape[0]):
        if u[q] < prob[q]:
            fired[q] = True
            new[idx[q]] = dest
    return _select(idx, fired, False)


@njit
def _transitions(rng, t, n, codes, rules, body, world, ground, swarm, radio):
    """The study's state machine (swarm_abm.controller.study_controller) on every robot."""
    state, t_in_state, _, _, join_distance = swarm[0], swarm[1], swarm[2], swarm[3], swarm[4]
    broadcast = radio[0]
    (shift, patience, lam, kappa, p_return, p_time, join_always, cluster_size, recon_ticks,
     biased_ticks, r_landmark, r_neighbour, _) = rules  # fmt: skip
    resting, exploring, biased, waiting, recon, returning = (
        codes[0], codes[1], codes[2], codes[3], codes[4], codes[5])  # fmt: skip
    n_states = codes.shape[0]
    new = state.copy()
    order, start = _groups(state, n_states)
    for s in range(n_states):
        idx = order[start[s] : start[s + 1]].copy()  # one array type for every callee
        k = idx.shape[0]
        if k == 0:
            continue
        prob = np.empty(k)
        if s == resting:
            for q in range(k):
                prob[q] = _f(t_in_state[idx[q]], shift, patience)
            _fire(rng, idx, prob, new, exploring)
        elif s == exploring:
            nearest = _rab(idx, _LANDMARK, r_landmark, body, world, broadcast)
            near = np.zeros(k, np.bool_)
            for q in range(k):
                near[q] = nearest[idx[q], 1] <= join_distance[idx[q]]
                prob[q] = 0.0
            if join_always:
                for q in range(k):
                    if near[q]:
                        prob[q] = 1.0
            else:
                sub = _select(idx, near, True)
                if sub.shape[0]:
                    heard = _rab(sub, _NEIGHBOUR, r_neighbour, body, world, broadcast)
                    for q in range(k):
                        if near[q]:
                            i = idx[q]
                            f = _f(t_in_state[i], shift, patience)
                            prob[q] = f * math.tanh((heard[i, 0] + 1) / lam) / (lam * kappa)
            left = _fire(rng, idx, prob, new, waiting)
            if left.shape[0]:
                prob = np.full(left.shape[0], p_return)
                if p_time:
                    for q in range(left.shape[0]):
                        prob[q] = p_return * _f(t_in_state[left[q]], shift, patience)
                _fire(rng, left, prob, new, returning)
        elif s == biased:
            for q in range(k):
                if t_in_state[idx[q]] >= biased_ticks:
                    new[idx[q]] = exploring
        elif s == waiting:
            heard = _rab(idx, _NEIGHBOUR, r_neighbour, body, world, broadcast)
            complete = np.zeros(k, np.bool_)
            for q in range(k):
                complete[q] = heard[idx[q], 0] >= cluster_size - 1
                if complete[q]:
                    new[idx[q]] = recon
            left = _select(idx, complete, False)
            if left.shape[0]:
                prob = np.empty(left.shape[0])
                for q in range(left.shape[0]):
                    i = left[q]
                    f = _f(t_in_state[i], shift, patience)
                    prob[q] = f / math.tanh((heard[i, 0] + 1) / lam) / (lam * kappa)
                _fire(rng, left, prob, new, biased)
        elif s == recon:
            for q in range(k):
                if t_in_state[idx[q]] >= recon_ticks:
                    new[idx[q]] = returning
        elif s == returning:
            pos, heading, _ = body
            offsets, cx, cy, a, b, threshold = ground
            readings = np.empty((pos.shape[0], offsets.shape[0]))
            ground_ellipse(idx, pos, heading, offsets, cx, cy, a, b, readings)
            for q in range(k):
                home = True
                for p in range(offsets.shape[0]):
                    if not readings[idx[q], p] <= threshold:
                        home = False
                if home:
                    new[idx[q]] = resting
    return new


@njit(error_model="numpy")
def _walk_forces(rng, idx, near, pos_heading, prox_buf, prox_angles, remaining, target, par, dt,
                 out):  # fmt: skip
    """The walk family's forces (behaviours/walks.py, StableWalk.forces), draw for draw."""
    alpha, rho, step_scale, speed = par[0], par[1], par[2], par[3]
    k = idx.shape[0]
    away = np.zeros(k, np.bool_)
    obstacle = np.zeros(k)
    new_step = np.zeros(k, np.bool_)
    n_away = 0
    n_turn = 0
    for q in range(k):
        i = idx[q]
        new_step[q] = remaining[i] <= 0.0
        if near[q]:
            best = 0
            for r in range(1, prox_buf.shape[1]):
                if prox_buf[i, r] > prox_buf[i, best]:
                    best = r
            obstacle[q] = prox_angles[best]
            into = abs(_wrap(target[i] - pos_heading[i] - obstacle[q])) < 0.5 * np.pi
            away[q] = into or new_step[q]
        if away[q]:
            n_away += 1
        elif new_step[q]:
            n_turn += 1
    if n_away:
        spread = rng.uniform(-0.5 * np.pi, 0.5 * np.pi, n_away)
        m = 0
        for q in range(k):
            if away[q]:
                i = idx[q]
                target[i] = pos_heading[i] + obstacle[q] + np.pi + spread[m]
                m += 1
    if n_turn:
        u = rng.random(n_turn)
        m = 0
        for q in range(k):
            if new_step[q] and not away[q]:
                i = idx[q]
                target[i] = pos_heading[i] + _wrapped_cauchy(u[m], rho)
                m += 1
    if n_away or n_turn:
        count = n_away + n_turn
        v = rng.uniform(-0.5 * np.pi, 0.5 * np.pi, count)
        w = rng.standard_exponential(count) if alpha != 1.0 else np.ones(count)
        m = 0
        for q in range(k):
            if away[q] or new_step[q]:
                i = idx[q]
                step = abs(_stable(v[m], w[m], alpha)) * step_scale
                if step != step or step > _MAX_STEP:
                    step = _MAX_STEP
                remaining[i] = step
                target[i] = _wrap(target[i])
                m += 1
    for q in range(k):
        i = idx[q]
        error = _wrap(target[i] - pos_heading[i])
        if abs(error) <= _ALIGNED:
            remaining[i] -= speed * dt
            out[q, 0] = speed
            out[q, 1] = 0.0
        else:
            out[q, 0] = 0.0
            out[q, 1] = min(max(error / dt, -_MAX_TURN), _MAX_TURN)


@njit
def _move(rng, n, changed, body, world, prox, light, swarm, motors):
    """Motor schemas → wheel speeds → kinematics with contacts (SwarmModel._move)."""
    state, v, omega, moving = swarm[0], swarm[5], swarm[6], swarm[7]
    distance, collisions = swarm[8], swarm[9]
    start, code, par, scale, basis, mem, slot, separation, max_wheel, dt, friction = motors
    pos, heading, radius = body
    discs, segs, disc_grid = world
    prox_angles = prox[0]
    body_height, ring_height, light_angles, lights, max_dist, decay = light
    rays = prox_angles.shape[0]
    prox_buf = np.zeros((n, rays))
    prox_valid = np.zeros(n, np.bool_)
    light_buf = np.zeros((n, light_angles.shape[0]))
    for i in range(n):
        v[i] = 0.0
        omega[i] = 0.0
        moving[i] = False
    n_states = start.shape[0] - 1
    order, bounds = _groups(state, n_states)
    for s in range(n_states):
        lo, hi = start[s], start[s + 1]
        idx = order[bounds[s] : bounds[s + 1]].copy()  # one array type for every callee
        k = idx.shape[0]
        if hi == lo or k == 0:
            continue
        for t in range(lo, hi):  # reset the memory of robots entering the state
            if code[t] == _WALK:
                for i in idx:
                    if changed[i]:
                        mem[slot[t], 0, i] = 0.0
        near = np.zeros(0, np.bool_)
        near_known = False
        x = np.zeros(k)
        y = np.zeros(k)
        force = np.empty((k, 2))
        single = hi - lo == 1 and scale[lo] >= 0.0
        for t in range(lo, hi):
            c = code[t]
            f = np.empty((k, 2))
            if c == _BALLISTIC or c == _BALLISTIC_UNIFORM or c == _WALK:
                if not near_known:
                    near = _near(idx, body, world, prox, prox_buf, prox_valid)
                    near_known = True
            if c == _BALLISTIC or c == _BALLISTIC_UNIFORM:
                m = 0
                for q in range(k):
                    if near[q]:
                        m += 1
                angles = np.zeros(k)
                if m:
                    if c == _BALLISTIC:
                        turn = np.radians(rng.integers(0, 361, m).astype(np.float64))
                    else:
                        turn = rng.uniform(-np.pi, np.pi, m)
                    m = 0
                    for q in range(k):
                        if near[q]:
                            angles[q] = turn[m]
                            m += 1
                for q in range(k):
                    f[q, 0] = par[t, 0]
                    f[q, 1] = angles[q]
            elif c == _RING_FIELD:
                _need_proximity(idx, body, world, prox, prox_buf, prox_valid)
                bx = basis[t, 0]
                by = basis[t, 1]
                for q in range(k):
                    fx, fy = _ring_vector(prox_buf, idx[q], bx, by, par[t, 0])
                    f[q, 0], f[q, 1] = _polar(fx, fy)
            elif c == _PHOTOTAXIS:
                light_readings(idx, pos, heading, radius, body_height, ring_height, light_angles,
                              lights, max_dist, decay, discs, segs, light_buf)  # fmt: skip
                for q in range(k):
                    i = idx[q]
                    best = 0
                    for r in range(1, light_buf.shape[1]):
                        if light_buf[i, r] > light_buf[i, best]:
                            best = r
                    value = light_buf[i, best]
                    f[q, 0] = 1.0 - value
                    f[q, 1] = light_angles[best] if value > 0.0 else 0.0
            elif c == _WALK:
                sub = _select(idx, near, True)
                if sub.shape[0]:
                    _need_proximity(sub, body, world, prox, prox_buf, prox_valid)
                w = slot[t]
                _walk_forces(rng, idx, near, heading, prox_buf, prox_angles, mem[w, 0], mem[w, 1],
                             par[t], dt, f)  # fmt: skip
            if single:
                for q in range(k):
                    force[q, 0] = f[q, 0] * scale[t] if scale[t] != 1.0 else f[q, 0]
                    force[q, 1] = f[q, 1]
            else:
                for q in range(k):
                    length = scale[t] * f[q, 0]
                    x[q] += length * math.cos(f[q, 1])
                    y[q] += length * math.sin(f[q, 1])
        if not single:
            for q in range(k):
                force[q, 0], force[q, 1] = _polar(x[q], y[q])
        physics.drive(force, idx, v, omega, separation, max_wheel)
        for i in idx:
            moving[i] = True
    physics.move_and_collide(pos, heading[:n], v, omega, dt, moving, radius,
                             physics.CONTACT_SWEEPS, physics.CONTACT_TOLERANCE, friction,
                             distance, collisions, disc_grid, segs)  # fmt: skip


@njit
def run_tick(rng, t, n, codes, rules, body, world, prox, light, ground, swarm, radio, motors,
             coverage):  # fmt: skip
    """One tick of the model (the steps of :meth:`SwarmModel.step`); returns new coverage cells."""
    pos = body[0]
    discs = world[0]
    state, t_in_state, state_ticks, transitions = swarm[0], swarm[1], swarm[2], swarm[3]
    broadcast, sent, table, explored, explored_time = radio
    fill_grid(pos, discs)

    # landmarks hear last tick's explored notifications
    any_sent = False
    for i in range(n):
        if broadcast[i, _EXPLORED] != 0:
            any_sent = True
            break
    if any_sent:
        pending = _select(np.arange(n, n + explored.shape[0]), explored, False)
        if pending.shape[0]:
            heard = _rab(pending, _EXPLORED, rules[12], body, world, broadcast)
            for j in pending:
                if heard[j, 0] > 0:
                    explored[j - n] = True
                    explored_time[j - n] = t

    new = _transitions(rng, t, n, codes, rules, body, world, ground, swarm, radio)
    changed = np.zeros(n, np.bool_)
    for i in range(n):
        if new[i] != state[i]:
            changed[i] = True
            transitions[state[i], new[i]] += 1
        state[i] = new[i]
    _move(rng, n, changed, body, world, prox, light, swarm, motors)
    for i in range(n):
        t_in_state[i] = 1 if changed[i] else t_in_state[i] + 1
        state_ticks[i, state[i]] += 1
        if sent[i] != state[i]:
            for ch in range(broadcast.shape[1]):
                broadcast[i, ch] = table[state[i], ch]
            sent[i] = state[i]
    for j in range(explored.shape[0]):
        broadcast[n + j, _LANDMARK] = 0 if explored[j] else 1
    return mark_visited(pos[:n], *coverage)
