"""Experiments: a grid of run parameters, seeds from one root, as data (TOML).

An experiment file::

    name = "study"
    description = "the study's grid"
    seeds = 10            # runs per configuration
    root_seed = 1         # every run's seed comes from it

    [fixed]               # the same in every run
    arena = "side"
    ticks = 3000

    [grid]                # every combination runs
    robots = [20, 30, 40]
    cluster_size = [1, 3, 5]
    boxes = [0, 10, 20]

Any run parameter declared an ``axis`` (:func:`grid_parameters`: those of
:data:`swarm_abm.parameters.PARAMETERS` but ``agent_every`` and ``argos_seed``,
and every number of the state machine, :class:`~swarm_abm.controller.ControllerParams`,
e.g. ``p_return = [0.001, 0.002]``) may be fixed or a grid axis; the file's
schema (:func:`experiment_schema`, ``swarm-abm schema experiment``) is made
from the same declaration and checks the file. A walk's own
parameters are part of its value (``walk = ["levy:alpha=1.2", "levy:alpha=1.6"]``).
Walks are *paired*: every walk of a grid cell runs on the cell's seeds, as in
``swarm-abm compare``.
Cells are numbered in a fixed axis order (that of :func:`grid_parameters`, whatever
the file's order) and cell ``c``, replicate ``r`` gets seed
``paired_seeds(root_seed, cells, seeds)[c, r]``, so a run's seed depends on
the experiment alone, never on where or in which order it runs.

The package ships the study's experiments (:func:`builtin_experiments`):
``study`` (the default of ``swarm-abm sweep``), ``random_layouts``,
``arena_6x6`` and ``noise`` (one kind of ARGoS noise at a time, docs/model.md §4).
"""

from __future__ import annotations

import dataclasses
import itertools
import os
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any, Optional

from pydantic import Field, ValidationError, create_model

from swarm_abm.arena import load_arena
from swarm_abm.composition import load_composition, parse_walk
from swarm_abm.controller import ControllerParams
from swarm_abm.errors import (
    InvalidFileError,
    Problems,
    SwarmConfigError,
    UnknownNameError,
    did_you_mean,
)
from swarm_abm.noise import parse_noise
from swarm_abm.parameters import PARAMETERS as RUN_PARAMETERS
from swarm_abm.parameters import Parameter, axes, resolve, run_config
from swarm_abm.runner import RunConfig
from swarm_abm.schema import Table, Text, json_schema
from swarm_abm.sweep import Job, make_jobs


@cache
def _state_machine_parameters() -> dict[str, Parameter]:
    """Every number of the state machine (ControllerParams) but those a run sets itself."""
    out = {}
    for name, f in ControllerParams.model_fields.items():
        if name in RUN_PARAMETERS or not isinstance(f.default, int | float | str):
            continue
        kind = type(f.default)
        doc = f.description or "a state-machine parameter (docs/model.md section 5)"
        out[name] = Parameter(name, kind, doc, default=f.default,
                              minimum=0 if kind is int else None, state_machine=True)  # fmt: skip
    return out


def grid_parameters() -> dict[str, Parameter]:
    """The parameters a grid can vary, in the order cells are numbered.

    The run's (:data:`swarm_abm.parameters.PARAMETERS` that are an ``axis``) and the
    state machine's; ``experiment.PARAMETERS`` is the same.
    """
    return {**{n: RUN_PARAMETERS[n] for n in axes()}, **_state_machine_parameters()}


def __getattr__(name: str) -> Any:
    if name == "PARAMETERS":  # always the declaration's, never a copy of it
        return grid_parameters()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


#: The axis whose values are paired on the seeds of a cell.
PAIRED = "walk"
#: Keys of an experiment file's top level.
TOP_KEYS = ("name", "description", "seeds", "root_seed", "fixed", "grid")
#: Runs per configuration and root seed when a file or the flags do not say.
SEEDS = 10
ROOT_SEED = 1
#: The numbers of an experiment file's top level.
TOP = {p.name: p for p in (
    Parameter("seeds", int, "runs per configuration (and per walk)", default=SEEDS, minimum=1),
    Parameter("root_seed", int, "root of every run's seed", default=ROOT_SEED, minimum=0),
)}  # fmt: skip


