"""Shared helpers: crafted scenes in which the tests put robots where they want."""

from __future__ import annotations

import numpy as np
import pytest

from swarm_abm.arena import arena_from_dict
from swarm_abm.controller import ControllerParams
from swarm_abm.model import SwarmModel

FAR_LANDMARK = (1.6, -1.6)


def make_scene(
    robots: list[tuple[float, float, float, str]],
    *,
    landmarks: list[tuple[float, float]] | None = None,
    obstacles: list[dict] | None = None,
    controller: ControllerParams | None = None,
    seed: int = 0,
    horizon: int = 3000,
    robot=None,
    **arena,
) -> SwarmModel:
    """A basic-arena model with robots at given ``(x, y, heading, state)``.

    Args:
        robots: one tuple per robot.
        landmarks: landmark centres (default: one out of the way in a corner).
        obstacles: fixed obstacles as in an arena file.
        controller: controller parameters.
        seed: model seed.
        horizon: T.
        robot: the robots' :class:`~swarm_abm.robot.RobotSpec` (a foot-bot's by default).
        **arena: extra top-level arena tables (e.g. lights=[...]).
    """
    data = {
        "landmarks": {
            "layout": "explicit",
            "positions": [list(p) for p in (landmarks or [FAR_LANDMARK])],
        },
        "start": {"centre": [0.0, 0.0], "half_size": [0.5, 0.5]},
    }
    if obstacles:
        data["obstacles"] = obstacles
    data.update(arena)
    spec = arena_from_dict(data, source="<test scene>", name="scene")
    model = SwarmModel(
        arena=spec, robots=len(robots), boxes=0, params=controller, ticks=horizon, rng=seed,
        robot=robot,
    )  # fmt: skip
    xy = np.array([[r[0], r[1]] for r in robots], dtype=float)
    model.place(xy, np.array([r[2] for r in robots]), [r[3] for r in robots])
    return model


@pytest.fixture
def scene():
    """The :func:`make_scene` factory."""
    return make_scene
