"""swarm-abm: an agent-based simulator of foot-bot swarms on Mesa.

The public API is importable from the package root::

    from swarm_abm import SwarmModel, Behaviour, Param, polar, register, goodness

Names are loaded on first use, so ``import swarm_abm`` (and ``swarm-abm --help``)
stays fast.
"""

from __future__ import annotations

import os
import sys
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("swarm-abm")
except PackageNotFoundError:  # pragma: no cover - running from a bare checkout
    __version__ = "0.0.0"


def _use_user_kernel_cache() -> None:
    """Cache the compiled kernels in the user's cache folder, never inside the package.

    Numba caches next to the source file by default, i.e. in
    ``site-packages/swarm_abm/__pycache__``: an install over an earlier one
    (``pip install -e .`` after ``pip install .``) then leaves that folder behind
    and Python imports it as an empty namespace package. ``NUMBA_CACHE_DIR``, when
    the user sets it, wins.
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    from platformdirs import user_cache_dir

    path = os.path.join(user_cache_dir("swarm-abm", appauthor=False), "kernels")
    os.environ["NUMBA_CACHE_DIR"] = path
    config = sys.modules.get("numba.core.config")
    if config is not None:  # numba was imported first: it read the environment already
        config.CACHE_DIR = path


_use_user_kernel_cache()

#: Public name -> the module that defines it.
_API = {
    "SwarmModel": "swarm_abm.model",
    "RunConfig": "swarm_abm.runner",
    "run_one": "swarm_abm.runner",
    "Behaviour": "swarm_abm.behaviour",
    "Param": "swarm_abm.behaviour",
    "RobotView": "swarm_abm.behaviour",
    "polar": "swarm_abm.behaviour",
    "register": "swarm_abm.registry",
    "ControllerParams": "swarm_abm.controller",
    "load_arena": "swarm_abm.arena",
    "goodness": "swarm_abm.metrics",
    "explored_curve": "swarm_abm.metrics",
    "worst_case": "swarm_abm.metrics",
    "summarise_runs": "swarm_abm.metrics",
    "cluster_weighted_goodness": "swarm_abm.metrics",
    "bootstrap_ci": "swarm_abm.metrics",
    "time_in_states": "swarm_abm.metrics",
    "SwarmConfigError": "swarm_abm.errors",
    "UnknownNameError": "swarm_abm.errors",
    "InvalidFileError": "swarm_abm.errors",
    "LayoutError": "swarm_abm.errors",
}


#: Modules that are called as functions: ``swarm_abm.compare(["levy", "ballistic"])``.
_CALLABLE_MODULES = ("compare",)


def __getattr__(name: str):
    module = _API.get(name)
    if module is None and name not in _CALLABLE_MODULES:
        raise AttributeError(f"module 'swarm_abm' has no attribute {name!r}")
    import importlib

    if module is None:
        return importlib.import_module(f"swarm_abm.{name}")  # the import binds it here
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_API, *_CALLABLE_MODULES])


__all__ = ["__version__", *_API, *_CALLABLE_MODULES]
