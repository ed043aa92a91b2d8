"""Phototaxis: head for the brightest light sensor."""

from __future__ import annotations

import numpy as np

from swarm_abm.behaviour import Behaviour, RobotView
from swarm_abm.compiling import njit


class Phototaxis(Behaviour):
    """Towards the brightest light sensor, length 1 − its reading (docs/model.md §6).

    A robot that sees no light at all (out of range or hidden) gets a unit
    vector at the first sensor's angle (7.5° left), as the study's motor schema's
    fallback did: it circles left until the light comes into view.
    """

    kind = "taxis"
    name = "phototaxis"
    params = {}

    def forces(self, view: RobotView) -> np.ndarray:
        """Towards the brightest sensor; the first sensor's angle when no light is seen."""
        out = np.empty((view.size, 2))
        phototaxis_forces(view.light, np.arange(view.size), view.spec.light.angles, out)
        return out

    def compiled_form(self) -> tuple[str, tuple[float, ...]]:
        """The compiled tick's kernel of phototaxis (swarm_abm.tick)."""
        return "phototaxis", ()


@njit
def phototaxis_forces(light, rows, angles, out):
    """Per row ``rows[q]`` of readings: towards the brightest sensor, length 1 − its reading.

    With every reading 0 the brightest is the first sensor (the study's fallback).
    """
    for q in range(rows.shape[0]):
        i = rows[q]
        best = 0
        for r in range(1, light.shape[1]):
            if light[i, r] > light[i, best]:
                best = r
        out[q, 0] = 1.0 - light[i, best]
        out[q, 1] = angles[best]  # no light seen: the first sensor's angle, length 1
