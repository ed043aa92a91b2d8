"""``swarm-abm tune``: automatic tuning of the controller's numbers by racing (Optuna).

A *configuration* is a value for each tuned parameter: a state-machine number
(``p_return``) or a behaviour's ``STATE.BEHAVIOUR.PARAM``. An *instance* is a cell of
the experiment's grid and one of its seeds, numbered as in a sweep. Each Optuna trial
races one configuration over the instances in its own shuffled order until the
:class:`~optuna.pruners.WilcoxonPruner` stops it; the runs are sweep jobs written to a
:class:`~swarm_abm.store.ResultsStore`, and Optuna's journal beside it keeps the
tuner's state, so the same command resumes. docs/tune.md says what racing does, what
is deterministic and what :func:`tune` writes.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import sys
import time
import tomllib
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from swarm_abm import __version__, registry
from swarm_abm.arena import load_arena
from swarm_abm.composition import load_composition
from swarm_abm.console import Progress
from swarm_abm.controller import ControllerParams
from swarm_abm.errors import (
    InvalidFileError,
    Problems,
    SwarmConfigError,
    SwarmWarning,
    did_you_mean,
)
from swarm_abm.experiment import experiment_from_dict, grid_parameters
from swarm_abm.metrics import bootstrap_ci
from swarm_abm.outputs import make_output_dir
from swarm_abm.runner import run_one
from swarm_abm.schema import _plain, whole
from swarm_abm.store import ResultsStore, _alive, _write_atomic, run_key
from swarm_abm.sweep import (
    RunsFailedError,
    SweepInterrupted,
    Workers,
    check_layouts,
    run_sweep,
    stored_row,
)

#: The study's tuning space (``--param`` syntax, docs/tune.md): P1's shift and patience, P3,
#: the P4 constants, the reconnaissance and biased times; each range holds the study's value.
STUDY_SPACE = (
    "shift=0:2000",
    "patience=20:2000:log",
    "p_return=1e-4:1e-2:log",
    "lam=1:20:log",
    "kappa=1:100:log",
    "reconnaissance_ticks=1:200:log",
    "biased_ticks=10:1000:log",
)
#: Runs per trial before the pruner may stop it (irace's default first test).
FIRST_TEST = 5
#: p-value below which the pruner stops a trial worse than the best (Optuna's default).
PRUNE_P = 0.1
#: Runs a tuning may spend when ``--budget`` is not given.
BUDGET = 1000
#: Held-out seeds per test arena by default (instance seeds: the experiment's default).
TEST_SEEDS = 30
#: Keys of an experiment file's ``[tune]`` table.
TUNE_KEYS = ("params", "budget", "objective", "direction", "seed", "test_arena",
             "test_seeds")  # fmt: skip
DIRECTIONS = ("maximize", "minimize")
JOURNAL = "tune.journal"
SETTINGS = "tune.json"


# ---------------------------------------------------------------- the search space


@dataclass(frozen=True)
class Dimension:
    """One tuned parameter: a range (``low``..``high``, ``log``, ``integer``) or ``choices``."""

    name: str
    low: float | None = None
    high: float | None = None
    log: bool = False
    integer: bool = False
    choices: tuple | None = None

    def suggest(self, trial) -> Any:
        """The trial's value of this parameter (Optuna's ``suggest_*``)."""
        if self.choices is not None:
            return trial.suggest_categorical(self.name, list(self.choices))
        if self.integer:
            return trial.suggest_int(self.name, int(self.low), int(self.high), log=self.log)
        return trial.suggest_float(self.name, self.low, self.high, log=self.log)

    def contains(self, value: Any) -> bool:
        """Whether ``value`` is in the space (the starting controller's, to race it first)."""
        if self.choices is not None:
            return value in self.choices
        return self.low <= value <= self.high

    def range(self) -> str:
        """``LOW:HIGH[:log]`` or ``A,B,...``."""
        if self.choices is not None:
            return ",".join(str(c) for c in self.choices)
        return f"{self.low:g}:{self.high:g}" + (":log" if self.log else "")

    def spec(self) -> str:
        """The ``--param`` text of this dimension."""
        return f"{self.name}={self.range()}"

    @property
    def behaviour(self) -> bool:
        """A behaviour's parameter (``STATE.BEHAVIOUR.PARAM``), not the state machine's."""
        return "." in self.name


def _state_machine_names() -> dict[str, type]:
    """The state machine's numbers an experiment takes (experiment.PARAMETERS), with their type."""
    return {p.name: p.kind for p in grid_parameters().values() if p.state_machine}


def _behaviour_params(composition) -> dict[str, Any]:
    """``STATE.BEHAVIOUR.PARAM`` -> its :class:`~swarm_abm.behaviour.Param`, for a controller."""
    out = {}
    for state, schema in composition.schemas.items():
        for use in schema.behaviours:
            for pname, param in registry.get(use.name).factory.params.items():
                out[f"{state}.{use.name}.{pname}"] = param
    return out


def _number(text: str) -> float | int | str:
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def parse_dimension(text: str, *, key: str = "--param", source: str | None = None,
                    composition=None) -> Dimension:  # fmt: skip
    """A ``--param`` value: ``NAME=LOW:HIGH[:log]`` or ``NAME=A,B,...`` (choices), checked.

    Raises:
        SwarmConfigError: an unknown name, an empty or inverted range, a log range
            that reaches 0, an end the parameter does not allow.

    """
    name, eq, rest = text.partition("=")
    name = name.strip()
    if not eq or not rest.strip():
        raise SwarmConfigError("expected NAME=LOW:HIGH[:log] or NAME=A,B,...", source=source,
                               key=key, value=text,
                               allowed="e.g. p_return=1e-4:1e-2:log, biased_ticks=10:1000, "
                                       "p_return_rule=constant,time")  # fmt: skip
    if "," in rest:
        return check_dimension(name, [_number(v.strip()) for v in rest.split(",")],
                               key=key, source=source, composition=composition)  # fmt: skip
    parts = [p.strip() for p in rest.split(":")]
    log = len(parts) == 3 and parts[2] == "log"
    if len(parts) not in (2, 3) or (len(parts) == 3 and not log):
        raise SwarmConfigError("expected LOW:HIGH or LOW:HIGH:log", source=source,
                               key=f"{key} {name}", value=rest)  # fmt: skip
    try:
        low, high = float(parts[0]), float(parts[1])
    except ValueError:
        raise SwarmConfigError("the ends of a range are numbers", source=source,
                               key=f"{key} {name}", value=rest) from None  # fmt: skip
    return check_dimension(name, (low, high, log), key=key, source=source,
                           composition=composition)  # fmt: skip


def check_dimension(name: str, value: Any, *, key: str, source: str | None = None,
                    composition=None) -> Dimension:  # fmt: skip
    """A dimension from a name and ``(low, high, log)`` or a list of choices, checked.

    Against the parameter's declaration: its field of ControllerParams or behaviour's Param.
    """
    composition = composition or load_composition(None)
    machine = _state_machine_names()
    behaviours = _behaviour_params(composition)
    where = f"{key} {name}" if key.startswith("--") else key
    if name not in machine and name not in behaviours:
        known = [*machine, *behaviours]
        raise SwarmConfigError(f"unknown parameter{did_you_mean(name, known)}", source=source,
                               key=where, value=name,
                               allowed=", ".join(known))  # fmt: skip
    kind = machine.get(name, float)

    def allowed(v: Any) -> None:
        if name in machine:
            try:
                ControllerParams(**{name: v})
            except SwarmConfigError as err:
                raise SwarmConfigError(err.problem, source=source, key=where, value=v,
                                       allowed=err.allowed) from None  # fmt: skip
        elif not behaviours[name].check(v):
            raise SwarmConfigError("out of the parameter's range", source=source, key=where,
                                   value=v, allowed=behaviours[name].allowed())  # fmt: skip

    if isinstance(value, list | tuple) and not (len(value) == 3 and isinstance(value[2], bool)):
        if len(value) < 2 or len(set(value)) < len(value):
            raise SwarmConfigError("a categorical parameter needs two or more distinct values",
                                   source=source, key=where, value=list(value))  # fmt: skip
        for v in value:
            allowed(kind(v) if kind is float and isinstance(v, int) else v)
        return Dimension(name, choices=tuple(value))
    low, high, log = value
    if kind is str:
        raise SwarmConfigError("a parameter with named values takes a list of them, not a range",
                               source=source, key=where, value=f"{low:g}:{high:g}",
                               allowed="e.g. p_return_rule=constant,time")  # fmt: skip
    if kind is int and (low != int(low) or high != int(high)):
        raise SwarmConfigError("a whole-number parameter has whole-number ends", source=source,
                               key=where, value=f"{low:g}:{high:g}")  # fmt: skip
    if not low < high:
        problem = "an empty range" if low == high else "an inverted range (low above high)"
        raise SwarmConfigError(problem, source=source, key=where, value=f"{low:g}:{high:g}",
                               allowed="LOW:HIGH with LOW < HIGH")  # fmt: skip
    if log and low <= 0:
        raise SwarmConfigError("a log range must stay above 0", source=source, key=where,
                               value=f"{low:g}:{high:g}:log",
                               allowed="LOW > 0, or no :log")  # fmt: skip
    low, high = (int(low), int(high)) if kind is int else (float(low), float(high))
    for v in (low, high):
        allowed(v)
    return Dimension(name, low, high, log, integer=kind is int)


def _space_entry(name: str, value: Any, source: str, composition) -> Dimension:
    """One entry of ``[tune.params]``: ``"LOW:HIGH[:log]"``, a list of choices, or a table."""
    key = f"tune.params.{name}"
    if isinstance(value, str):
        return parse_dimension(f"{name}={value}", key=key, source=source, composition=composition)
    if isinstance(value, list):
        return check_dimension(name, value, key=key, source=source, composition=composition)
    if isinstance(value, Mapping):
        unknown = [k for k in value if k not in ("low", "high", "log")]
        ends = [value.get(k) for k in ("low", "high")]
        ok = all(isinstance(v, int | float) and not isinstance(v, bool) for v in ends)
        ok = ok and isinstance(value.get("log", False), bool)
        if unknown or not ok:
            raise InvalidFileError("expected a table { low = L, high = H, log = true|false }",
                                   source=source, key=key, value=dict(value),
                                   allowed="low and high numbers, log optional")  # fmt: skip
        triple = (float(value["low"]), float(value["high"]), value.get("log", False))
        return check_dimension(name, triple, key=key, source=source, composition=composition)
    raise InvalidFileError("expected \"LOW:HIGH[:log]\", a list of values or a table",
                           source=source, key=key, value=value)  # fmt: skip


# ---------------------------------------------------------------- the tuning problem


@dataclass(frozen=True)
class TuneSpec:
    """Everything a tuning is: its space, instances, objective, budget and test.

    Attributes:
        space: the tuned parameters.
        experiment: the instances' grid (cells) and seeds; the starting controller is
            its controller with its fixed state-machine numbers.
        budget: simulation runs the tuning may spend (the held-out test comes on top).
        objective: the results store's column that is optimised (per-run mean).
        direction: ``"maximize"`` or ``"minimize"``.
        seed: seeds the sampler and each trial's order of instances.
        test_arenas: arenas of the held-out test (the tuning's and any others).
        test_seeds: held-out seeds per test cell.
        source: where the spec came from.

    """

    space: tuple[Dimension, ...]
    experiment: Any
    budget: int = BUDGET
    objective: str = "goodness"
    direction: str = "maximize"
    seed: int = 1
    test_arenas: tuple[str, ...] = ()
    test_seeds: int = TEST_SEEDS
    source: str = "<flags>"

    @property
    def instances(self) -> int:
        """Runs of one full race: cells x seeds."""
        return len(self.experiment.cells()) * self.experiment.seeds

    def describe(self) -> str:
        """``"20 instances: arena side random x 10 seeds"``."""
        cells = self.experiment.describe()
        if cells == "one configuration":
            cells = f"arena {self.experiment.values.get('arena', ('side',))[0]}"
        return f"{self.instances} instances: {cells} x {self.experiment.seeds} seeds"

    def settings(self) -> dict:
        """What makes a tuning this one (``tune.json``): resuming checks it is the same."""
        return {"space": [d.spec() for d in self.space], "objective": self.objective,
                "direction": self.direction, "seed": self.seed,
                "instances": self.experiment.manifest()}  # fmt: skip


def make_spec(
    params: Sequence[str] | None = None,
    *,
    experiment: str | os.PathLike | None = None,
    budget: int | None = None,
    objective: str | None = None,
    direction: str | None = None,
    seed: int | None = None,
    test_arena: Sequence[str] | None = None,
    test_seeds: int | None = None,
    seeds: int | None = None,
    root_seed: int | None = None,
    **axes: Sequence | None,
) -> TuneSpec:
    """The tuning asked for: a file's ``[tune]``, ``[fixed]`` and ``[grid]``, then arguments.

    The arguments are :func:`tune`'s of the same names; each given one replaces the
    file's (``params`` the file's ``[tune.params]``; with neither, :data:`STUDY_SPACE`).

    Raises:
        SwarmConfigError: on any bad input, naming the file or flag, the key, the value
            and what is allowed.

    """
    if experiment is not None:
        path = Path(experiment)
        try:
            data = tomllib.loads(path.read_text(encoding="utf-8"))
        except OSError as err:
            raise InvalidFileError(f"cannot read the file ({err.strerror or err})",
                                   key="--experiment", value=str(path)) from None  # fmt: skip
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as err:
            raise InvalidFileError(f"not valid TOML: {err}", source=str(path)) from None
        source, folder = str(path), path.parent
    else:
        data = {"name": "tune", "grid": {"arena": ["side"]}}
        source, folder = "<flags>", None
    table = data.get("tune", {})
    if not isinstance(table, Mapping):
        raise InvalidFileError("expected a table [tune]", source=source, key="tune", value=table)
    problems = Problems()
    for key in table:
        if key not in TUNE_KEYS:
            problems.add(InvalidFileError(f"unknown key{did_you_mean(key, TUNE_KEYS)}",
                                          source=source, key=f"tune.{key}",
                                          allowed=", ".join(TUNE_KEYS)))  # fmt: skip
    problems.raise_any()
    rest = {k: v for k, v in data.items() if k != "tune"}
    grid = experiment_from_dict(rest, source=source, folder=folder).with_values(**axes)
    if seeds is not None:
        grid = dataclasses.replace(grid, seeds=whole(seeds, "--seeds", 1))
    if root_seed is not None:
        grid = dataclasses.replace(grid, root_seed=whole(root_seed, "--root-seed", 0))
    controllers = grid.values.get("controller", (None,))
    if len(controllers) > 1:
        raise SwarmConfigError("one controller is tuned at a time", key="controller",
                               value=list(controllers), allowed="one controller file")  # fmt: skip
    composition = load_composition(controllers[0])
    machine = _state_machine_names()
    for name in grid.values:
        if name in machine and len(grid.values[name]) > 1:
            raise SwarmConfigError("a state-machine number is the controller's, not an "
                                   "instance's: fix it or tune it", source=source,
                                   key=f"grid.{name}", value=list(grid.values[name]),
                                   allowed="[fixed] or [tune.params]")  # fmt: skip
    if "walk" in grid.values and len(grid.values["walk"]) > 1:
        raise SwarmConfigError("one walk is tuned at a time", source=source, key="grid.walk",
                               value=list(grid.values["walk"]), allowed="one walk")  # fmt: skip

    problems = Problems()
    space: dict[str, Dimension] = {}
    file_params = table.get("params", {})
    if not isinstance(file_params, Mapping):
        problems.add(InvalidFileError("expected a table [tune.params]", source=source,
                                      key="tune.params", value=file_params))  # fmt: skip
        file_params = {}
    for name, value in file_params.items():
        with problems.check():
            space[name] = _space_entry(name, value, source, composition)
    for text in params or ():
        with problems.check():
            dim = parse_dimension(text, composition=composition)
            space[dim.name] = dim
    if not file_params and not params:
        space = {d.name: d for d in (parse_dimension(t, composition=composition)
                                     for t in STUDY_SPACE)}  # fmt: skip
    for name in space:
        if name in grid.values:
            problems.add(SwarmConfigError("both tuned and set by the experiment", source=source,
                                          key=name, value=list(grid.values[name]),
                                          allowed="one of [fixed] and [tune.params]"))  # fmt: skip
    problems.raise_any()

    def pick(name: str, given: Any, default: Any) -> tuple[Any, str, str | None]:
        """A setting, with the key and file to name if it is wrong: the flag's, or the file's."""
        if given is not None:
            return given, "--" + name.replace("_", "-"), None
        return table.get(name, default), f"tune.{name}", source if name in table else None

    value, key, where = pick("budget", budget, BUDGET)
    budget = whole(value, key, 1, source=where)
    direction, key, where = pick("direction", direction, "maximize")
    if direction not in DIRECTIONS:
        raise SwarmConfigError("invalid value", source=where, key=key, value=direction,
                               allowed=" or ".join(DIRECTIONS))  # fmt: skip
    objective, key, where = pick("objective", objective, "goodness")
    if not isinstance(objective, str) or not objective:
        raise SwarmConfigError("expected a column name", source=where, key=key, value=objective)
    value, key, where = pick("seed", seed, 1)
    seed = whole(value, key, 0, source=where)
    value, key, where = pick("test_seeds", test_seeds, TEST_SEEDS)
    test_seeds = whole(value, key, 1, source=where)
    extra, key, where = pick("test_arena", test_arena, [])
    if isinstance(extra, str) or not all(isinstance(a, str) for a in extra):
        raise SwarmConfigError("expected a list of arenas", source=where, key=key, value=extra)
    for arena in extra:
        try:
            load_arena(arena)
        except SwarmConfigError as err:
            raise SwarmConfigError(err.problem, source=where, key=key, value=arena,
                                   allowed=err.allowed) from None  # fmt: skip
    arenas = tuple(dict.fromkeys([*grid.values.get("arena", ("side",)), *extra]))
    spec = TuneSpec(tuple(space.values()), grid, budget, objective, direction, seed, arenas,
                    test_seeds, source)  # fmt: skip
    if budget < spec.instances:
        raise SwarmConfigError("the budget is below one race", key="--budget", value=budget,
                               allowed=f"at least {spec.instances} runs (one configuration on "
                               f"every instance: {len(grid.cells())} cell(s) x {grid.seeds} "
                               "seeds)")  # fmt: skip
    return spec


# ---------------------------------------------------------------- configurations as runs


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int | float):
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {value!r} as TOML")


