"""The behaviour registry: names → behaviour classes, from entry points and decorators.

Behaviours come from the entry points of the group ``swarm_abm.behaviours`` of the
installed packages (the built-ins' way; discovered once per process, on the first
lookup; a plugin that fails to import is a :class:`PluginWarning`) or from the
decorator :func:`register`, for notebooks and scripts. Worker processes receive the
calling process's decorator registrations (:meth:`Registry.shipment`). A name claimed
twice by different code is an error; an unknown name answers with the close matches.
"""

from __future__ import annotations

import importlib.metadata as md
import inspect
import warnings
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from swarm_abm.behaviour import KINDS, Behaviour, Param, RobotView
from swarm_abm.errors import SwarmConfigError, UnknownNameError, did_you_mean

GROUP = "swarm_abm.behaviours"


class PluginWarning(UserWarning):
    """A behaviour plugin could not be loaded; the others still work."""


@dataclass(frozen=True)
class BehaviourSpec:
    """A registered behaviour.

    Attributes:
        name: registry name.
        factory: the Behaviour subclass (function plugins are wrapped in one).
        origin: where it comes from: "package version" for an entry point, the
            module name for a decorator.
        via: "entry point" or "decorator".
    """

    name: str
    factory: type[Behaviour]
    origin: str
    via: str

    @property
    def kind(self) -> str:
        """What the behaviour is for (walk, avoidance, taxis, other)."""
        return self.factory.kind

    @property
    def params(self) -> dict[str, Param]:
        """Declared parameters."""
        return self.factory.params

    @property
    def summary(self) -> str:
        """First line of the behaviour's docstring."""
        doc = inspect.getdoc(self.factory) or ""
        return doc.splitlines()[0] if doc else ""


@dataclass
class _Discovery:
    specs: dict[str, BehaviourSpec] = field(default_factory=dict)
    conflicts: dict[str, list[BehaviourSpec]] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)


def _check_class(obj: Any, name: str, where: str) -> type[Behaviour]:
    if not (inspect.isclass(obj) and issubclass(obj, Behaviour)):
        raise SwarmConfigError(f"{where}: {obj!r} is not a swarm_abm.behaviour.Behaviour subclass",
                               key=name)  # fmt: skip
    if obj.kind not in KINDS:
        raise SwarmConfigError(f"{where}: behaviour {name!r} has an unknown kind", key="kind",
                               value=obj.kind, allowed=", ".join(KINDS))  # fmt: skip
    return obj


