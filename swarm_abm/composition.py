"""Controller files: which behaviours make each state's motor schema, as data.

A controller file is TOML::

    [states.exploring]                 # any state of the controller
    gain = 1.0                         # m/s per unit of the weighted sum (default 1)
    behaviours = [{ name = "levy", weight = 1.0, params = { alpha = 1.2 } }]

    [parameters]                       # optional: numbers of the state machine
    cluster_size = 3                   # (swarm_abm.controller.ControllerParams)

Each moving state (exploring, biased_exploration, returning) needs at least one
behaviour, and the states that stand still take none. The built-in file ``study.toml`` (in
``swarm_abm.behaviours``) is the study's composition and the default.
:meth:`Composition.with_walk` swaps the exploration walk (the behaviours of
kind "walk" in the exploring and biased-exploration states), which is what
``--walk NAME[:param=value,...]`` does.

A :class:`Composition` is plain data; :meth:`Composition.build` makes fresh
behaviour instances for one model (behaviours keep per-robot memory).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from swarm_abm import registry
from swarm_abm.behaviour import MotorSchema
from swarm_abm.controller import BIASED, EXPLORING, MOVING_STATES, STATES, ControllerParams
from swarm_abm.errors import InvalidFileError, SwarmConfigError

BUILTIN = "study"
WALK_STATES = (EXPLORING, BIASED)


@dataclass(frozen=True)
class BehaviourUse:
    """One behaviour in a motor schema: its name, weight and parameters."""

    name: str
    weight: float = 1.0
    params: Mapping[str, float] = field(default_factory=dict)

    def label(self) -> str:
        """``name:param=value,...`` (the form ``--walk`` takes)."""
        args = ",".join(f"{k}={v:g}" for k, v in self.params.items())
        return f"{self.name}:{args}" if args else self.name


@dataclass(frozen=True)
class StateSchema:
    """The motor schema of one state, as data."""

    behaviours: tuple[BehaviourUse, ...]
    gain: float = 1.0


@dataclass(frozen=True)
class Composition:
    """A controller file: motor schema per state and state-machine parameters."""

    source: str
    schemas: Mapping[str, StateSchema]
    parameters: Mapping[str, Any] = field(default_factory=dict)

    def with_walk(self, walk: BehaviourUse) -> Composition:
        """The same composition with ``walk`` as the exploration walk."""
        spec = registry.get(walk.name)
        if spec.kind != "walk":
            raise SwarmConfigError(
                f"behaviour {walk.name!r} is a {spec.kind} behaviour, not a walk",
                key="--walk", value=walk.name,
                allowed="a behaviour of kind 'walk' (see swarm-abm plugins)",
            )  # fmt: skip
        schemas = dict(self.schemas)
        for state in WALK_STATES:
            old = schemas.get(state, StateSchema(()))
            kept = tuple(b for b in old.behaviours if registry.get(b.name).kind != "walk")
            replaced = dataclasses.replace(
                walk,
                weight=next(
                    (b.weight for b in old.behaviours if registry.get(b.name).kind == "walk"), 1.0
                ),
            )
            schemas[state] = StateSchema((replaced, *kept), old.gain)
        return dataclasses.replace(self, schemas=schemas)

    def controller_params(self, **overrides: Any) -> ControllerParams:
        """The state machine's numbers: file ``[parameters]``, then ``overrides``."""
        values = {**self.parameters, **{k: v for k, v in overrides.items() if v is not None}}
        return ControllerParams(**values)

    def build(self) -> dict[str, MotorSchema]:
        """Fresh motor schemas (new behaviour instances) for one model."""
        return {
            state: MotorSchema(
                [(registry.make(b.name, **b.params), b.weight) for b in schema.behaviours],
                gain=schema.gain,
            )
            for state, schema in self.schemas.items()
        }

    def describe(self) -> str:
        """One line per state: ``state: gain x (w*name + ...)``."""
        lines = []
        for state, schema in self.schemas.items():
            terms = " + ".join(f"{b.weight:g}*{b.label()}" for b in schema.behaviours)
            lines.append(f"{state}: {schema.gain:g} x ({terms})")
        return "\n".join(lines)


def _fail(source: str, key: str, problem: str, value: Any = None, allowed: str | None = None):
    raise InvalidFileError(problem, source=source, key=key, value=value, allowed=allowed)