def controller_toml(composition, parameters: Mapping[str, Any],
                    behaviour: Mapping[str, Any] = (), header: str = "") -> str:  # fmt: skip
    """A controller file: ``composition``'s motor schemas and ``parameters``.

    ``behaviour`` sets behaviours' parameters (``STATE.BEHAVIOUR.PARAM`` -> value);
    ``parameters`` is the file's ``[parameters]`` table; ``header`` its comment.
    """
    behaviour = dict(behaviour)
    lines = [f"# {line}" for line in header.splitlines()]
    for state, schema in composition.schemas.items():
        lines += ["", f"[states.{state}]", f"gain = {_toml_value(float(schema.gain))}",
                  "behaviours = ["]  # fmt: skip
        for use in schema.behaviours:
            at = f"{state}.{use.name}."
            ours = {k[len(at) :]: v for k, v in behaviour.items() if k.startswith(at)}
            entry = {"name": use.name, "weight": float(use.weight)}
            if use.params or ours:
                entry["params"] = {**use.params, **ours}
            lines.append(f"    {_toml_value(entry)},")
        lines.append("]")
    lines += ["", "[parameters]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in parameters.items()]
    return "\n".join(lines).lstrip("\n") + "\n"


class _Configurations:
    """Turns a configuration (tuned values) into the instances' jobs."""

    def __init__(self, spec: TuneSpec, folder: Path) -> None:
        self.spec = spec
        self.folder = folder
        self.controller = spec.experiment.values.get("controller", (None,))[0]
        self.composition = load_composition(self.controller)
        self.base_jobs = spec.experiment.jobs()  # cell-major: instance i is base_jobs[i]

    def start(self) -> dict[str, Any]:
        """The starting controller's value of each tuned parameter."""
        params = self.composition.controller_params(**self.fixed())
        behaviours = _behaviour_params(self.composition)
        out = {}
        for dim in self.spec.space:
            if dim.behaviour:
                state, name, pname = dim.name.split(".")
                use = next(u for u in self.composition.schemas[state].behaviours if u.name == name)
                out[dim.name] = use.params.get(pname, behaviours[dim.name].default)
            else:
                out[dim.name] = getattr(params, dim.name)
        return out

    def fixed(self) -> dict[str, Any]:
        """The experiment's fixed state-machine numbers."""
        machine = _state_machine_names()
        return {k: v[0] for k, v in self.spec.experiment.values.items() if k in machine}

    def run_level(self) -> dict[str, Any]:
        """The cluster size and join rule of the instances, where all have the same."""
        names = ("cluster_size", "join")
        values = {n: {getattr(j.config, n) for j in self.base_jobs} for n in names}
        return {n: v.pop() for n, v in values.items() if len(v) == 1}

    def controller_for(self, values: Mapping[str, Any]) -> str | None:
        """The controller file a configuration runs: the base one, or a copy with its values.

        Copies go under ``controllers/``, named by content (so a run's key names its controller).
        """
        behaviour = {k: v for k, v in values.items() if "." in k}
        if not behaviour:
            return self.controller
        text = controller_toml(self.composition, self.composition.parameters, behaviour,
                               "a configuration of swarm-abm tune")  # fmt: skip
        digest = hashlib.sha256(text.encode()).hexdigest()[:16]
        path = self.folder / "controllers" / f"{digest}.toml"
        if not path.exists():
            path.parent.mkdir(parents=True, exist_ok=True)
            _write_atomic(text, path.parent, path.name)
        return str(path)

    def jobs(self, values: Mapping[str, Any], variant: str, base=None) -> list:
        """Every instance's job of a configuration (``base``: other instances' jobs)."""
        controller = self.controller_for(values)
        machine = tuple((k, v) for k, v in values.items() if "." not in k)
        out = []
        for job in self.base_jobs if base is None else base:
            config = dataclasses.replace(job.config, controller=controller,
                                         params=(*job.config.params, *machine))  # fmt: skip
            out.append(dataclasses.replace(job, config=config, variant=variant))
        return out


# ---------------------------------------------------------------- running rounds


class _Runner:
    """Runs rounds of jobs on one persistent :class:`~swarm_abm.sweep.Workers` pool.

    Each run is stored with its trial, and the store is flushed once a round is back,
    so a kill loses only the runs in flight.
    """

    def __init__(self, store, root_seed: int, objective: str, processes: int | None = None,
                 scheduler=None) -> None:  # fmt: skip
        self.store = store
        self.root_seed = root_seed
        self.objective = objective
        self.pool = Workers(processes, scheduler, batch=1)
        self.workers = self.pool.count
        self.rounds = self.simulated = 0
        self.values: dict[str, float] = {}  # run key -> objective, of the stored runs
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SwarmWarning)
            frame = store.read(["error", objective])
        if not frame.empty and objective in frame.columns:
            ok = frame[frame["error"].isna()] if "error" in frame.columns else frame
            self.values = dict(zip(ok["run_key"], ok[objective].astype(float), strict=True))

    def run(self, jobs: Sequence, trial: int) -> list[tuple[float | None, str | None]]:
        """Each job's objective (from the store if it ran before) or its error."""
        keys = [run_key(j.config, j.seed) for j in jobs]
        todo = [i for i, k in enumerate(keys) if k not in self.values]
        errors: dict[int, str] = {}
        outcomes = list(self.pool.outcomes([(i, jobs[i]) for i in todo]))  # the whole round
        for position, record, error in outcomes:
            row = stored_row(jobs[position], record, error, self.root_seed)
            row["trial"] = trial
            self.store.append(row)
            self.simulated += 1
            if record is None:
                errors[position] = error or "failed"
            else:
                value = row.get(self.objective)
                self.values[keys[position]] = math.nan if value is None else float(value)
        self.store.flush()
        self.rounds += 1
        if self.rounds % 100 == 0:
            self.store.compact()
        return [(None, errors[i]) if i in errors else (self.values[k], None)
                for i, k in enumerate(keys)]  # fmt: skip

    def close(self, abort: bool = False) -> None:
        """End the pool (at once on ``abort``) and flush and compact the store."""
        self.pool.close(abort)
        self.store.flush()
        self.store.compact()


