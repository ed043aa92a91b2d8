"""swarm-abm: an agent-based simulator of foot-bot swarms on Mesa.

The public API is importable from the package root::

    from swarm_abm import SwarmModel, Behaviour, Param, polar, register, goodness

Names are loaded on first use, so ``import swarm_abm`` (and ``swarm-abm --help``)
stays fast.
"""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("swarm-abm")
except PackageNotFoundError:  # pragma: no cover - running from a bare checkout
    __version__ = "0.0.0"


from swarm_abm.lazy import lazy_exports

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
    "validate": "swarm_abm.validation",
    "Validation": "swarm_abm.validation",
    "read_results": "swarm_abm.store",
    "Comparison": "swarm_abm.comparison",
    "tune": "swarm_abm.tune",
    "Tuning": "swarm_abm.tune",
}


__getattr__, __dir__ = lazy_exports("swarm_abm", _API, globals())


__all__ = ["__version__", *_API]