@dataclass(frozen=True)
class Experiment:
    """A grid of runs.

    Attributes:
        name: a short name.
        values: every parameter set, with its values (one for a fixed parameter).
        seeds: runs per configuration (and per walk).
        root_seed: root of every run's seed.
        description: one line.
        source: where it was read from.

    """

    name: str
    values: Mapping[str, tuple]
    seeds: int = SEEDS
    root_seed: int = ROOT_SEED
    description: str = ""
    source: str = "<flags>"

    def cells(self) -> list[dict[str, Any]]:
        """Every combination of the values of the parameters but the walk, in a fixed order."""
        names = [n for n in grid_parameters() if n in self.values and n != PAIRED]
        combos = itertools.product(*(self.values[n] for n in names))
        return [dict(zip(names, combo, strict=True)) for combo in combos]

    def walks(self) -> tuple[str | None, ...]:
        """The walks paired in every cell (``None``: the controller's own)."""
        return tuple(self.values.get(PAIRED, (None,)))

    def jobs(self) -> list[Job]:
        """Every run: cells x replicates x walks, walks paired on each cell's seeds."""
        cells = [{walk or "default": _config(cell, walk) for walk in self.walks()}
                 for cell in self.cells()]  # fmt: skip
        return make_jobs(cells, self.seeds, self.root_seed)

    def with_values(self, **values: Sequence | None) -> Experiment:
        """The same experiment with some parameters' values replaced (``None``: kept)."""
        given = {k: v for k, v in values.items() if v is not None}
        new = {k: _check_values(k, v, "--" + k.replace("_", "-"), None) for k, v in given.items()}
        return dataclasses.replace(self, values={**self.values, **new})

    def manifest(self) -> dict[str, Any]:
        """What a results store records of the experiment that writes it (its grid).

        Every parameter's values in their order (the order numbers the cells, hence
        the seeds) and the root seed say which runs the grid holds; the seeds are how
        many replicates were asked for (a store of one grid may grow more).
        """
        values = {k: list(v) for k, v in self.values.items()}
        return {"experiment": self.name, "values": values, "root_seed": self.root_seed,
                "seeds": self.seeds}  # fmt: skip

    def describe(self) -> str:
        """``robots 20 30 40 x cluster_size 1 3 5 ...`` (the axes with several values)."""
        return describe_grid(self.values)


def describe_grid(values: Mapping[str, Sequence]) -> str:
    """``robots 20 30 40 x cluster_size 1 3 5 ...``: the axes of a grid with several values."""
    axes = [f"{k} {' '.join(str(v) for v in vals)}" for k, vals in values.items() if len(vals) > 1]
    return " x ".join(axes) or "one configuration"


def _config(cell: Mapping[str, Any], walk: str | None) -> RunConfig:
    """A cell's run: its run fields, and its state-machine parameters as ``params``."""
    machine = _state_machine_parameters()
    fields = {k: v for k, v in cell.items() if k not in machine}
    params = tuple((k, v) for k, v in cell.items() if k in machine)
    return run_config(**fields, walk=walk, params=params)


# ---------------------------------------------------------------- reading and checking


def _check_values(name: str, values: Any, key: str, source: str | None) -> tuple:
    """One parameter's values, checked and normalised (walks in their canonical form)."""
    param = grid_parameters().get(name)
    if param is None:
        raise _unknown_parameter(name, source, key)
    values = values if isinstance(values, list | tuple) else [values]
    if not values:
        raise _empty_axis(param, source, key, list(values))
    out, problems = [], Problems()
    for value in values:
        with problems.check():
            out.append(_normalise(name, param.check(value, key, source), key, source))
    problems.raise_any()
    if len(set(out)) < len(out):
        raise InvalidFileError(
            "a value is given twice",
            source=source,
            key=key,
            value=list(values),
            allowed="distinct values",
        )
    return tuple(out)


def _unknown_parameter(name: str, source: str | None, key: str) -> InvalidFileError:
    known = grid_parameters()
    return InvalidFileError(f"unknown parameter{did_you_mean(name, list(known))}",
                            source=source, key=key, allowed=", ".join(known))  # fmt: skip


def _empty_axis(param: Parameter, source: str | None, key: str, value: Any) -> InvalidFileError:
    allowed = f"a list of one or more values, each {param.allowed()}"
    return InvalidFileError("an empty grid axis: no run would have a value for it",
                            source=source, key=key, value=value, allowed=allowed)  # fmt: skip