# ---------------------------------------------------------------- the result


@dataclass
class Tuning:
    """What :func:`tune` found.

    Attributes:
        spec: the tuning.
        best: the best configuration (tuned parameter -> value) among the trials that
            ran the whole race.
        best_value: its mean objective over the instances.
        start: the starting controller's values of the tuned parameters.
        trials: one row per trial: number, state, race ("complete", "pruned", "cut"
            by the budget, "failed"), runs, mean objective, the values.
        test: the held-out test, one row per test arena.
        importances: parameter -> importance (the evaluator's name in ``importance_method``).
        runs_spent: runs the trials spent (the budget used); runs_simulated: of them,
            those simulated by this call (the others were in the store).
        wall_seconds: this call's wall time.
        files: what was written.

    """

    spec: TuneSpec
    best: dict[str, Any]
    best_value: float
    start: dict[str, Any]
    trials: pd.DataFrame
    test: pd.DataFrame
    importances: dict[str, float] = field(default_factory=dict)
    importance_method: str = ""
    runs_spent: int = 0
    runs_simulated: int = 0
    wall_seconds: float = 0.0
    out: Path | None = None
    files: list[Path] = field(default_factory=list)
    interrupted: bool = False

    def figure(self):
        """The convergence figure (``convergence.png``): best objective against runs spent."""
        return convergence_figure(self.trials, self.spec)

    def text(self) -> str:
        """What ``swarm-abm tune`` prints: the best configuration and the held-out test."""
        lines = [
            f"best of {len(self.trials)} trials ({self.runs_spent} runs): mean "
            f"{self.spec.objective} {self.best_value:.4f} on the tuning instances"
        ]
        width = max(len(d.name) for d in self.spec.space)
        lines.append(f"  {'parameter':<{width}}  {'start':>10}  {'best':>10}  range")
        for dim in self.spec.space:
            start, best = _fmt(self.start.get(dim.name)), _fmt(self.best.get(dim.name))
            lines.append(f"  {dim.name:<{width}}  {start:>10}  {best:>10}  {dim.range()}")
        if not self.test.empty:
            lines.append(f"held-out test ({self.spec.objective}, best - start, paired seeds):")
            for _, r in self.test.iterrows():
                lines.append(f"  {r['arena']}: {r['pairs']} seeds  start {r['start_mean']:.3f}  "
                             f"best {r['best_mean']:.3f}  difference {r['difference']:+.3f} "
                             f"[{r['low']:+.3f}, {r['high']:+.3f}]  Wilcoxon p = "
                             f"{r['p_value']:.2g}")  # fmt: skip
        if self.importances:
            ranked = sorted(self.importances.items(), key=lambda kv: -kv[1])
            lines.append(f"importance ({self.importance_method}): "
                         + ", ".join(f"{k} {v:.2f}" for k, v in ranked))  # fmt: skip
        return "\n".join(lines)


