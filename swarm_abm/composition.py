"""Controller files: which behaviours make each state's motor schema, as data.

A controller file is TOML::

    [states.exploring]                 # any state of the controller
    gain = 1.0                         # m/s per unit of the weighted sum (default 1)
    behaviours = [{ name = "levy", weight = 1.0, params = { alpha = 1.2 } }]

    [parameters]                       # optional: numbers of the state machine
    cluster_size = 3                   # (swarm_abm.controller.ControllerParams)

    [sensors.proximity]                # optional: noise as ARGoS puts it on a
    noise_level = 0.05                 # controller's devices (swarm_abm.noise)
    [actuators.differential_steering]
    factor_stddev = 0.1

Each moving state needs at least one behaviour; the states that stand still take
none. The built-in ``study.toml`` (in ``swarm_abm.behaviours``) is the default. A
:class:`Composition` is plain data; :meth:`Composition.build` makes fresh behaviour
instances (they keep per-robot memory) for one model.
"""

from __future__ import annotations

import dataclasses
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import networkx as nx
from pydantic import Field, create_model

from swarm_abm import registry
from swarm_abm.behaviour import MotorSchema
from swarm_abm.controller import (
    BIASED,
    EXPLORING,
    MOVING_STATES,
    STATES,
    ControllerParams,
    StateMachineNumbers,
    study_controller,
)
from swarm_abm.errors import InvalidFileError, SwarmConfigError
from swarm_abm.noise import DEVICES, Noise
from swarm_abm.schema import Finite, Table, Text, json_schema, validate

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
    noise: Noise = Noise()

    def with_walk(self, walk: BehaviourUse) -> Composition:
        """The same composition with ``walk`` as the exploration walk (``--walk``).

        It replaces the behaviours of kind "walk" in the exploring and
        biased-exploration states, and takes the weight of the first.
        """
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
            weights = [b.weight for b in old.behaviours if registry.get(b.name).kind == "walk"]
            replaced = dataclasses.replace(walk, weight=weights[0] if weights else 1.0)
            schemas[state] = StateSchema((replaced, *kept), old.gain)
        return dataclasses.replace(self, schemas=schemas)

    def controller_params(self, **overrides: Any) -> ControllerParams:
        """The state machine's numbers: file ``[parameters]``, then ``overrides``."""
        values = {**self.parameters, **{k: v for k, v in overrides.items() if v is not None}}
        return ControllerParams(**values)

    def state_machine(self, params: ControllerParams) -> nx.DiGraph:
        """The graph the robots execute: the study's state machine with ``params``.

        What a model runs (``model.machine.graph``), built without a model: the
        state-machine diagram needs no swarm, arena or layout.
        """
        return study_controller(params, self.build())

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


def _check_use(name: str, params: Mapping, source: str, key: str | None, error: type) -> None:
    """Make behaviour ``name`` with ``params`` (it checks them); its errors as ``error``s."""
    try:
        registry.make(name, **params)
    except SwarmConfigError as err:
        raise error(
            err.problem, source=source, key=key or err.key, value=err.value, allowed=err.allowed
        ) from None


class BehaviourEntry(Table):
    """One behaviour of a state's motor schema."""

    name: Text = Field(description="a behaviour name (swarm-abm plugins)")
    weight: Finite = Field(1.0, description="weight of its force in the sum")
    params: dict[str, Any] = Field(
        {}, description="its parameters over their defaults (checked by the behaviour)"
    )


class StateEntry(Table):
    """The motor schema of one state."""

    gain: Finite = Field(1.0, description="m/s per unit of the weighted sum of forces")
    behaviours: list[BehaviourEntry] = Field([], description="the behaviours whose forces add")


#: ``[states]``: one optional table per state of the controller (names from the controller).
StatesTable = create_model(
    "StatesTable",
    __base__=Table,
    __doc__="The motor schema of each state; the moving states need at least one behaviour.",
    **{state: (StateEntry | None, None) for state in STATES},
)


def _device_tables(kind: str) -> type[Table]:
    """``[sensors]`` or ``[actuators]``: a table per noisy device, with ARGoS's attributes."""
    devices = {}
    for device, (k, _, settings) in DEVICES.items():
        if k != kind:
            continue
        fields = {s.name: (s.annotation() | None,
                           Field(None, description=f"{s.help} (no noise: {s.default:g}"
                                 f"{' ' + s.unit if s.unit else ''})"))
                  for s in settings}  # fmt: skip
        doc = f"ARGoS's noise of the {device} device."
        model = create_model(f"{device}_noise", __base__=Table, __doc__=doc, **fields)
        devices[device] = (model | None, None)
    return create_model(f"{kind.capitalize()}Table", __base__=Table,
                        __doc__=f"Noise of the {kind}, as ARGoS puts it on a controller's "
                        "devices (docs/model.md section 4)", **devices)  # fmt: skip


