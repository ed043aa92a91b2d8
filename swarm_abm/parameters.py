"""Every run parameter, declared once: name, type, unit, default, range, help.

:data:`PARAMETERS` is the one list of what defines a run (the seed aside). The
command line's flags (``--cluster-size``), the experiment files' keys and JSON
Schema, the fields of :class:`~swarm_abm.runner.RunConfig` (the keywords it
gives :class:`~swarm_abm.model.SwarmModel`), the browser app's controls and the
results store's columns are all made from it, under one name each. A parameter
whose default is a file's (``given_by``: the arena file's box count, the
controller file's cluster size and join rule) is None until :func:`resolve`
sets it from that file, the one place where "None means the file's value" is
decided. This module imports nothing heavy, so ``swarm-abm --help`` stays fast.
"""

from __future__ import annotations

import argparse
import dataclasses
import secrets
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from typing import Annotated, Any

from swarm_abm import defaults


@dataclass(frozen=True)
class Parameter:
    """One run parameter.

    Attributes:
        name: its one name: keyword, file key, results column (flag: ``--`` and dashes).
        kind: ``int``, ``float`` or ``str``.
        help: what it is, in a few words (the flag's help, the schema's description).
        default: its value when not given (None: see ``given_by`` or ``default_text``).
        given_by: ``"arena"`` or ``"controller"``: the file whose value a run takes when
            it gives none.
        default_text: the default in words, where it is not a value.
        unit: the unit of a value.
        minimum: the smallest value of a number.
        choices: the allowed values of a text.
        metavar: what the flag's value is called in ``--help``.
        axis: an experiment may fix it or vary it (a ``sweep`` flag takes several values).
        control: the browser app's input for it (``"Select"``, ``"SliderInt"``), if any.
        label: the input's label (default: the name, with spaces).
        state_machine: a number of the state machine (a run's ``params``).

    """

    name: str
    kind: type
    help: str
    default: Any = None
    given_by: str | None = None
    default_text: str | None = None
    unit: str = ""
    minimum: int | None = None
    choices: tuple[str, ...] | None = None
    metavar: str | None = None
    axis: bool = True
    control: str | None = None
    label: str = ""
    state_machine: bool = False

    @property
    def flag(self) -> str:
        """The command-line flag: ``--cluster-size``."""
        return "--" + self.name.replace("_", "-")

    def describe_default(self) -> str:
        """The default in words: ``30``, ``the controller file's, else 3``."""
        if self.default_text is not None:
            return self.default_text
        if self.given_by is not None:
            return f"the {self.given_by} file's"
        return str(self.default)

    def allowed(self) -> str:
        """What a value may be, in words."""
        if self.choices:
            return " or ".join(repr(c) for c in self.choices)
        if self.kind is int:
            return f"a whole number >= {self.minimum or 0}"
        if self.kind is float:
            return "a number"
        return f"text: {self.help}"

    def annotation(self) -> Any:
        """The pydantic type of a value (the experiment schema's, and every check's)."""
        from pydantic import Field

        from swarm_abm import schema

        if self.choices:
            return schema.literal(self.choices)
        if self.kind is int:
            return schema.integer(ge=self.minimum or 0)
        if self.kind is float:
            return schema.Finite
        return Annotated[schema.Text, Field(min_length=1)]

    def check(self, value: Any, key: str | None = None, source: str | None = None) -> Any:
        """``value`` checked against the declaration (a float for a number)."""
        from pydantic import TypeAdapter

        from swarm_abm import schema
        from swarm_abm.errors import InvalidFileError

        adapter = TypeAdapter(self.annotation())
        return schema.checked(adapter, value, key or self.name, source=source,
                              allowed=self.allowed(), error=InvalidFileError)  # fmt: skip

    def parse(self, text: str) -> Any:
        """A flag's value from its text (an argparse ``type``)."""
        if self.kind is str:
            return text
        try:
            value = self.kind(text)
        except ValueError:
            what = "a whole number" if self.kind is int else "a number"
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if self.minimum is not None and value < self.minimum:
            raise argparse.ArgumentTypeError(f"must be >= {self.minimum}, got {value}")
        return value