def _fmt(value: Any) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)


# ---------------------------------------------------------------- the library function


def _check_objective(spec: TuneSpec, configs: _Configurations) -> None:
    """The objective is a numeric column of the store's rows (a one-tick probe run says)."""
    job = configs.base_jobs[0]
    record, _ = run_one(dataclasses.replace(job.config, ticks=1), job.seed)
    numeric = [k for k, v in record.row().items()
               if isinstance(v, int | float) and not isinstance(v, bool)
               and k not in ("seed", "ticks", "agent_every")]  # fmt: skip
    if spec.objective not in numeric:
        hint = did_you_mean(spec.objective, numeric)
        raise SwarmConfigError(f"not a metric column of the results store{hint}",
                               key="--objective", value=spec.objective,
                               allowed=", ".join(numeric))  # fmt: skip


def _check_settings(folder: Path, spec: TuneSpec) -> int | None:
    """The round size of the folder's tuning (None: a new one); raise if it is another tuning."""
    path = folder / SETTINGS
    if not path.exists():
        return None
    try:
        old = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise InvalidFileError(f"not a tuning's settings ({err})", source=str(path),
                               allowed="the tune.json swarm-abm tune writes, or "
                                       "another --out") from None  # fmt: skip
    for key, value in spec.settings().items():
        if old.get(key) != value:
            raise SwarmConfigError(
                f"the folder holds another tuning ({key} {old.get(key)} there, {value} here)",
                key="--out",
                value=str(folder),
                allowed="the same tuning (a larger --budget extends it) or a new folder",
            )
    return int(old["round"])


