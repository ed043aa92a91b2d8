"""Declared schemas of every user input, and their errors in the project's words.

The shapes and types of arena files, controller files, the state machine's
parameters and behaviour parameters are declared once, as pydantic v2 models (which
also give the JSON Schema). This module holds the building blocks (finite numbers,
whole numbers, ``[x, y]`` pairs) and :func:`config_error`, which turns pydantic's
first error into one :class:`~swarm_abm.errors.SwarmConfigError` line: file, dotted
key (``lights[0].position``), the value found, what is allowed, and a did-you-mean
for unknown keys and names. What a schema cannot say (an obstacle outside the arena,
landmarks that overlap) is checked by plain functions beside the code that needs it
(:mod:`swarm_abm.arena.checks`).
"""

from __future__ import annotations

import math
import re
import types
import typing
from functools import cache
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    AllowInfNan,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    Strict,
    TypeAdapter,
    ValidationError,
)
from pydantic_core import PydanticCustomError

from swarm_abm.errors import InvalidFileError, SwarmConfigError, did_you_mean


def _plain(value: Any) -> Any:
    """NumPy scalars as the Python numbers they stand for (bools stay bools)."""
    if isinstance(value, np.bool_ | np.integer):
        return value.item()
    return float(value) if isinstance(value, np.floating) else value


def number(**bounds: float) -> Any:
    """A finite real number within ``bounds`` (``gt``, ``ge``, ``lt``, ``le``).

    Ints and floats (NumPy's too) are accepted; a string, a bool, NaN and ±inf are not.
    """
    return Annotated[float, Strict(), AllowInfNan(False), Field(**bounds), BeforeValidator(_plain)]


def integer(**bounds: int) -> Any:
    """A whole number (an int, NumPy's too; not a bool or a float such as 2.0) within ``bounds``."""
    return Annotated[int, Strict(), Field(**bounds), BeforeValidator(_plain)]


#: A finite number.
Finite = number()
#: A finite number > 0.
Positive = number(gt=0)
#: A finite number >= 0.
NonNegative = number(ge=0)
#: A whole number.
Whole = integer()
#: A whole number >= 0.
Count = integer(ge=0)
#: true or false.
Flag = Annotated[bool, Strict()]
#: A string.
Text = Annotated[str, Strict()]


def _pair_check(positive: bool):
    def check(value: Any) -> Any:
        if (
            not isinstance(value, list | tuple)
            or len(value) != 2
            or any(isinstance(v, bool) or not isinstance(_plain(v), int | float) for v in value)
        ):
            raise PydanticCustomError("pair", "expected a list of 2 numbers")
        if not all(math.isfinite(v) for v in value):
            raise PydanticCustomError("pair", "expected a list of 2 finite numbers")
        if positive and min(value) <= 0:
            raise PydanticCustomError(
                "positive_pair",
                "both numbers must be positive",
                {"allowed": "[a, b] with a, b > 0"},
            )
        return tuple(float(_plain(v)) for v in value)

    return check


#: ``[x, y]``: two finite numbers.
Pair = Annotated[tuple[Finite, Finite], BeforeValidator(_pair_check(False))]
#: ``[a, b]`` with a, b > 0.
PositivePair = Annotated[tuple[Positive, Positive], BeforeValidator(_pair_check(True))]


class Table(BaseModel):
    """A table of a user's file: unknown keys are errors; values are frozen once read."""

    model_config = ConfigDict(extra="forbid", frozen=True)


# ----------------------------------------------------------------- error wording


def _unwrap(annotation: Any) -> Any:
    """The model or list type behind ``Annotated[...]`` and ``X | None``."""
    while typing.get_origin(annotation) in (Annotated, typing.Union, types.UnionType):
        annotation = next(a for a in typing.get_args(annotation) if a is not type(None))
    return annotation


def _type_at(model: type[BaseModel] | None, loc: tuple) -> Any:
    """The declared type at ``loc`` inside ``model`` (None if it cannot be followed)."""
    current: Any = model
    for part in loc:
        current = _unwrap(current)
        if isinstance(part, int) and typing.get_origin(current) is list:
            current = typing.get_args(current)[0]
        elif _is_table(current) and part in current.model_fields:
            current = current.model_fields[part].annotation
        else:
            return None
    return _unwrap(current)


def dotted(loc: tuple) -> str:
    """``("lights", 0, "position")`` as ``lights[0].position``."""
    return "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in loc).removeprefix(".")


def _is_table(tp: Any) -> bool:
    return isinstance(tp, type) and issubclass(tp, BaseModel)


def _bound(x: Any) -> str:
    return f"{x:g}" if isinstance(x, float) else str(x)