#: The parameters of a run, in the order experiments number their cells.
PARAMETERS: dict[str, Parameter] = {p.name: p for p in (
    Parameter("arena", str, "built-in arena name (see 'swarm-abm arenas') or path to an arena "
              "TOML file", default=defaults.ARENA, metavar="NAME|FILE", control="Select",
              default_text="side, the study's basic arena"),
    Parameter("robots", int, "swarm size", default=defaults.ROBOTS, unit="robots", minimum=1,
              metavar="N", control="SliderInt"),
    Parameter("cluster_size", int, "robots needed to explore a landmark (N)", given_by="controller",
              unit="robots", minimum=1, metavar="N", control="SliderInt", label="cluster size N",
              default_text=f"the controller file's, else {defaults.CLUSTER_SIZE}"),
    Parameter("boxes", int, "random 0.2 x 0.2 m boxes", given_by="arena", unit="boxes",
              minimum=0, metavar="N", control="SliderInt",
              default_text="the arena file's count, 10 in the study's arenas"),
    Parameter("ticks", int, "horizon in ticks of 0.1 s", default=defaults.TICKS, unit="ticks",
              minimum=1, metavar="T"),
    Parameter("join", str, "join rule: 'always' (the study's controller code: join at once "
              "within 0.30 m of a landmark) or 'formula' (the paper's equation "
              "P2 = f(t) tanh(n/lambda)/(lambda kappa), which the study's code did not use)",
              given_by="controller", choices=defaults.JOIN_RULES, control="Select",
              label="join rule",
              default_text=f"the controller file's, else {defaults.JOIN}"),
    Parameter("controller", str, "controller file (TOML): behaviours, weights and parameters "
              "of each state's motor schema", metavar="FILE",
              default_text="the study's, see 'swarm-abm plugins'"),
    Parameter("walk", str, "exploration walk of the exploring and biased-exploration states, "
              "NAME[:param=value,...], e.g. levy:alpha=1.2", metavar="NAME[:k=v,...]",
              control="Select", default_text="the controller's, ballistic"),
    Parameter("noise", str, "sensor and actuator noise as ARGoS has it, DEVICE.ATTRIBUTE=VALUE,"
              "... with ARGoS's names, e.g. proximity.noise_level=0.05,range_and_bearing."
              "packet_drop_prob=0.1 ('none': no noise; replaces the controller file's "
              "[sensors] and [actuators] noise; docs/model.md section 4)", given_by="controller",
              metavar="DEVICE.ATTR=V,...", control="InputText",
              default_text="the controller file's, else none"),
    Parameter("agent_every", int, "also collect state, x, y, heading of every agent every K "
              "ticks", default=0, unit="ticks", minimum=0, metavar="K", axis=False,
              default_text="0, off"),
    Parameter("argos_seed", int, "start from the boxes and robots that the study's simulator "
              "(ARGoS) placed for its random_seed S (its placement reproduced)", minimum=0,
              metavar="S", axis=False, default_text="drawn from the run's seed"),
)}  # fmt: skip


def keywords(given: Mapping[str, Any], to: str = "SwarmModel") -> dict[str, Any]:
    """Every run parameter, by name: the ``given`` keywords, the declared default for the others.

    Raises:
        TypeError: a keyword that is not a run parameter (as Python says it of a
            function's unknown keyword, with the nearest name).

    """
    from swarm_abm.errors import did_you_mean

    for name in given:
        if name not in PARAMETERS:
            raise TypeError(f"{to}() got an unexpected keyword argument {name!r}"
                            f"{did_you_mean(name, PARAMETERS)}")  # fmt: skip
    return {name: given.get(name, p.default) for name, p in PARAMETERS.items()}


def with_keywords(function):
    """Give ``function`` (taking the run parameters as ``**run``) a signature that lists them.

    ``help()``, a notebook's signature pop-up and :func:`inspect.signature` then show
    each run parameter as a keyword with its declared default, before the
    function's own keywords.
    """
    import inspect

    own = inspect.signature(function)
    kept = [p for p in own.parameters.values() if p.kind is not p.VAR_KEYWORD]
    first = [p for p in kept if p.kind is not p.KEYWORD_ONLY]
    run = [inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=p.default,
                             annotation=p.kind if p.default is not None else p.kind | None)
           for name, p in PARAMETERS.items()]  # fmt: skip
    function.__signature__ = own.replace(
        parameters=[*first, *run, *(p for p in kept if p.kind is p.KEYWORD_ONLY)]
    )
    return function


def axes() -> list[str]:
    """The parameters a grid may vary (``axis``): the flags of sweep, viz and animate."""
    return [n for n, p in PARAMETERS.items() if p.axis]


def fresh_seed() -> int:
    """A new seed for a run or a root (32 bits of the operating system's entropy)."""
    return secrets.randbits(32)


def values_of(namespace: Any, names: Mapping[str, Parameter] | None = None) -> dict[str, Any]:
    """The parameters an object (parsed flags) has, by name; those it lacks are None."""
    return {n: getattr(namespace, n, None) for n in (names or PARAMETERS)}


@cache
def _file_values(given_by: str, name: str | None) -> Any:
    if given_by == "arena":
        from swarm_abm.arena import load_arena

        return load_arena(name)
    from swarm_abm.composition import load_composition

    return load_composition(name).controller_params()


def resolve(config: Any) -> Any:
    """``config`` (a :class:`~swarm_abm.runner.RunConfig`) with every file's default spelled out.

    A parameter left None whose default is a file's (``given_by``) takes the value of
    the run's arena or controller file. The same run either way; its record and stored
    row then say what ran, and a run has one key whether its defaults were spelled out
    or not.
    """
    values = {}
    for p in PARAMETERS.values():
        if p.given_by is not None and getattr(config, p.name) is None and p.name != "noise":
            source = config.arena if p.given_by == "arena" else config.controller
            values[p.name] = getattr(_file_values(p.given_by, source), p.name)
    values["noise"] = _noise(config.noise, config.controller)
    return dataclasses.replace(config, **values)


def _noise(given: str | None, controller: str | None) -> str | None:
    """The noise a run makes, spelled out: its label; None when neither it nor its file has any.

    A run's noise replaces its controller file's; None takes the file's. None stays
    None when there is no noise at all, whether left out or set to zero, so that such a
    run keeps its key (and "none" then marks a file's noise turned off).
    """
    from swarm_abm.noise import NONE, parse_noise

    file_noise = _controller_noise(controller)
    label = (file_noise if given is None else parse_noise(given)).label()
    return None if label == NONE and not file_noise.given else label


@cache
def _controller_noise(name: str | None) -> Any:
    from swarm_abm.composition import load_composition

    return load_composition(name).noise.active()


def run_config(**values: Any) -> Any:
    """The resolved :class:`~swarm_abm.runner.RunConfig` of some values (None: the default)."""
    from swarm_abm.runner import RunConfig

    return resolve(RunConfig(**{k: v for k, v in values.items() if v is not None}))


__all__ = ["PARAMETERS", "Parameter", "axes", "fresh_seed", "resolve", "run_config", "values_of"]