def _write_settings(folder: Path, spec: TuneSpec, rounds: int) -> None:
    text = json.dumps({**spec.settings(), "round": rounds, "version": __version__}, indent=2)
    _write_atomic(text + "\n", folder, SETTINGS)


#: The process that tunes into a folder (one at a time, as one writes a store).
OWNER = ".tune.pid"


def _take_folder(folder: Path) -> None:
    """Claim the folder for this process; clear what a killed one left of the journal.

    That is its lock file (Optuna would wait 30 s to break it) and a last line cut short.

    Raises:
        SwarmConfigError: another running process tunes into the folder.

    """
    try:
        pid = int((folder / OWNER).read_text().strip())
    except (OSError, ValueError):
        pid = None
    if pid is not None and pid != os.getpid() and _alive(pid):
        raise SwarmConfigError(f"another swarm-abm tune (process {pid}) is writing the folder",
                               key="--out", value=str(folder),
                               allowed="wait for it to end, or another --out")  # fmt: skip
    _write_atomic(f"{os.getpid()}\n", folder, OWNER)
    journal = folder / JOURNAL
    for stale in folder.glob(JOURNAL + ".lock*"):
        stale.unlink(missing_ok=True)
    data = journal.read_bytes() if journal.exists() else b""
    if data and not data.endswith(b"\n"):  # a write cut by the kill: drop its piece
        os.truncate(journal, data.rfind(b"\n") + 1)


def _study(folder: Path, spec: TuneSpec):
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    _take_folder(folder)
    backend = optuna.storages.journal.JournalFileBackend(str(folder / JOURNAL))
    storage = optuna.storages.JournalStorage(backend)
    with warnings.catch_warnings():  # experimental since Optuna 3.6, and stable in use
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        pruner = optuna.pruners.WilcoxonPruner(p_threshold=PRUNE_P, n_startup_steps=FIRST_TEST)
    return optuna.create_study(study_name="tune", storage=storage, direction=spec.direction,
                               pruner=pruner, load_if_exists=True)  # fmt: skip


def _sampler(seed: int, number: int):
    """TPE seeded by the tuning's seed and the trial's number (so resuming changes nothing)."""
    import optuna

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return optuna.samplers.TPESampler(
            seed=int(np.random.SeedSequence([seed, number]).generate_state(1)[0]),
            multivariate=True, n_startup_trials=10,
        )  # fmt: skip


