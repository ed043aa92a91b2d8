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
(reading and validating files), :mod:`.checks` (geometric checks),
:mod:`.placement` (the random layout of one run) and :mod:`.builtin` (the
built-in files).
"""

from __future__ import annotations

from swarm_abm.lazy import lazy_exports

#: Public name -> module; imported on first use, so listing the built-in arenas
#: does not import geometry and validation.
_EXPORTS = {
    "BUILTIN_DEFAULT": "swarm_abm.arena.fileformat",
    "WALL_GAP": "swarm_abm.arena.fileformat",
    "arena_from_dict": "swarm_abm.arena.fileformat",
    "load_arena": "swarm_abm.arena.fileformat",
    "list_builtin_arenas": "swarm_abm.arena.builtin",
    "LAYOUT_REDRAWS": "swarm_abm.arena.placement",
    "ROBOT_CLEARANCE": "swarm_abm.arena.placement",
    "build_layout": "swarm_abm.arena.placement",
    "LANDMARK_LAYOUTS": "swarm_abm.arena.spec",
    "ArenaSpec": "swarm_abm.arena.spec",
    "Layout": "swarm_abm.arena.spec",
    "Light": "swarm_abm.arena.spec",
}

__all__ = sorted(_EXPORTS)


__getattr__, __dir__ = lazy_exports("swarm_abm.arena", _EXPORTS, globals())
