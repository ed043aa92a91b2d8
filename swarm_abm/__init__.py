"""swarm-abm: an agent-based simulator of foot-bot swarms on Mesa.

The public API is importable from the package root::

    from swarm_abm import SwarmModel, Behaviour, Param, polar, register, goodness

Names are loaded on first use, so ``import swarm_abm`` (and ``swarm-abm --help``)
stays fast.
"""

from __future__ import annotations

import os
import sys
from functools import cache
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("swarm-abm")
except PackageNotFoundError:  # pragma: no cover - running from a bare checkout
    __version__ = "0.0.0"


@cache
def _kernel_sources() -> str:
    """A digest of the compiled modules' sources: the kernel cache's folder name.

    Numba checks a cached function against its own file only, so after an edit
    of ``kernels.py`` the compiled tick (``tick.py``, which calls the kernels and
    takes the RAB channel numbers of ``sensors.py`` as constants) would load its
    old machine code; one folder per version of these files keeps every cached
    function consistent with the code. Computed once per process (the cache folder
    and the compiled tick's marker both name it).
    """
    import hashlib

    digest = hashlib.sha1()
    here = os.path.dirname(__file__)
    for name in ("kernels.py", "tick.py", "sensors.py"):
        try:
            with open(os.path.join(here, name), "rb") as f:
                digest.update(f.read())
        except OSError:  # pragma: no cover - an install without sources
            digest.update(name.encode())
    return digest.hexdigest()[:12]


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

    path = os.path.join(user_cache_dir("swarm-abm", appauthor=False), "kernels", _kernel_sources())
    os.environ["NUMBA_CACHE_DIR"] = path
    config = sys.modules.get("numba.core.config")
    if config is not None:  # numba was imported first: it read the environment already
        config.CACHE_DIR = path


_use_user_kernel_cache()

from swarm_abm.lazy import lazy_exports  # noqa: E402  (after the kernel cache is set)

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
    "compare": "swarm_abm.comparison",
    "read_results": "swarm_abm.store",
    "Comparison": "swarm_abm.comparison",
    "tune": "swarm_abm.tune",
    "Tuning": "swarm_abm.tune",
}


__getattr__, __dir__ = lazy_exports("swarm_abm", _API, globals())


__all__ = ["__version__", *_API]
