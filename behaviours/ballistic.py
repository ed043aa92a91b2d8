"""Ballistic walks: straight ahead at cruise speed, a fresh random turn at obstacles."""

from __future__ import annotations

import numpy as np

from swarm_abm.behaviour import Behaviour, Param, RobotView, polar


class Ballistic(Behaviour):
    """The study's exploration walk, as its controller code does it (docs/model.md §6).

    Away from obstacles the force is ``speed`` straight ahead. While an
    obstacle is near (a proximity reading above the robot's threshold) it is
    ``speed`` at a fresh random angle every tick: a whole number of degrees
    drawn uniformly from 0 … 360, fed to the wheel mapping as it is. The angle is
    never negative, so the robot always turns counter-clockwise; above about
    3.6 rad both wheels clamp and it spins in place at full speed, and near 0
    it keeps pushing ahead, until the way is clear. :class:`BallisticUniform`
    draws the angle in [−π, π) instead.
    """

    kind = "walk"
    name = "ballistic"
    params = {
        "speed": Param(0.10, 0.0, 0.15, "force length, m/s (the cruise speed)", low_open=True),
    }

    @staticmethod
    def turn_angles(rng: np.random.Generator, count: int) -> np.ndarray:
        """``count`` force angles for robots near an obstacle (rad)."""
        return np.radians(rng.integers(0, 361, count).astype(np.float64))

    def forces(self, view: RobotView) -> np.ndarray:
        """Straight ahead, or a random turn where an obstacle is near."""
        angle = np.zeros(view.size)
        near = view.near_obstacle
        n_near = int(np.add.reduce(near))
        if n_near:
            angle[near] = self.turn_angles(view.rng, n_near)
        return polar(self.values["speed"], angle)

    def compiled_form(self) -> tuple[str, tuple[float, ...]]:
        """The compiled tick's kernel of this walk (swarm_abm.tick)."""
        return "ballistic", (self.values["speed"],)


class BallisticUniform(Ballistic):
    """Ballistic walk turning either way: at obstacles a fresh angle uniform in [−π, π).

    The plain reading of "pick a new direction uniformly at random": it turns
    left or right with equal chance, and by less than the study's walk does.
    """

    name = "ballistic_uniform"

    @staticmethod
    def turn_angles(rng: np.random.Generator, count: int) -> np.ndarray:
        """``count`` angles uniform in [−π, π) (rad)."""
        return rng.uniform(-np.pi, np.pi, count)

    def compiled_form(self) -> tuple[str, tuple[float, ...]]:
        """The compiled tick's kernel of this walk (swarm_abm.tick)."""
        return "ballistic_uniform", (self.values["speed"],)