def _number(source: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        _fail(source, key, "expected a finite number", value)
    return float(value)


def _check_keys(source: str, prefix: str, table: Mapping, allowed: tuple[str, ...]) -> None:
    for key in table:
        if key not in allowed:
            _fail(source, f"{prefix}{key}", "unknown key", key, ", ".join(allowed))


def composition_from_dict(data: Mapping[str, Any], *, source: str = "<dict>") -> Composition:
    """Validate a controller given as a mapping with the file's structure."""
    if not isinstance(data, Mapping):
        _fail(source, "", "expected a table", data)
    _check_keys(source, "", data, ("states", "parameters"))
    states = data.get("states", {})
    if not isinstance(states, Mapping):
        _fail(source, "states", "expected a table of states", states)
    schemas: dict[str, StateSchema] = {}
    for state, table in states.items():
        key = f"states.{state}"
        if state not in STATES:
            _fail(source, key, "unknown state", state, ", ".join(STATES))
        if not isinstance(table, Mapping):
            _fail(source, key, "expected a table with 'behaviours' and 'gain'", table)
        _check_keys(source, f"{key}.", table, ("behaviours", "gain"))
        gain = _number(source, f"{key}.gain", table.get("gain", 1.0))
        uses = table.get("behaviours", [])
        if not isinstance(uses, list):
            _fail(source, f"{key}.behaviours", "expected a list of behaviour tables", uses)
        parsed = []
        for i, use in enumerate(uses):
            ukey = f"{key}.behaviours[{i}]"
            if not isinstance(use, Mapping):
                _fail(
                    source, ukey, 'expected a table like { name = "ballistic", weight = 1.0 }', use
                )
            _check_keys(source, f"{ukey}.", use, ("name", "weight", "params"))
            name = use.get("name")
            if not isinstance(name, str):
                _fail(source, f"{ukey}.name", "expected a behaviour name", name)
            params = use.get("params", {})
            if not isinstance(params, Mapping):
                _fail(source, f"{ukey}.params", "expected a table of parameters", params)
            item = BehaviourUse(
                name, _number(source, f"{ukey}.weight", use.get("weight", 1.0)), dict(params)
            )
            try:
                registry.make(item.name, **item.params)  # validates name and parameters
            except SwarmConfigError as err:
                _fail(source, ukey, err.problem, err.value, err.allowed)
            parsed.append(item)
        if parsed and state not in MOVING_STATES:
            _fail(source, f"{key}.behaviours", f"robots in {state!r} stand still, so its "
                  "behaviours would never run", allowed="behaviours for "
                  + ", ".join(MOVING_STATES))  # fmt: skip
        schemas[state] = StateSchema(tuple(parsed), gain)
    parameters = data.get("parameters", {})
    if not isinstance(parameters, Mapping):
        _fail(source, "parameters", "expected a table", parameters)
    names = ControllerParams.field_names()
    _check_keys(source, "parameters.", parameters, names)
    params = {k: tuple(v) if isinstance(v, list) else v for k, v in parameters.items()}
    try:
        ControllerParams(**params)
    except SwarmConfigError as err:
        _fail(source, f"parameters.{err.key}", err.problem, err.value, err.allowed)
    still = [s for s in MOVING_STATES if not (s in schemas and schemas[s].behaviours)]
    if still:
        _fail(source, "states", f"no behaviour moves the robots in {', '.join(still)}: they "
              "would stand still for good", allowed="at least one behaviour in each of "
              + ", ".join(MOVING_STATES))  # fmt: skip
    return Composition(source, schemas, params)


def load_composition(path: str | Path | None = None) -> Composition:
    """Read a controller file; None (or "study") is the built-in study composition."""
    if path is None or str(path) == BUILTIN:
        ref = resources.files("swarm_abm.behaviours").joinpath(f"{BUILTIN}.toml")
        source, raw = f"{BUILTIN}.toml (built-in)", ref.read_bytes()
    else:
        file = Path(path)
        source = str(file)
        if not file.is_file():
            _fail(source, "", "no such controller file", allowed="a path to a .toml file, or "
                  f"'{BUILTIN}' for the built-in one")  # fmt: skip
        raw = file.read_bytes()
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        _fail(source, "", f"not valid TOML: {err}")
    return composition_from_dict(data, source=source)


def parse_walk(text: str) -> BehaviourUse:
    """Parse ``NAME[:param=value,...]`` (the ``--walk`` syntax) and validate it."""
    name, _, rest = text.partition(":")
    params: dict[str, float] = {}
    for item in filter(None, rest.split(",")):
        key, eq, value = item.partition("=")
        if not eq:
            _fail(
                "--walk",
                text,
                "expected param=value after the name",
                item,
                "NAME[:param=value,...], e.g. levy:alpha=1.2,step_scale=0.3",
            )
        try:
            params[key.strip()] = float(value)
        except ValueError:
            _fail("--walk", f"{name}.{key.strip()}", "expected a number", value)
    use = BehaviourUse(name.strip(), 1.0, params)
    try:
        registry.make(use.name, **use.params)
    except SwarmConfigError as err:
        raise SwarmConfigError(
            err.problem, source="--walk", key=err.key, value=err.value, allowed=err.allowed
        ) from None
    return use