def _order(seed: int, number: int, n: int) -> list[int]:
    """A trial's order of instances: shuffled, so no trial overfits the first ones."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, number, 1]))
    return [int(i) for i in rng.permutation(n)]


def _race(trial, spec: TuneSpec, configs: _Configurations, runner: _Runner, rounds: int,
          room: int) -> None:  # fmt: skip
    """Race one trial over the instances (at most ``room`` runs) and tell the study its end."""
    import optuna

    values = {dim.name: dim.suggest(trial) for dim in spec.space}
    jobs = configs.jobs(values, f"trial-{trial.number}")
    frozen = next(t for t in trial.study.get_trials(deepcopy=False) if t.number == trial.number)
    seen = dict(frozen.intermediate_values)  # reported before a kill
    spent = 0
    order = _order(spec.seed, trial.number, len(jobs))
    outcome = "complete"
    owed = bool(seen)  # resumed: the check after the last round reported may be owed
    errors: list = []
    for start in range(0, len(order), rounds):
        todo = [i for i in order[start : start + rounds] if i not in seen]
        if not todo:  # reported before the kill
            continue
        if owed and len(todo) == len(order[start : start + rounds]) and trial.should_prune():
            outcome = "pruned"  # the check the kill came before (the same answer if after)
            break
        owed = False
        chunk = todo[: max(0, room - spent)]
        if not chunk:
            outcome = "cut"
            break
        results = runner.run([jobs[i] for i in chunk], trial.number)
        errors = [e for _, e in results if e is not None]
        for i, (value, _) in zip(chunk, results, strict=True):
            if value is not None:
                trial.report(value, i)
                seen[i] = value
        spent += len(chunk)
        if errors:
            trial.set_user_attr("error", errors[0])
            outcome = "failed"
            break
        if len(chunk) < len(todo):
            outcome = "cut"
            break
        if len(seen) < len(jobs) and trial.should_prune():
            outcome = "pruned"
            break
    trial.set_user_attr("race", outcome)
    trial.set_user_attr("runs", len(seen) + len(errors))  # what the budget counts
    if outcome in ("cut", "failed"):
        state = optuna.trial.TrialState.PRUNED if outcome == "cut" else optuna.trial.TrialState.FAIL
        trial.study.tell(trial, state=state)
    else:  # a pruned trial is told its mean so far (Optuna's advice for WilcoxonPruner)
        trial.study.tell(trial, float(np.mean(list(seen.values()))))


def runs_spent(study) -> int:
    """Runs the trials spent: each told trial's ``runs``, the running one's reported values."""
    return sum(int(t.user_attrs.get("runs", len(t.intermediate_values)))
               for t in study.get_trials(deepcopy=False))  # fmt: skip


def trials_frame(study) -> pd.DataFrame:
    """One row per trial: number, state, race, runs, mean objective, then the values."""
    rows = []
    for t in study.get_trials(deepcopy=False):
        rows.append({"trial": t.number, "state": t.state.name.lower(),
                     "race": t.user_attrs.get("race", "running"),
                     "runs": int(t.user_attrs.get("runs", len(t.intermediate_values))),
                     "value": t.value if t.value is not None else math.nan,
                     **t.params})  # fmt: skip
    frame = pd.DataFrame(rows)
    if not frame.empty:
        frame["runs_spent"] = frame["runs"].cumsum()
    return frame


def _best(frame: pd.DataFrame, spec: TuneSpec) -> pd.Series | None:
    complete = frame[(frame["race"] == "complete") & frame["value"].notna()]
    if complete.empty:
        return None
    values = complete["value"]
    return complete.loc[values.idxmax() if spec.direction == "maximize" else values.idxmin()]


def _importances(study, spec: TuneSpec) -> tuple[dict[str, float], str]:
    """Optuna's fANOVA importances (PED-ANOVA where scikit-learn is missing)."""
    import optuna

    try:
        import sklearn  # noqa: F401

        evaluator, name = optuna.importance.FanovaImportanceEvaluator(seed=spec.seed), "fANOVA"
    except ImportError:
        evaluator, name = optuna.importance.PedAnovaImportanceEvaluator(), "PED-ANOVA"
    complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
    if len(complete) < 2 or len(spec.space) < 2:
        return {}, name
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            found = optuna.importance.get_param_importances(study, evaluator=evaluator)
    except (RuntimeError, ValueError):
        return {}, name
    return {k: float(v) for k, v in found.items()}, name


def _held_out(spec: TuneSpec, configs: _Configurations, best_controller: str,
              store, processes, scheduler, progress: bool) -> pd.DataFrame:  # fmt: skip
    """Best (``best.toml``) against the start on fresh seeds of each test arena, paired."""
    from scipy.stats import wilcoxon

    seeds = spec.experiment.seeds
    grid = dataclasses.replace(spec.experiment.with_values(arena=list(spec.test_arenas)),
                               seeds=seeds + spec.test_seeds)  # fmt: skip
    fresh = [j for j in grid.jobs() if j.replicate >= seeds]  # never a tuning instance
    start = configs.jobs({}, "start", fresh)
    best = [dataclasses.replace(j, variant="best",
                                config=dataclasses.replace(j.config, controller=best_controller,
                                                           params=()))
            for j in fresh]  # fmt: skip
    outcome = run_sweep([*start, *best], store, root_seed=spec.experiment.root_seed,
                        processes=processes, scheduler=scheduler, progress=progress)  # fmt: skip
    if outcome.failed:
        raise RunsFailedError(outcome, None, "; the held-out test's runs are in the store "
                              "(the same command resumes)")  # fmt: skip
    stored = store.read([spec.objective]).set_index("run_key")[spec.objective]

    def values(jobs: list, arena: str) -> np.ndarray:  # start's and best's, paired in order
        keys = [run_key(j.config, j.seed) for j in jobs if j.config.arena == arena]
        return stored.loc[keys].to_numpy(dtype=float)

    rows = []
    rng = np.random.default_rng(spec.seed)
    for arena in spec.test_arenas:
        a, b = values(start, arena), values(best, arena)
        d = b - a
        low, high = bootstrap_ci(d, rng) if len(d) > 1 else (math.nan, math.nan)
        p = 1.0 if np.all(d == 0) else float(wilcoxon(b, a).pvalue)
        rows.append({"arena": arena, "pairs": len(d), "start_mean": float(a.mean()),
                     "best_mean": float(b.mean()), "difference": float(d.mean()),
                     "low": float(low), "high": float(high), "p_value": p,
                     "tuning_arena": arena in spec.experiment.values.get("arena", ())})  # fmt: skip
    return pd.DataFrame(rows)