class Registry:
    """Behaviour names and where they come from.

    Args:
        group: the entry-point group to discover.
        entry_points: a callable returning the entry points to load (tests pass
            a list of ``importlib.metadata.EntryPoint``); default: the installed ones.
    """

    def __init__(
        self, group: str = GROUP, entry_points: Callable[[], Iterable[md.EntryPoint]] | None = None
    ) -> None:
        self.group = group
        self._entry_points = entry_points or (lambda: md.entry_points(group=self.group))
        self._decorated: dict[str, BehaviourSpec] = {}
        self._discovery: _Discovery | None = None
        #: names registered in the calling process that could not be sent here, with why
        self._unshipped: dict[str, str] = {}

    def refresh(self) -> None:
        """Forget discovered entry points; the next lookup discovers them again."""
        self._discovery = None

    def _discover(self) -> _Discovery:
        if self._discovery is not None:
            return self._discovery
        found = _Discovery()
        for ep in self._entry_points():
            dist = getattr(ep, "dist", None)
            origin = f"{dist.name} {dist.version}" if dist is not None else ep.value
            try:
                factory = _check_class(ep.load(), ep.name, f"entry point {ep.name} = {ep.value}")
            except Exception as err:  # noqa: BLE001 - any import failure of a plugin
                msg = (f"behaviour plugin {ep.name!r} ({ep.value}, from {origin}) failed to "
                       f"load: {type(err).__name__}: {err}; "
                       "the other behaviours still work")  # fmt: skip
                found.failures.append(msg)
                warnings.warn(msg, PluginWarning, stacklevel=3)
                continue
            spec = BehaviourSpec(ep.name, factory, origin, "entry point")
            old = found.specs.get(ep.name)
            if old is not None and old.factory is not factory:
                found.conflicts.setdefault(ep.name, [old]).append(spec)
            else:
                found.specs[ep.name] = spec
        self._discovery = found
        return found

    @property
    def failures(self) -> list[str]:
        """Messages of the plugins that failed to load."""
        return list(self._discover().failures)

    def register(
        self,
        obj: Any = None,
        *,
        name: str | None = None,
        kind: str = "other",
        params: dict[str, Param] | None = None,
    ):
        """Register a behaviour class or a per-robot function (usable as a decorator).

        A :class:`~swarm_abm.behaviour.Behaviour` subclass is registered under ``name``
        (default: its ``name`` attribute) and returned. A function ``fn(robot, rng,
        memory, **params) -> (length, angle)`` is wrapped in a Behaviour subclass that
        calls it once per robot per tick, which is returned: ``robot`` has one robot's
        readings (``proximity``, ``light``, ``ground``, ``in_base``, ``near_obstacle``,
        ``heading``, ``position``, ``t``, ``spec``), ``rng`` is the model's generator,
        ``memory`` a per-robot dict emptied when the robot enters the state; the result
        is the force's length (m/s) and angle in the robot frame (rad).

        Args:
            obj: the class or function (omit to use as ``@register(name=...)``).
            name: registry name.
            kind: for functions: walk, avoidance, taxis or other.
            params: for functions: declared parameters.
        """
        if obj is None:
            return lambda target: self.register(target, name=name, kind=kind, params=params)
        if inspect.isclass(obj):
            key = name or obj.name
            factory = _check_class(obj, key, "register")
            if not key:
                raise SwarmConfigError(
                    "a behaviour needs a name",
                    key="name",
                    allowed="a name attribute or register(name=...)",
                )
            if name and name != obj.name:
                factory = type(obj.__name__, (obj,), {"name": name, "__module__": obj.__module__,
                                                      "__doc__": obj.__doc__})  # fmt: skip
        elif callable(obj):
            key = name or obj.__name__
            factory = function_behaviour(obj, name=key, kind=kind, params=params or {})
        else:
            raise SwarmConfigError("register() takes a Behaviour subclass or a function",
                                   key="register", value=obj)  # fmt: skip
        self._add(key, factory)
        return factory if not inspect.isclass(obj) else obj

    def _add(self, key: str, factory: type[Behaviour]) -> None:
        existing = self._decorated.get(key) or self._discover().specs.get(key)
        if existing is not None and not _same_definition(existing.factory, factory):
            raise SwarmConfigError(
                f"a behaviour named {key!r} is already registered (from {existing.origin})",
                key="name", value=key, allowed="a name not yet taken; see 'swarm-abm plugins'",
            )  # fmt: skip
        self._decorated[key] = BehaviourSpec(key, factory, factory.__module__, "decorator")

    def unregister(self, name: str) -> None:
        """Remove a decorator registration (entry points stay)."""
        self._decorated.pop(name, None)

    def shipment(self) -> bytes:
        """The decorator registrations of this process, for worker processes to :meth:`receive`.

        Classes are pickled with cloudpickle (by value when defined in ``__main__``, a
        notebook cell or a script); one that cannot be pickled travels as the reason,
        which a worker asked for it then gives instead of "unknown behaviour".
        """
        import cloudpickle

        items = []
        for name, spec in sorted(self._decorated.items()):
            try:
                items.append((name, cloudpickle.dumps(spec.factory), spec.origin))
            except Exception as err:  # noqa: BLE001 - any pickling failure is reported
                items.append((name, None, f"{type(err).__name__}: {err}".splitlines()[0]))
        return cloudpickle.dumps(items)

    def receive(self, shipment: bytes) -> None:
        """Register what :meth:`shipment` sent (in a worker process).

        A name the worker registered itself (a script's ``@register`` runs again when
        a spawned worker imports the script) keeps the worker's own class.
        """
        import pickle

        for name, blob, origin in pickle.loads(shipment):
            if name in self._decorated:
                continue
            if blob is None:
                self._unshipped[name] = origin
                continue
            try:
                factory = pickle.loads(blob)
            except Exception as err:  # noqa: BLE001 - reported when the behaviour is used
                self._unshipped[name] = f"{type(err).__name__}: {err}".splitlines()[0]
                continue
            self._decorated[name] = BehaviourSpec(name, factory, origin, "decorator")

    def names(self) -> list[str]:
        """Every registered name."""
        found = self._discover()
        return sorted({*found.specs, *found.conflicts, *self._decorated})

    def get(self, name: str) -> BehaviourSpec:
        """The behaviour registered as ``name``.

        Raises:
            SwarmConfigError: unknown (with the close matches) or claimed twice.
        """
        found = self._discover()
        if name in found.conflicts:
            origins = ", ".join(s.origin for s in found.conflicts[name])
            raise SwarmConfigError(f"behaviour {name!r} is registered by several packages "
                                   f"({origins})", key="behaviour", value=name,
                                   allowed="uninstall all but one of them")  # fmt: skip
        spec = self._decorated.get(name) or found.specs.get(name)
        if spec is None and name in self._unshipped:
            raise SwarmConfigError(
                f"behaviour {name!r} is registered in the calling process only, and could not "
                f"be sent to this worker process ({self._unshipped[name]})", key="behaviour",
                value=name, allowed="run it in one process (jobs=1, --jobs 1), or publish it "
                "in a package with a 'swarm_abm.behaviours' entry point",
            )  # fmt: skip
        if spec is None:
            names = self.names()
            problem = f"unknown behaviour {name!r}{did_you_mean(name, names, n=3)}"
            if not names:
                problem += "; no behaviours are registered: is swarm-abm installed (pip install .)?"
            raise UnknownNameError(problem, allowed=", ".join(names) or None)
        return spec

    def make(self, name: str, **params: Any) -> Behaviour:
        """A new instance of behaviour ``name`` with ``params`` over its defaults."""
        return self.get(name).factory(**params)

    def conflicts(self) -> dict[str, list[str]]:
        """Names claimed by several packages, with the packages (such names are unusable)."""
        return {name: [s.origin for s in specs]
                for name, specs in sorted(self._discover().conflicts.items())}  # fmt: skip

    def available(self) -> list[BehaviourSpec]:
        """Every usable behaviour, sorted by name (conflicting names left out)."""
        found = self._discover()
        merged = {**found.specs, **self._decorated}
        return [merged[k] for k in sorted(merged) if k not in found.conflicts]


