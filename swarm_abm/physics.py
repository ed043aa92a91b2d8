"""Motion: force vectors to wheel speeds, unicycle kinematics and the contact solver."""

from __future__ import annotations

import math

import numpy as np

from swarm_abm.compiling import njit
from swarm_abm.noise import DIFFERENTIAL_STEERING, bias, is_on, normal, tick_of, value
from swarm_abm.spatial import (
    _EPS,
    _cell,
    _closest_on_segment,
    _discs_near,
    _segments_at,
    _wrap,
    build_grid,
)

#: The contact solver's Gauss–Seidel sweeps and overlap tolerance (m).
CONTACT_SWEEPS = 4
CONTACT_TOLERANCE = 5e-4


@njit
def _overlaps(i, pos, radius, tol, reach, d_start, d_items, d_grid, xy, s_start, s_items, s_grid,
              near):  # fmt: skip
    """True if body i overlaps another disc or a static segment by more than tol.

    ``reach`` bounds the centre distance of a disc that can overlap body i;
    ``near`` is scratch for the neighbour search.
    """
    px = pos[i, 0]
    py = pos[i, 1]
    ri = radius[i]
    for t in range(_discs_near(px, py, reach, d_start, d_items, d_grid, near)):
        j = near[t]
        if j == i:
            continue
        lim = ri + radius[j] - tol
        dx = pos[j, 0] - px
        dy = pos[j, 1] - py
        if dx * dx + dy * dy < lim * lim:
            return True
    lo, hi = _segments_at(px, py, s_start, s_grid)
    lim = ri - tol
    for t in range(lo, hi):
        qx, qy = _closest_on_segment(px, py, xy, s_items[t])
        if (qx - px) ** 2 + (qy - py) ** 2 < lim * lim:
            return True
    return False


@njit
def _mark_near(c, ring, n, start, items, grid, dirty):
    """Flag the robots (bodies below ``n``) listed within ``ring`` cells of cell ``c``."""
    nx, ny = grid[3], grid[4]
    cx = c % nx
    cy = c // nx
    lo = max(cx - ring, 0)
    hi = min(cx + ring, nx - 1)
    for row in range(max(cy - ring, 0), min(cy + ring, ny - 1) + 1):
        for t in range(start[row * nx + lo], start[row * nx + hi + 1]):
            if items[t] < n:
                dirty[items[t]] = True


@njit(inline="always")
def _friction(rx, ry, nx, ny, limit):
    """What Coulomb friction takes back of a displacement's slide along a surface.

    The slide is the part of ``(rx, ry)`` along the tangent of the unit normal
    ``(nx, ny)``; all of it is taken back up to length ``limit``, else ``limit`` of it.
    """
    along = rx * nx + ry * ny
    tx = rx - along * nx
    ty = ry - along * ny
    length = math.sqrt(tx * tx + ty * ty)
    if length <= limit:
        return tx, ty
    return tx * (limit / length), ty * (limit / length)