def _normalise(name: str, value: Any, key: str, source: str | None) -> Any:
    """A walk in its canonical spelling; an arena or controller that can be loaded."""
    try:
        if name in _state_machine_parameters():
            ControllerParams(**{name: value})  # its own checks: ranges, allowed rules
        if name == "walk":
            return parse_walk(value).label()
        if name == "noise":
            return parse_noise(value, source=key).label()
        if name == "arena":
            load_arena(value)
        if name == "controller":
            load_composition(value)
    except SwarmConfigError as err:
        where = ": ".join(p for p in (err.source, err.key) if p and p not in ("--walk", name, key))
        problem = f"{where}: {err.problem}" if where else err.problem
        kind = InvalidFileError if type(err) is SwarmConfigError else type(err)
        raise kind(
            problem, source=source, key=key, value=err.value or value, allowed=err.allowed
        ) from None
    return value


def _relative_to(folder: Path, name: str, value: Any) -> Any:
    """A file path in an experiment file is read from the file's own folder."""
    if name not in ("arena", "controller") or not isinstance(value, str):
        return value
    if os.sep not in value and "/" not in value and not value.endswith(".toml"):
        return value  # a built-in name
    path = Path(value)
    return value if path.is_absolute() or not (folder / path).exists() else str(folder / path)


def experiment_from_dict(
    data: Mapping[str, Any], source: str = "<dict>", folder: Path | None = None
) -> Experiment:
    """Check an experiment file's content and build the :class:`Experiment`.

    Raises:
        InvalidFileError: on an unknown key, an empty or missing grid, a value of the
            wrong kind, or a key both fixed and in the grid; the message names the
            file, the key, the value and what is allowed. Every mistake of the file
            is raised at once (:func:`~swarm_abm.errors.together`): one line each,
            and each in the error's ``problems``.

    """
    problems = Problems()  # every mistake of the file, reported together
    failed: set[tuple] = set()  # (table, key) of the entries the schema refused
    try:
        parsed = experiment_schema().model_validate(data)
    except ValidationError as exc:
        parsed = None
        for error in exc.errors(include_url=False):
            failed.add(tuple(error["loc"][:2]))
            problems.add(_file_error(error, source))
    if data.get("grid") == {}:
        problems.add(_file_error({"type": "missing", "loc": ("grid",), "input": {}}, source))
    folder = folder or Path(".")
    values: dict[str, tuple] = {}
    for table in ("fixed", "grid"):  # each entry the schema took: normalised and checked
        entries = data.get(table)
        for key, value in entries.items() if isinstance(entries, Mapping) else ():
            if (table, key) in failed or (table,) in failed:
                continue  # reported
            with problems.check():
                if key in values:
                    raise InvalidFileError("both fixed and a grid axis", source=source,
                                           key=f"grid.{key}", allowed="one of the two")  # fmt: skip
                listed = [_relative_to(folder, key, v) for v in (value if table == "grid"
                                                                 else [value])]  # fmt: skip
                values[key] = _check_values(key, listed, f"{table}.{key}", source)
    problems.raise_any()
    return Experiment(name=parsed.name or Path(source).stem, values=values,
                      description=parsed.description, source=source, seeds=parsed.seeds,
                      root_seed=parsed.root_seed)  # fmt: skip


def _file_error(error: dict, source: str) -> InvalidFileError:
    """One of the schema's errors of an experiment file, in the project's words."""
    loc, kind, value = error["loc"], error["type"], error.get("input")
    key = ".".join(str(part) for part in loc[:2])
    known = grid_parameters()
    if loc[0] in ("fixed", "grid") and len(loc) > 1:
        table, name = loc[:2]
        param = known.get(name)
        if param is None:
            return _unknown_parameter(name, source, key)
        if kind == "too_short":
            return _empty_axis(param, source, key, value)
        if kind == "list_type":
            return InvalidFileError("a grid axis is a list of values", source=source, key=key,
                                    value=value, allowed=f"e.g. {name} = [{value!r}]")  # fmt: skip
        if table == "fixed" and isinstance(value, list):
            return InvalidFileError("a fixed parameter has one value; a list belongs in [grid]",
                                    source=source, key=key, value=value)  # fmt: skip
        return InvalidFileError("invalid value", source=source, key=key, value=value,
                                allowed=param.allowed())  # fmt: skip
    if loc == ("grid",) and kind == "missing":
        return InvalidFileError(
            "the grid is empty: there is nothing to run", source=source, key="grid", value=value,
            allowed="a [grid] table with one or more parameters, each a list of values; "
            f"parameters: {', '.join(known)}",
        )  # fmt: skip
    if loc[0] in ("fixed", "grid"):
        return InvalidFileError(f"expected a table [{loc[0]}]", source=source, key=key, value=value)
    if kind == "extra_forbidden":
        return InvalidFileError(f"unknown key{did_you_mean(key, TOP_KEYS)}", source=source,
                                key=key, allowed=", ".join(TOP_KEYS))  # fmt: skip
    param = TOP.get(key)
    allowed = param.allowed() if param else "text"
    return InvalidFileError("invalid value", source=source, key=key, value=value, allowed=allowed)


