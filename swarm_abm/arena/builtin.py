"""The built-in arena files: where they are, their names and what they say about themselves.

Listing them reads only each file's ``description``, so ``swarm-abm arenas`` does not
pay for geometry and validation; :func:`swarm_abm.arena.load_arena` validates a file
when it is used (and the test suite validates every built-in one).
"""

from __future__ import annotations

import tomllib
from functools import lru_cache
from importlib import resources
from importlib.resources.abc import Traversable


def builtin_file(name: str) -> Traversable:
    """The file of built-in arena ``name`` (inside the installed package)."""
    return resources.files("swarm_abm.arenas").joinpath(f"{name}.toml")


@lru_cache(maxsize=1)
def builtin_names() -> tuple[str, ...]:
    """Names of the built-in arenas, sorted."""
    names = [
        entry.name[: -len(".toml")]
        for entry in resources.files("swarm_abm.arenas").iterdir()
        if entry.name.endswith(".toml") and entry.is_file()
    ]
    return tuple(sorted(names))


def list_builtin_arenas() -> dict[str, str]:
    """List the arenas shipped with the package.

    Returns:
        A mapping from arena name (what :func:`~swarm_abm.arena.load_arena` accepts)
        to its one-line description, sorted by name.

    """
    return {
        name: str(tomllib.loads(builtin_file(name).read_text("utf-8")).get("description", ""))
        for name in builtin_names()
    }