@njit
def move_and_collide(
    pos, heading, v, omega, dt, moving, radius, iterations, tol, friction, distance, contacts,
    grid, segs
):  # fmt: skip
    """Integrate unicycle kinematics and resolve contacts in place.

    Robots are bodies ``0..n-1`` of ``pos`` (``n = v.shape[0]``); the remaining
    discs (landmarks) never move. Moving robots advance by
    ``v dt`` along the mid-tick heading and turn by ``omega dt``; overlaps are
    then pushed apart (moving robots share a push, a robot that stands still,
    a landmark or a wall does not yield) for a few Gauss–Seidel sweeps. Any
    robot still overlapping by more than ``tol`` afterwards returns to where it
    started the tick (its heading change is kept), repeated until no overlap
    is left, so bodies never interpenetrate by more than ``tol``.

    ``friction`` is ``(mu_bodies, mu_walls)``, Coulomb coefficients of
    robot–disc and robot–segment contacts. A push of depth δ along a contact's
    normal also takes back up to μ·δ of the tick's tangential displacement
    relative to the other body (all of it when it is smaller: the robot
    sticks), as position-based contact solvers model friction. Zero gives
    frictionless sliding.

    ``grid`` is the disc grid's ``(x0, y0, cell, nx, ny)``: the bodies are
    indexed in it here, after the move. ``distance`` (per robot, m) grows by
    how far each robot moved, and ``contacts`` (per robot) by one for each
    robot that touched another body.

    Only robots that may find an overlap are visited again (``dirty``): a visit
    that found none finds none again until a body its search can see (one
    listed within ``ring`` cells of its own) has moved, so every move flags
    the robots around the mover's cell. A robot pushed out of its cell is
    visited every time. The sweeps and the checks are those of visiting every
    robot in index order each time, with the same result, at a cost that
    follows the contacts instead of the swarm.
    """
    xy, _, s_start, s_items, s_grid = segs
    mu_bodies, mu_walls = friction
    n = v.shape[0]
    old = pos[:n].copy()
    for i in range(n):
        if moving[i]:
            mid = heading[i] + 0.5 * omega[i] * dt
            pos[i, 0] += v[i] * dt * math.cos(mid)
            pos[i, 1] += v[i] * dt * math.sin(mid)
            heading[i] = _wrap(heading[i] + omega[i] * dt)
    discs = build_grid(pos, grid)
    d_start, d_items, _ = discs
    near = np.empty(pos.shape[0], np.int64)
    contact = np.zeros(n, np.int8)
    pad = 0.05
    home = np.empty(n, np.int64)  # each robot's cell, where the searches find it
    dirty = np.zeros(n, np.bool_)  # may find an overlap on its next visit
    grazing = np.zeros(n, np.bool_)  # centre on a segment: no push, yet an overlap
    reach = 0.0
    for i in range(n):
        home[i] = _cell(pos[i, 0], pos[i, 1], grid)
        dirty[i] = moving[i]
        reach = max(reach, 2.0 * radius[i] + pad)
    ring = int(math.ceil(reach / grid[2] + 1e-6))
    clean = False
    for _ in range(iterations):
        pushed = False
        for i in range(n):
            if not moving[i] or not dirty[i]:
                continue
            ri = radius[i]
            moved = False
            m = _discs_near(pos[i, 0], pos[i, 1], 2.0 * ri + pad, d_start, d_items, grid, near)
            for t in range(m):
                j = near[t]
                if j == i:
                    continue
                dx = pos[i, 0] - pos[j, 0]
                dy = pos[i, 1] - pos[j, 1]
                lim = ri + radius[j]
                d2 = dx * dx + dy * dy
                if d2 >= lim * lim:
                    continue
                d = math.sqrt(d2)
                if d < _EPS:
                    dx = 1.0
                    dy = 0.0
                    d = 1.0
                    depth = lim
                else:
                    depth = lim - d
                depth += 1e-6
                contact[i] = 1
                moved = True
                if j < n:
                    contact[j] = 1
                share = 0.5 if (j < n and moving[j]) else 1.0
                pos[i, 0] += share * depth * dx / d
                pos[i, 1] += share * depth * dy / d
                if share < 1.0:
                    pos[j, 0] -= share * depth * dx / d
                    pos[j, 1] -= share * depth * dy / d
                if mu_bodies > 0.0:  # the tick's tangential displacement relative to j
                    rx = pos[i, 0] - old[i, 0]
                    ry = pos[i, 1] - old[i, 1]
                    if j < n:
                        rx -= pos[j, 0] - old[j, 0]
                        ry -= pos[j, 1] - old[j, 1]
                    fx, fy = _friction(rx, ry, dx / d, dy / d, mu_bodies * depth)
                    pos[i, 0] -= share * fx
                    pos[i, 1] -= share * fy
                    if share < 1.0:
                        pos[j, 0] += share * fx
                        pos[j, 1] += share * fy
                if share < 1.0:
                    _mark_near(home[j], ring, n, d_start, d_items, grid, dirty)
            px = pos[i, 0]
            py = pos[i, 1]
            lo, hi = _segments_at(px, py, s_start, s_grid)
            graze = False
            for t in range(lo, hi):
                qx, qy = _closest_on_segment(px, py, xy, s_items[t])
                dx = px - qx
                dy = py - qy
                d2 = dx * dx + dy * dy
                if d2 < _EPS:
                    graze = True
                if d2 >= ri * ri or d2 < _EPS:
                    continue
                d = math.sqrt(d2)
                push = ri - d + 1e-6
                px += push * dx / d
                py += push * dy / d
                if mu_walls > 0.0:
                    fx, fy = _friction(px - old[i, 0], py - old[i, 1], dx / d, dy / d,
                                       mu_walls * push)  # fmt: skip
                    px -= fx
                    py -= fy
                contact[i] = 1
                moved = True
            pos[i, 0] = px
            pos[i, 1] = py
            if moved:
                pushed = True
                _mark_near(home[i], ring, n, d_start, d_items, grid, dirty)
            else:  # visited again only when something near moves, or if it left its cell
                dirty[i] = _cell(px, py, grid) != home[i]
                grazing[i] = graze
        if not pushed:  # a sweep found no overlap at all: nothing left to resolve
            clean = True
            break
    # guarantee: any robot still overlapping goes back to its start-of-tick position
    changed = not clean
    while changed:
        changed = False
        for i in range(n):
            if pos[i, 0] == old[i, 0] and pos[i, 1] == old[i, 1]:
                continue
            if not dirty[i] and not grazing[i]:
                continue  # found clear, and nothing near it has moved since
            if _overlaps(i, pos, radius, tol, 2.0 * radius[i] + pad, d_start, d_items, grid, xy,
                         s_start, s_items, s_grid, near):  # fmt: skip
                pos[i, 0] = old[i, 0]
                pos[i, 1] = old[i, 1]
                changed = True
                _mark_near(home[i], ring, n, d_start, d_items, grid, dirty)
            else:
                dirty[i] = _cell(pos[i, 0], pos[i, 1], grid) != home[i]
                grazing[i] = False
    for i in range(n):
        distance[i] += math.sqrt((pos[i, 0] - old[i, 0]) ** 2 + (pos[i, 1] - old[i, 1]) ** 2)
        contacts[i] += contact[i]