def convergence_figure(frame: pd.DataFrame, spec: TuneSpec):
    """Best objective of the full races against runs spent; every trial's mean as a dot.

    Returns a matplotlib ``Figure`` (no pyplot: the user's backend is left alone).
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 3.8))
    ax = fig.subplots()
    done = frame[frame["value"].notna()]
    for race, marker in (("complete", "o"), ("pruned", "x")):
        part = done[done["race"] == race]
        ax.scatter(part["runs_spent"], part["value"], s=12, marker=marker, alpha=0.5,
                   label=f"{race} trials ({len(part)})")  # fmt: skip
    complete = done[done["race"] == "complete"]
    if not complete.empty:
        running = (complete["value"].cummax() if spec.direction == "maximize"
                   else complete["value"].cummin())  # fmt: skip
        x = [*complete["runs_spent"], done["runs_spent"].max()]  # on to the budget spent
        ax.step(x, [*running, running.iloc[-1]], where="post", color="k", label="best so far")
    ax.set_xlabel("simulation runs spent")
    ax.set_ylabel(f"mean {spec.objective} over the instances")
    ax.legend(fontsize=8, loc="lower right" if spec.direction == "maximize" else "upper right")
    fig.tight_layout()
    return fig


def _report(result: Tuning) -> str:
    spec = result.spec
    lines = ["# swarm-abm tune", "",
             f"Objective: mean `{spec.objective}` per run, {spec.direction}d, over "
             f"{spec.describe()} (root seed {spec.experiment.root_seed}). Optuna TPE "
             f"sampler (seed {spec.seed}), racing by its WilcoxonPruner (p < {PRUNE_P}, "
             f"after {FIRST_TEST} runs).", "",
             f"Budget {spec.budget} runs; spent {result.runs_spent} on "
             f"{len(result.trials)} trials "
             f"({int((result.trials['race'] == 'complete').sum())} complete races, "
             f"{int((result.trials['race'] == 'pruned').sum())} pruned); wall time of the "
             f"last call {result.wall_seconds:.0f} s.", "",
             "| parameter | start | best | range |", "| --- | --- | --- | --- |"]  # fmt: skip
    for dim in spec.space:
        start, best = _fmt(result.start.get(dim.name)), _fmt(result.best.get(dim.name))
        lines.append(f"| {dim.name} | {start} | {best} | {dim.range()} |")
    lines += ["", f"Best mean {spec.objective} on the tuning instances: {result.best_value:.4f}.",
              ""]  # fmt: skip
    if not result.test.empty:
        lines += ["## Held-out test", "",
                  f"`best.toml` against the starting controller on {spec.test_seeds} fresh seeds "
                  "per arena (never tuning instances), paired; 95 % bootstrap interval of the "
                  "mean difference, two-sided Wilcoxon signed-rank test.", "",
                  "| arena | seeds | start | best | difference [95 % CI] | p |",
                  "| --- | --- | --- | --- | --- | --- |"]  # fmt: skip
        for _, r in result.test.iterrows():
            lines.append(f"| {r['arena']} | {r['pairs']} | {r['start_mean']:.3f} | "
                         f"{r['best_mean']:.3f} | {r['difference']:+.3f} "
                         f"[{r['low']:+.3f}, {r['high']:+.3f}] | {r['p_value']:.2g} |")  # fmt: skip
        lines.append("")
    if result.importances:
        lines += [f"## Parameter importance ({result.importance_method})", "",
                  "| parameter | importance |", "| --- | --- |"]  # fmt: skip
        for k, v in sorted(result.importances.items(), key=lambda kv: -kv[1]):
            lines.append(f"| {k} | {v:.3f} |")
        lines.append("")
    lines += ["![convergence](convergence.png)", ""]
    return "\n".join(lines)


def tune(
    params: Sequence[str] | None = None,
    *,
    out: str | os.PathLike = "tune-results",
    store: str | os.PathLike | None = None,
    experiment: str | os.PathLike | None = None,
    budget: int | None = None,
    objective: str | None = None,
    direction: str | None = None,
    seed: int | None = None,
    seeds: int | None = None,
    root_seed: int | None = None,
    test_arena: Sequence[str] | None = None,
    test_seeds: int | None = None,
    jobs: int | None = None,
    scheduler=None,
    progress: bool = True,
    test: bool = True,
    **axes: Sequence | None,
) -> Tuning:
    """Tune the controller's numbers by racing; write ``best.toml`` and the report to ``out``.

    Args:
        params: tuned parameters, ``NAME=LOW:HIGH[:log]`` or ``NAME=A,B,...`` (default:
            the file's ``[tune.params]``, else :data:`STUDY_SPACE`).
        out: the output folder; ``tune.journal`` (the tuner's state) and ``tune.json``
            go there, and the results store (``out/store`` unless ``store``).
        store: the results store folder the runs are written to.
        experiment: an experiment file with a ``[tune]`` table.
        budget: simulation runs the tuning may spend (default 1000).
        objective: a metric column of the store (default ``goodness``).
        direction: ``"maximize"`` (default) or ``"minimize"``.
        seed: seeds the sampler and the order of instances (default 1).
        seeds: instance seeds per cell (default 10).
        root_seed: their root (default 1).
        test_arena: arenas of the held-out test besides the tuning's.
        test_seeds: held-out seeds per test arena (default 30).
        jobs: local worker processes (default: all cores).
        scheduler: a Dask scheduler address or client, instead of local processes.
        progress: show progress.
        test: run the held-out test.
        **axes: instance axes (``arena``, ``robots``, ``cluster_size``, ``boxes``,
            ``ticks``, ``controller``), lists of values as ``sweep``'s flags.

    Raises:
        SwarmConfigError: on bad input, before anything runs.
        SweepInterrupted: Ctrl-C, in a race or in the held-out test, once everything done
            so far is kept (the same call resumes); its ``partial`` is the :class:`Tuning`
            so far (``interrupted`` set).

    """
    started = time.perf_counter()
    spec = make_spec(params, experiment=experiment, budget=budget, objective=objective,
                     direction=direction, seed=seed, test_arena=test_arena,
                     test_seeds=test_seeds, seeds=seeds, root_seed=root_seed, **axes)  # fmt: skip
    if scheduler is not None and jobs is not None:
        raise SwarmConfigError("jobs is for local processes; a Dask cluster has its own workers",
                               key="--jobs", value=jobs,
                               allowed="--jobs or --scheduler, not both")  # fmt: skip
    folder = make_output_dir(Path(out), key="--out")
    configs = _Configurations(spec, folder)
    _check_objective(spec, configs)
    start = configs.start()
    check_layouts(configs.jobs(start, "start"))  # every instance, before anything runs
    rounds = _check_settings(folder, spec)
    results = ResultsStore(store if store is not None else folder / "store")
    runner = _Runner(results, spec.experiment.root_seed, spec.objective, jobs, scheduler)
    if rounds is None:  # a new tuning: one run per worker in each round, from now on
        rounds = runner.workers
        _write_settings(folder, spec, rounds)
    study = _study(folder, spec)
    import optuna

    if not study.get_trials(deepcopy=False) and all(d.contains(start[d.name]) for d in spec.space):
        study.enqueue_trial(start)  # the starting controller races first: the incumbent
    spent = runs_spent(study)
    if progress:
        plural = "es" if runner.workers > 1 else ""
        where = f"{runner.workers} local process{plural}" if scheduler is None else "Dask"
        state = optuna.trial.TrialState
        told = len(study.get_trials(deepcopy=False, states=(state.COMPLETE, state.PRUNED,
                                                            state.FAIL)))  # fmt: skip
        again = f"; resuming: {told} trials, {spent} runs done" if spent else ""
        k = len(spec.space)
        print(f"swarm-abm tune: {spec.describe()}, {k} parameter{'s' * (k != 1)}, budget "
              f"{spec.budget} runs, on {where}; results in {folder}{again}",
              file=sys.stderr, flush=True)  # fmt: skip
    bar = Progress(spec.budget, "run", "tuning", progress, warm=runner.workers,
                   measured=max(3, runner.workers), initial=spent)  # fmt: skip
    interrupted = False
    try:
        while spent < spec.budget:
            running = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,))
            number = running[0].number if running else len(study.get_trials(deepcopy=False))
            study.sampler = _sampler(spec.seed, number)
            # the trial a kill interrupted is taken up again
            trial = optuna.trial.Trial(study, running[0]._trial_id) if running else study.ask()
            _race(trial, spec, configs, runner, rounds, spec.budget - spent)
            used, spent = runs_spent(study) - spent, runs_spent(study)
            frame = trials_frame(study)
            best = _best(frame, spec)
            pruned = int((frame["race"] == "pruned").sum())
            best_text = "-" if best is None else f"{float(best['value']):.4g}"
            bar.update(units=used, note=f"trial {len(frame)}, {pruned} pruned, best {best_text}")
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
        runner.close(abort=interrupted)
    frame = trials_frame(study)
    best_row = _best(frame, spec)
    if best_row is None and not interrupted:
        raise SwarmConfigError("no configuration finished a race within the budget "
                               "(every trial failed or was cut)", key="--budget",
                               value=spec.budget, allowed="a larger budget")  # fmt: skip
    if interrupted:
        (folder / OWNER).unlink(missing_ok=True)
        partial = Tuning(spec, {}, math.nan, start, frame, pd.DataFrame(), runs_spent=spent,
                         runs_simulated=runner.simulated, out=folder,
                         wall_seconds=time.perf_counter() - started,
                         interrupted=interrupted)  # fmt: skip
        raise SweepInterrupted(partial, f"interrupted after {spent} runs; the same call resumes")
    best = {d.name: int(best_row[d.name]) if d.integer else _plain(best_row[d.name])
            for d in spec.space}  # fmt: skip
    best_file = folder / "best.toml"
    header = (f"The best configuration of swarm-abm tune {__version__} (trial "
              f"{int(best_row['trial'])}): mean {spec.objective} {best_row['value']:.4f} over "
              f"the {spec.describe()}\n({spec.direction}d); see report.md. Use it "
              f"with: swarm-abm run --controller {best_file}")  # fmt: skip
    machine = {**configs.composition.parameters, **configs.run_level(), **configs.fixed(),
               **{k: v for k, v in best.items() if "." not in k}}  # fmt: skip
    text = controller_toml(configs.composition, machine,
                           {k: v for k, v in best.items() if "." in k}, header)  # fmt: skip
    _write_atomic(text, folder, "best.toml")
    load_composition(best_file)  # what run --controller, sweep and validate accept
    importances, method = _importances(study, spec)
    test_frame = pd.DataFrame()
    if test:
        try:
            test_frame = _held_out(spec, configs, str(best_file), results, jobs, scheduler,
                                   progress)  # fmt: skip
        except SweepInterrupted:  # its runs are in the store: the partial is the tuning's
            (folder / OWNER).unlink(missing_ok=True)
            partial = Tuning(spec, best, float(best_row["value"]), start, frame, test_frame,
                             importances, method, spent, runner.simulated,
                             time.perf_counter() - started, folder, interrupted=True)  # fmt: skip
            raise SweepInterrupted(partial, f"interrupted in the held-out test after {spent} "
                                   "runs; the same call resumes") from None  # fmt: skip
    result = Tuning(spec, best, float(best_row["value"]), start, frame, test_frame, importances,
                    method, spent, runner.simulated, time.perf_counter() - started,
                    folder)  # fmt: skip
    frame.to_csv(folder / "trials.csv", index=False)
    convergence_figure(frame, spec).savefig(folder / "convergence.png", dpi=120)
    pd.DataFrame({"parameter": list(importances), "importance": list(importances.values())}
                 ).to_csv(folder / "importances.csv", index=False)  # fmt: skip
    if not test_frame.empty:
        test_frame.to_csv(folder / "test.csv", index=False)
    (folder / "report.md").write_text(_report(result))
    result.files = [folder / n for n in ("best.toml", "trials.csv", "convergence.png",
                                         "importances.csv", "test.csv", "report.md")
                    if (folder / n).exists()]  # fmt: skip
    (folder / OWNER).unlink(missing_ok=True)  # the folder is free again
    return result


class _CallableModule(type(sys)):
    """This module, callable: ``swarm_abm.tune(...)`` is :func:`tune` however it was imported."""

    def __call__(self, *args: Any, **kwargs: Any) -> Tuning:
        return tune(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule


__all__ = ["STUDY_SPACE", "Dimension", "TuneSpec", "Tuning", "make_spec", "parse_dimension",
           "tune"]  # fmt: skip