def _same_definition(a: type, b: type) -> bool:
    """Same object, or the same class defined again (a re-run notebook cell)."""
    return a is b or (a.__module__ == b.__module__ and a.__qualname__ == b.__qualname__)


class RobotReading:
    """The readings of one robot, as a per-robot function behaviour sees them."""

    def __init__(self, view: RobotView, row: int) -> None:
        self._view = view
        self._row = row
        self.spec = view.spec

    def __getattr__(self, name: str):
        if name in ("proximity", "light", "ground", "in_base", "near_obstacle", "heading",
                    "position", "t"):  # fmt: skip
            return getattr(self._view, name)[self._row]
        raise AttributeError(name)


def function_behaviour(
    fn: Callable[..., tuple[float, float]], *, name: str, kind: str, params: dict[str, Param]
) -> type[Behaviour]:
    """Wrap a per-robot function as a Behaviour subclass (see :meth:`Registry.register`)."""
    if kind not in KINDS:
        raise SwarmConfigError("unknown behaviour kind", key="kind", value=kind,
                               allowed=", ".join(KINDS))  # fmt: skip

    def bind(self, n_robots: int) -> None:
        self.memory = [{} for _ in range(n_robots)]

    def reset(self, idx: np.ndarray) -> None:
        for i in idx.tolist():
            self.memory[i].clear()

    def forces(self, view: RobotView) -> np.ndarray:
        out = np.empty((view.size, 2))
        for row, i in enumerate(view.idx.tolist()):
            length, angle = fn(RobotReading(view, row), view.rng, self.memory[i], **self.values)
            out[row] = (length, angle)
        return out

    namespace = {
        "name": name, "kind": kind, "params": dict(params), "bind": bind, "reset": reset,
        "forces": forces, "__doc__": fn.__doc__, "__module__": fn.__module__,
        "__qualname__": fn.__qualname__, "function": staticmethod(fn),
    }  # fmt: skip
    return type(fn.__name__, (Behaviour,), namespace)


#: The process-wide registry.
REGISTRY = Registry()
register = REGISTRY.register
make = REGISTRY.make
get = REGISTRY.get
available = REGISTRY.available