def experiment_schema() -> type:
    """The pydantic model of an experiment file, made from the parameters' declaration."""
    params = grid_parameters()

    def table(name: str, many: bool) -> type:
        return create_model(name, __base__=Table, **{n: (
            Optional[list[p.annotation()] if many else p.annotation()],  # noqa: UP045
            Field(None, min_length=1 if many else None, description=_described(p)),
        ) for n, p in params.items()})  # fmt: skip

    return create_model(
        "ExperimentFile", __base__=Table,
        name=(Optional[Text], Field(None, description="a short name (default: the file's)")),  # noqa: UP045
        description=(Text, Field("", description="one line")),
        **{n: (p.annotation(), Field(p.default, description=p.help)) for n, p in TOP.items()},
        fixed=(table("Fixed", False), Field(None, description="the same in every run")),
        grid=(table("Grid", True), Field(description="every combination runs")),
    )  # fmt: skip


def _described(p: Parameter) -> str:
    unit = f" [{p.unit}]" if p.unit else ""
    return f"{p.help}{unit} (default: {p.describe_default()})"


def experiment_json_schema() -> dict:
    """The JSON Schema of experiment files (``swarm-abm schema experiment``)."""
    text = "A grid of runs: fixed parameters, grid axes, seeds, root seed."
    return json_schema(experiment_schema(), "swarm-abm experiment file", text)


def _builtin_dir() -> Any:
    return resources.files("swarm_abm.experiments")


def _builtin_names() -> list[str]:
    files = sorted(entry.name for entry in _builtin_dir().iterdir())
    return [name[: -len(".toml")] for name in files if name.endswith(".toml")]


def builtin_experiments() -> dict[str, str]:
    """The experiment files shipped with the package: name -> description."""
    return {name: load_experiment(name).description for name in _builtin_names()}


def load_experiment(name_or_path: str | os.PathLike) -> Experiment:
    """A shipped experiment by name (``study``, ``random_layouts``, ``noise``...) or a file.

    Raises:
        SwarmConfigError: if the name is unknown, the file is missing or not TOML, or
            its content is invalid (see :func:`experiment_from_dict`).

    """
    text = os.fspath(name_or_path)
    if os.sep not in text and "/" not in text and not text.endswith(".toml"):  # a shipped one
        entry = _builtin_dir().joinpath(f"{text}.toml")
        if not entry.is_file():
            names = _builtin_names()
            raise UnknownNameError(
                f"unknown experiment{did_you_mean(text, names)}",
                key="--experiment",
                value=text,
                allowed=f"{', '.join(names)}, or a path to a .toml file",
            )
        raw, source, folder = entry.read_bytes(), f"{text}.toml", Path(".")
    else:
        path = Path(text)
        try:
            raw = path.read_bytes()
        except OSError as err:
            raise InvalidFileError(
                f"cannot read the experiment file ({err.strerror or err})",
                key="--experiment",
                value=text,
                allowed=f"{', '.join(_builtin_names())}, or a path to a .toml file",
            ) from None
        source, folder = text, path.parent
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
        raise InvalidFileError(f"not valid TOML: {err}", source=source) from None
    return experiment_from_dict(data, source=source, folder=folder)


__all__ = [
    "experiment_json_schema",
    "grid_parameters",
    "Experiment",
    "builtin_experiments",
    "experiment_from_dict",
    "load_experiment",
    "resolve",
]
