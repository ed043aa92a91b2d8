"""Phototaxis: head for the brightest light sensor."""

from __future__ import annotations

import numpy as np

from swarm_abm.behaviour import Behaviour, RobotView, polar


class Phototaxis(Behaviour):
    """Towards the brightest light sensor, length 1 − its reading (docs/model.md §6).

    A robot that sees no light at all (out of range or hidden) gets a unit
    vector straight ahead, so it keeps moving until the light comes into view
    instead of stopping for good.
    """

    kind = "taxis"
    name = "phototaxis"
    params = {}

    def forces(self, view: RobotView) -> np.ndarray:
        """Towards the brightest sensor; straight ahead when no light is seen."""
        light = view.light
        best = np.argmax(light, axis=1)
        value = light[np.arange(view.size), best]
        angle = np.where(value > 0.0, view.spec.light_angles[best], 0.0)
        return polar(1.0 - value, angle)

    def compiled_form(self) -> tuple[str, tuple[float, ...]]:
        """The compiled tick's kernel of phototaxis (swarm_abm.tick)."""
        return "phototaxis", ()
