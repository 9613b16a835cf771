"""Typed settings from plain mappings (a mission file's planner section).

A settings class is a frozen dataclass whose fields are declared with
`setting(default, doc, check)`. `load(cls, mapping, where)` builds it and raises
groundstation.errors.InputError naming the field (e.g. `planner.attraction.gain`)
on an unknown key, a wrong type or a bad value; constructing the class directly
runs the same checks (where = the field name).
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

from groundstation.errors import InputError, did_you_mean

Check = Callable[[Any], "str | None"]  # returns what is wrong with a value, or None
T = TypeVar("T")


def setting(default: Any, doc: str, check: Check | None = None, load: Callable[[Any, str], Any] | None = None) -> Any:
    """A dataclass field with its meaning (`doc`), an optional value check and an optional custom loader."""
    return dataclasses.field(default=default, metadata={"doc": doc, "check": check, "load": load})


def positive(value: Any) -> str | None:
    return None if value > 0 else f"expected a positive number, found {value!r}"


def positive_at_most(limit: int) -> Check:
    """A whole count from 1 to limit (a larger one allocates more than any machine has before it fails)."""
    def check(value: Any) -> str | None:
        return None if 0 < value <= limit else f"expected a whole number from 1 to {limit}, found {value!r}"

    return check


def non_negative(value: Any) -> str | None:
    return None if value >= 0 else f"expected a number >= 0, found {value!r}"


def all_positive(values: Any) -> str | None:
    return None if values and all(v > 0 for v in values) else f"expected a non-empty list of positive numbers, found {list(values)!r}"


def one_of(*choices: str) -> Check:
    def check(value: Any) -> str | None:
        return None if value in choices else f"expected one of {', '.join(choices)}, found {value!r}"

    return check


def each_one_of(choices: Callable[[], typing.Iterable[str]]) -> Check:
    """Every name in a list must be one of `choices()` (looked up late so registries can grow)."""

    def check(values: Any) -> str | None:
        known = sorted(choices())
        bad = [v for v in values if v not in known]
        if bad:
            return f"unknown name(s) {', '.join(map(repr, bad))}; expected some of {', '.join(known)}"
        if len(set(values)) != len(values):
            return f"names repeat in {list(values)!r}"
        return None

    return check


def check_settings(obj: Any, where: str | None = None) -> None:
    """Run every field's check on a constructed settings object; raise InputError naming the first bad field."""
    for f in dataclasses.fields(obj):
        check = f.metadata.get("check")
        if check is not None:
            problem = check(getattr(obj, f.name))
            if problem:
                raise InputError(problem, where=f"{where}.{f.name}" if where else f.name)


def load(cls: type[T], data: Any, where: str) -> T:
    """Build settings class `cls` from a mapping; missing keys keep their defaults.

    Raises InputError(where="<where>.<key>") for unknown keys, wrong types and bad values.
    """
    if isinstance(data, cls):
        return data
    if not isinstance(data, Mapping):
        raise InputError(f"expected a mapping, found {type(data).__name__}", where=where)
    hints = typing.get_type_hints(cls)
    known = {f.name: f for f in dataclasses.fields(cls) if f.init}
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        path = f"{where}.{key}"
        if key not in known:
            raise InputError(f"unknown setting{did_you_mean(str(key), known)}; expected one of "
                             f"{', '.join(sorted(known))}", where=path)
        custom = known[key].metadata.get("load")
        kwargs[key] = custom(value, path) if custom else _coerce(hints[key], value, path)
    for name, value in kwargs.items():
        check = known[name].metadata.get("check")
        problem = check(value) if check else None
        if problem:
            raise InputError(problem, where=f"{where}.{name}")
    return cls(**kwargs)


def _coerce(tp: Any, value: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        return load(tp, value, where)
    if origin is typing.Literal:
        choices = typing.get_args(tp)
        if value not in choices:
            raise InputError(f"expected one of {', '.join(map(str, choices))}, found {value!r}", where=where)
        return value
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        (inner,) = [a for a in args if a is not type(None)]
        return _coerce(inner, value, where)
    if origin is tuple:
        if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
            raise InputError(f"expected a list, found {_describe(value)}", where=where)
        (item, _ellipsis) = typing.get_args(tp)
        return tuple(_coerce(item, v, f"{where}[{i}]") for i, v in enumerate(value))
    if tp is bool:
        if not isinstance(value, bool):
            raise InputError(f"expected true or false, found {_describe(value)}", where=where)
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise InputError(f"expected an integer, found {_describe(value)}", where=where)
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise InputError(f"expected a finite number, found {_describe(value)}", where=where)
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise InputError(f"expected a string, found {_describe(value)}", where=where)
        return value
    raise TypeError(f"unsupported settings type {tp!r} at {where}")


def _describe(value: Any) -> str:
    return f"{value!r} ({type(value).__name__})"
