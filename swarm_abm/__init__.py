"""swarm-abm: an agent-based simulator of foot-bot swarms on Mesa."""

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

__all__ = ["__version__"]
