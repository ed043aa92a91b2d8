"""Vectorised samplers for the random-walk family (docs/model.md §6).

Turning angles come from a wrapped Cauchy distribution and step lengths from a
symmetric α-stable (Lévy) distribution. Every sampler takes the generator it
draws from as its first argument (the model's ``numpy.random.Generator``) and
touches no global random state, so a run is reproduced by its seed alone.

* :func:`wrapped_cauchy` — angles on [-π, π) with density
  ``(1 − ρ²) / (2π (1 + ρ² − 2ρ cos θ))``, by the inverse-CDF method;
  :func:`wrapped_cauchy_cdf` is its closed-form CDF.
* :func:`symmetric_stable` — S_α(β = 0) by the Chambers–Mallows–Stuck method.
* :func:`stable_step_lengths` — ``|S_α| · scale``, the steps of a Lévy
  (α < 2) or Brownian (α = 2) walk.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from numbers import Real

import numpy as np

from swarm_abm.compiling import njit

__all__ = [
    "stable_step_lengths",
    "symmetric_stable",
    "wrapped_cauchy",
    "wrapped_cauchy_cdf",
]

Size = int | tuple[int, ...]


def _check_rng(rng: object) -> np.random.Generator:
    if not isinstance(rng, np.random.Generator):
        raise TypeError(
            f"rng must be a numpy.random.Generator (got {type(rng).__name__}); "
            "pass the model's generator, never the global numpy random state"
        )
    return rng


def _number(name: str, value: object, ok: Callable[[float], bool], allowed: str) -> float:
    """``value`` as a float, if it is a finite real number for which ``ok`` holds."""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite real number (got {value!r})")
    if not ok(float(value)):
        raise ValueError(f"{name} must be {allowed} (got {float(value)!r})")
    return float(value)


def _check_rho(rho: object) -> float:
    return _number("rho", rho, lambda r: 0.0 <= r < 1.0, "in [0, 1)")


def _check_scale(scale: object) -> float:
    return _number("scale", scale, lambda s: s > 0.0, "> 0")


def wrapped_cauchy(rng: np.random.Generator, rho: float, size: Size) -> np.ndarray:
    """Wrapped Cauchy angles centred at 0, in [-π, π).

    Inverse-CDF method: ``θ = 2·arctan(((1 − ρ)/(1 + ρ))·tan(π(u − ½)))`` with
    ``u ~ U[0, 1)``. One uniform is drawn per angle.

    Args:
        rng: the generator to draw from.
        rho: mean resultant length ρ ∈ [0, 1); 0 is uniform, ρ → 1 is
            concentrated at 0 (a walk that keeps its direction).
        size: output shape.

    Returns:
        Angles (rad) of shape ``size``.

    Raises:
        ValueError: ``rho`` outside [0, 1).
        TypeError: ``rng`` is not a ``numpy.random.Generator``.

    """
    rng = _check_rng(rng)
    rho = _check_rho(rho)
    u = rng.random(size)
    # computed by a compiled kernel (2·arctan(±huge) rounding to π is sent to −π there),
    # so the compiled tick draws the very same angles
    return wrapped_cauchy_angles(np.ravel(u), rho).reshape(np.shape(u))


def wrapped_cauchy_cdf(theta: np.ndarray | float, rho: float) -> np.ndarray:
    """CDF of :func:`wrapped_cauchy` on [-π, π).

    ``F(θ) = ½ + arctan(((1 + ρ)/(1 − ρ))·tan(θ/2)) / π`` for θ in (−π, π);
    0 below −π and 1 from π on: ``P(Θ <= theta)`` for angles of any shape (rad);
    ``rho`` as for :func:`wrapped_cauchy`.
    """
    rho = _check_rho(rho)
    theta = np.asarray(theta, dtype=float)
    inside = (theta > -np.pi) & (theta < np.pi)
    t = np.where(inside, theta, 0.0)
    cdf = 0.5 + np.arctan(((1.0 + rho) / (1.0 - rho)) * np.tan(0.5 * t)) / np.pi
    return np.where(inside, cdf, np.where(theta >= np.pi, 1.0, 0.0))


def symmetric_stable(
    rng: np.random.Generator, alpha: float, size: Size, scale: float = 1.0
) -> np.ndarray:
    """Symmetric α-stable variates S_α(β = 0, scale) by Chambers–Mallows–Stuck.

    With ``V ~ U(−π/2, π/2)`` and ``W ~ Exp(1)`` (drawn in that order):
    for α ≠ 1, ``X = sin(αV)/cos(V)^{1/α} · (cos(V − αV)/W)^{(1−α)/α}``;
    for α = 1, ``X = tan(V)`` (Cauchy; W is not drawn). α = 2 gives a normal
    with variance ``2·scale²``; for β = 0 this is the S0 = S1 parameterisation
    of ``scipy.stats.levy_stable``.

    Very small α makes the tails so heavy that single draws may overflow to
    ±inf; callers that need finite values clip (the walks do).

    Args:
        rng: the generator to draw from.
        alpha: stability index α ∈ (0, 2].
        size: output shape.
        scale: scale parameter (> 0).

    Returns:
        Variates of shape ``size``.

    Raises:
        ValueError: ``alpha`` outside (0, 2] or ``scale`` not > 0.
        TypeError: ``rng`` is not a ``numpy.random.Generator``.

    """
    rng = _check_rng(rng)
    alpha = _number("alpha", alpha, lambda a: 0.0 < a <= 2.0, "in (0, 2]")
    scale = _check_scale(scale)
    half = 0.5 * np.pi
    v = rng.uniform(-half, half, size)
    w = np.ones(1) if alpha == 1.0 else rng.standard_exponential(size)
    # the formula is computed by a compiled kernel, as the compiled tick computes it
    x = stable_variates(np.ravel(v), np.ravel(w), alpha).reshape(np.shape(v))
    return x * scale if scale != 1.0 else x


def stable_step_lengths(
    rng: np.random.Generator, alpha: float, size: Size, scale: float
) -> np.ndarray:
    """Step lengths ``|S_α| · scale`` of a Lévy (α < 2) or Brownian (α = 2) walk.

    The arguments and errors are :func:`symmetric_stable`'s, ``scale`` a length (m);
    the lengths are non-negative, and may be inf for tiny α.
    """
    scale = _check_scale(scale)
    return np.abs(symmetric_stable(rng, alpha, size)) * scale


@njit
def _wrapped_cauchy(u, rho):
    """The wrapped-Cauchy angle of the uniform ``u`` (inverse CDF), in [-π, π)."""
    theta = 2.0 * math.atan(((1.0 - rho) / (1.0 + rho)) * math.tan(math.pi * (u - 0.5)))
    return -math.pi if theta >= math.pi else theta


@njit
def wrapped_cauchy_angles(u, rho):
    """:func:`_wrapped_cauchy` of each uniform in ``u``."""
    out = np.empty(u.shape[0])
    for q in range(u.shape[0]):
        out[q] = _wrapped_cauchy(u[q], rho)
    return out


@njit(error_model="numpy")
def _stable(v, w, alpha):
    """Chambers–Mallows–Stuck: S_α(β = 0) of ``V ~ U(−π/2, π/2)``, ``W ~ Exp(1)``."""
    if alpha == 1.0:
        return math.tan(v)
    x = (math.sin(alpha * v) / math.cos(v) ** (1.0 / alpha)
         * (math.cos(v - alpha * v) / w) ** ((1.0 - alpha) / alpha))  # fmt: skip
    return 0.0 if x != x else x  # sin(αV) = 0 times inf: the symmetric limit is 0


@njit(error_model="numpy")
def stable_variates(v, w, alpha):
    """:func:`_stable` of each pair ``(v[q], w[q])`` (``w`` unused and may be empty for α = 1)."""
    out = np.empty(v.shape[0])
    for q in range(v.shape[0]):
        out[q] = _stable(v[q], w[q] if alpha != 1.0 else 1.0, alpha)
    return out
