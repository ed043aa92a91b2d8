"""Arenas: what an arena is, its file format, geometric checks and random placement.

An arena is a TOML file. :func:`load_arena` reads one (a built-in name such as
``"side"`` or a path to any ``.toml`` file) into an immutable :class:`ArenaSpec`;
:func:`build_layout` draws one concrete :class:`Layout` from it for one run
(random landmarks, random boxes, robot start poses), using only the generator it
is given. Built-in arenas live in the package ``swarm_abm.arenas``; list them with
:func:`list_builtin_arenas`. :func:`arena_from_dict` validates the same structure
given as a mapping (for arenas built in code).

Coordinates are metres. The space is centred at the origin: x in [-w/2, w/2],
y in [-h/2, h/2]; +y is north.


The package is split by concept: :mod:`.spec` (the data), :mod:`.fileformat`
(reading and validating files), :mod:`.checks` (geometric checks) and
:mod:`.placement` (the random layout of one run).
"""

from __future__ import annotations

from swarm_abm.arena.fileformat import (
    BUILTIN_DEFAULT,
    WALL_GAP,
    arena_from_dict,
    list_builtin_arenas,
    load_arena,
)
from swarm_abm.arena.placement import LAYOUT_REDRAWS, ROBOT_CLEARANCE, build_layout
from swarm_abm.arena.spec import LANDMARK_LAYOUTS, ArenaSpec, Layout, Light

__all__ = [
    "BUILTIN_DEFAULT",
    "LANDMARK_LAYOUTS",
    "LAYOUT_REDRAWS",
    "ROBOT_CLEARANCE",
    "WALL_GAP",
    "ArenaSpec",
    "Layout",
    "Light",
    "arena_from_dict",
    "build_layout",
    "list_builtin_arenas",
    "load_arena",
]