@njit(inline="always")
def _wheels(length, theta, half_separation, max_wheel_speed):
    """The wheel mapping: ``v_l = ℓ − (L/2)·θ``, ``v_r = ℓ + (L/2)·θ``, θ as given, clamped."""
    turn = half_separation * theta
    v_left = min(max(length - turn, -max_wheel_speed), max_wheel_speed)
    v_right = min(max(length + turn, -max_wheel_speed), max_wheel_speed)
    return v_left, v_right


@njit
def wheel_speeds(length, angle, half_separation, max_wheel_speed):
    """Wheel speeds ``(v_left, v_right)`` of force vectors given as length and angle."""
    k = angle.shape[0]
    v_left = np.empty(k)
    v_right = np.empty(k)
    for q in range(k):
        v_left[q], v_right[q] = _wheels(length[q], angle[q], half_separation, max_wheel_speed)
    return v_left, v_right


@njit(inline="always")
def _factor(noise, key, tick, wheel):
    """A wheel's factor for one command: Gaussian of mean factor_avg, itself when its std is 0."""
    avg = value(noise, DIFFERENTIAL_STEERING, wheel)
    std = value(noise, DIFFERENTIAL_STEERING, 2 + wheel)
    return avg + std * normal(key, tick, wheel) if std > 0.0 else avg


@njit
def drive(force, idx, v, omega, separation, max_wheel_speed, noise):
    """Forces ``(length, angle)`` of robots ``idx`` to unicycle speeds, into ``v``, ``omega``.

    With the differential steering's noise (``noise``: :func:`swarm_abm.noise.kernel_noise`;
    docs/model.md §4, *Noise*) each wheel's speed ``w`` becomes ``f·(w + b)`` as in ARGoS:
    ``b`` the robot's bias of that wheel, ``f`` a factor drawn for each command
    (factor_avg, factor_stddev), applied only when a wheel is to turn (a robot told
    to stand still stands still).
    """
    d = DIFFERENTIAL_STEERING
    noisy = is_on(noise, d)
    tick = tick_of(noise)
    for q in range(idx.shape[0]):
        vl, vr = _wheels(force[q, 0], force[q, 1], 0.5 * separation, max_wheel_speed)
        i = idx[q]
        if noisy and (vl != 0.0 or vr != 0.0):
            key = noise[0][d, i]
            vl = _factor(noise, key, tick, 0) * (vl + bias(noise, i, 0))
            vr = _factor(noise, key, tick, 1) * (vr + bias(noise, i, 1))
        v[i], omega[i] = _unicycle(vl, vr, separation)


@njit(inline="always")
def _unicycle(v_left, v_right, separation):
    """Differential drive to unicycle: ``v = (v_r + v_l)/2``, ``ω = (v_r − v_l)/L``."""
    return 0.5 * (v_right + v_left), (v_right - v_left) / separation


@njit
def unicycle(v_left, v_right, separation):
    """:func:`_unicycle` for arrays of wheel speeds."""
    k = v_left.shape[0]
    v = np.empty(k)
    omega = np.empty(k)
    for q in range(k):
        v[q], omega[q] = _unicycle(v_left[q], v_right[q], separation)
    return v, omega


@njit(inline="always")
def _polar(x, y):
    """Length and angle of the vector ``(x, y)``."""
    return math.hypot(x, y), math.atan2(y, x)


@njit
def add_force(f, scale, single, x, y, out):
    """A behaviour's forces ``f``, weighted by ``scale``, into a motor schema's resultant.

    A schema of one term with ``scale >= 0`` (``single``) keeps the angle as given
    and scales the length, into ``out``; otherwise the forces are summed as vectors
    into ``x``, ``y`` (see :func:`resultant_of`).
    """
    for q in range(f.shape[0]):
        if single:
            out[q, 0] = f[q, 0] * scale if scale != 1.0 else f[q, 0]
            out[q, 1] = f[q, 1]
        else:
            length = scale * f[q, 0]
            x[q] += length * math.cos(f[q, 1])
            y[q] += length * math.sin(f[q, 1])


@njit
def resultant_of(single, x, y, out):
    """The resultant ``out`` of the forces :func:`add_force` summed (its angle in (−π, π])."""
    if not single:
        for q in range(x.shape[0]):
            out[q, 0], out[q, 1] = _polar(x[q], y[q])