def _wording(error: dict, model: type[BaseModel] | None) -> tuple[str, str | None, bool]:
    """(problem, allowed, show the value) for one pydantic error."""
    kind, loc, ctx = error["type"], error["loc"], error.get("ctx") or {}
    here = _type_at(model, loc)
    if kind == "extra_forbidden":
        parent = _type_at(model, loc[:-1])
        names = list(parent.model_fields) if _is_table(parent) else []
        return f"unknown key{did_you_mean(loc[-1], names)}", ", ".join(names) or None, False
    if kind in ("model_type", "model_attributes_type", "dict_type"):
        return "expected a table", None, True
    if kind == "list_type":
        item = typing.get_args(here)[0] if typing.get_origin(here) is list else None
        return f"expected a list{' of tables' if _is_table(item) else ''}", None, True
    if kind == "too_short":
        n = ctx.get("min_length", 1)
        return f"expected at least {n} {'entry' if n == 1 else 'entries'}", None, True
    if kind in ("float_type", "float_parsing"):
        return "expected a number", None, True
    if kind == "finite_number":
        return "expected a finite number", None, True
    if kind in ("int_type", "int_parsing", "int_from_float"):
        return "expected an integer", None, True
    if kind == "bool_type":
        return "expected true or false", "true, false", True
    if kind == "string_type":
        return "expected a string", None, True
    if kind == "greater_than":
        gt = ctx.get("gt")
        if gt == 0:
            return "must be positive", "a number > 0", True
        return f"must be greater than {_bound(gt)}", f"a number > {_bound(gt)}", True
    if kind == "greater_than_equal":
        ge = ctx.get("ge")
        what = "an integer" if here is int else "a number"
        if ge == 0:
            return "must not be negative", f"{what} >= 0", True
        return f"must be at least {_bound(ge)}", f"{what} >= {_bound(ge)}", True
    if kind in ("less_than_equal", "less_than"):
        le = ctx.get("le", ctx.get("lt"))
        op = "<=" if kind == "less_than_equal" else "<"
        return f"must be at most {_bound(le)}", f"a number {op} {_bound(le)}", True
    if kind == "literal_error":
        choices = re.findall(r"'([^']*)'", ctx.get("expected", ""))
        hint = did_you_mean(error.get("input"), choices)
        return f"unknown value{hint}", ", ".join(choices) or None, True
    if kind == "missing":
        return "missing", None, False
    return error["msg"], ctx.get("allowed"), True


def config_error(
    exc: ValidationError,
    *,
    source: str | None = None,
    model: type[BaseModel] | None = None,
    error: type[SwarmConfigError] = InvalidFileError,
) -> SwarmConfigError:
    """The first of pydantic's errors as one of ours.

    Args:
        exc: what pydantic raised.
        source: the file (or flag) the input came from.
        model: the schema validated against (to list the allowed keys).
        error: the :class:`SwarmConfigError` subclass to return.

    """
    first = exc.errors(include_url=False)[0]
    problem, allowed, show = _wording(first, model)
    value = first.get("input") if show else None
    return error(problem, source=source, key=dotted(first["loc"]) or None,
                 value=value, allowed=allowed)  # fmt: skip


def validate(model: type[BaseModel], data: Any, *, source: str | None = None) -> Any:
    """``model`` validated from ``data``, or one :class:`InvalidFileError`."""
    if not isinstance(data, dict):
        raise InvalidFileError("expected a table", source=source, value=data)
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise config_error(exc, source=source, model=model) from None


@cache
def _whole_at_least(minimum: int) -> TypeAdapter:
    return TypeAdapter(integer(ge=minimum))


def checked(adapter: TypeAdapter, value: Any, key: str, *, source: str | None = None,
            allowed: str | None = None,
            error: type[SwarmConfigError] = SwarmConfigError) -> Any:  # fmt: skip
    """``value`` validated by ``adapter``, or one ``error`` naming ``key`` in our words.

    The one check of a single value (a run parameter, a noise setting, a count):
    pydantic's first error worded as a file's (:func:`config_error`), with ``allowed``
    (what the declaration allows, in words) where given.
    """
    try:
        return adapter.validate_python(value)
    except ValidationError as exc:
        problem, default, _ = _wording(exc.errors(include_url=False)[0], None)
        raise error(problem, source=source, key=key, value=value,
                    allowed=allowed or default) from None  # fmt: skip


def whole(value: Any, key: str, minimum: int, *, source: str | None = None) -> int:
    """``value`` as an int >= ``minimum``, or a :class:`SwarmConfigError` naming ``key``."""
    return checked(_whole_at_least(minimum), value, key, source=source,
                   allowed=f"an integer >= {minimum}")  # fmt: skip


def _no_nulls(node: Any) -> Any:
    """The schema without the ``null`` alternatives of optional keys (TOML has no null)."""
    if isinstance(node, list):
        return [_no_nulls(v) for v in node]
    if not isinstance(node, dict):
        return node
    out = {k: _no_nulls(v) for k, v in node.items()}
    options = out.get("anyOf")
    if options is not None:
        kept = [o for o in options if o != {"type": "null"}]
        if len(kept) < len(options):
            del out["anyOf"]
            out = {**kept[0], **out} if len(kept) == 1 else {**out, "anyOf": kept}
            if out.get("default", 0) is None:
                del out["default"]
    return out


def json_schema(model: type[BaseModel], title: str, description: str) -> dict:
    """The JSON Schema (draft 2020-12) of a file whose content ``model`` validates."""
    schema = _no_nulls(model.model_json_schema(mode="validation"))
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": title,
        "description": description,
        **{k: v for k, v in schema.items() if k not in ("title", "description")},
    }


def literal(values: tuple[str, ...]) -> Any:
    """``Literal[values...]`` built from a tuple of names (one source for the names)."""
    return Literal[values]  # type: ignore[valid-type]


__all__ = [
    "Count",
    "Finite",
    "Flag",
    "NonNegative",
    "Pair",
    "Positive",
    "PositivePair",
    "Table",
    "Text",
    "Whole",
    "config_error",
    "dotted",
    "integer",
    "json_schema",
    "literal",
    "number",
    "validate",
    "whole",
]