SensorsTable = _device_tables("sensors")
ActuatorsTable = _device_tables("actuators")


class ControllerFile(Table):
    """A controller file: motor schema per state, the state machine's numbers, noise."""

    states: StatesTable = Field(StatesTable(), description="motor schema per state")
    parameters: StateMachineNumbers = Field(
        StateMachineNumbers(), description="the state machine's numbers (defaults: the study's)"
    )
    sensors: SensorsTable = Field(SensorsTable(), description="noise of the sensors (off)")
    actuators: ActuatorsTable = Field(ActuatorsTable(), description="noise of the wheels (off)")


def controller_json_schema() -> dict:
    """The JSON Schema of controller files (``swarm-abm schema controller``).

    Each behaviour entry is one of the registered behaviours, with its own
    parameters, so an editor completes names and parameter names and checks ranges.
    """
    about = "A controller for swarm-abm (TOML): motor schemas per state, state-machine numbers."
    schema = json_schema(ControllerFile, "swarm-abm controller file", about)
    entry = schema["$defs"]["BehaviourEntry"]
    options = []
    for spec in registry.available():
        params = spec.factory.params_model().model_json_schema()
        params.pop("title", None)
        options.append({
            "type": "object",
            "title": spec.name,
            "description": f"{spec.kind}: {spec.summary}",
            "additionalProperties": False,
            "required": ["name"],
            "properties": {**entry["properties"], "name": {"const": spec.name},
                           "params": params},
        })  # fmt: skip
    schema["$defs"]["BehaviourEntry"] = {"description": entry.get("description", ""),
                                         "oneOf": options}  # fmt: skip
    return schema


def composition_from_dict(data: Mapping[str, Any], *, source: str = "<dict>") -> Composition:
    """Validate a controller given as a mapping with the file's structure."""
    f: ControllerFile = validate(ControllerFile, data, source=source)
    schemas: dict[str, StateSchema] = {}
    for state in STATES:
        entry = getattr(f.states, state)
        if entry is None:
            continue
        key = f"states.{state}"
        uses = []
        for i, use in enumerate(entry.behaviours):
            _check_use(use.name, use.params, source, f"{key}.behaviours[{i}]", InvalidFileError)
            uses.append(BehaviourUse(use.name, use.weight, dict(use.params)))
        if uses and state not in MOVING_STATES:
            _fail(source, f"{key}.behaviours", f"robots in {state!r} stand still, so its "
                  "behaviours would never run", allowed="behaviours for "
                  + ", ".join(MOVING_STATES))  # fmt: skip
        schemas[state] = StateSchema(tuple(uses), entry.gain)
    still = [s for s in MOVING_STATES if not (s in schemas and schemas[s].behaviours)]
    if still:
        _fail(source, "states", f"no behaviour moves the robots in {', '.join(still)}: they "
              "would stand still for good", allowed="at least one behaviour in each of "
              + ", ".join(MOVING_STATES))  # fmt: skip
    parameters = f.parameters.model_dump(include=f.parameters.model_fields_set)
    noise = {(device, name): value
             for tables in (f.sensors, f.actuators)
             for device, table in tables.model_dump(exclude_none=True).items()
             for name, value in table.items()}  # fmt: skip
    return Composition(source, schemas, parameters, Noise.of(noise))


def load_composition(path: str | Path | None = None) -> Composition:
    """Read a controller file; None (or "study") is the built-in study composition."""
    if path is None or str(path) == BUILTIN:
        ref = resources.files("swarm_abm.behaviours").joinpath(f"{BUILTIN}.toml")
        source, raw = f"{BUILTIN}.toml (built-in)", ref.read_bytes()
    else:
        file = Path(path)
        source = str(file)
        if not file.is_file():
            _fail(source, "", "a folder, not a controller file" if file.is_dir() else
                  "no such controller file", allowed="a path to a .toml file, or "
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
            example = "NAME[:param=value,...], e.g. levy:alpha=1.2,step_scale=0.3"
            _fail("--walk", text, "expected param=value after the name", item, example)
        try:
            params[key.strip()] = float(value)
        except ValueError:
            _fail("--walk", f"{name}.{key.strip()}", "expected a number", value)
    use = BehaviourUse(name.strip(), 1.0, params)
    _check_use(use.name, use.params, "--walk", None, SwarmConfigError)
    return use
