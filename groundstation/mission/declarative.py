"""A small declarative validator: frozen dataclasses whose annotations and `spec(...)` fields are the schema.

`build(cls, data)` turns parsed YAML (dicts, lists, scalars) into an instance
of `cls`, or raises SchemaError(path, message) at the first problem, where
`path` is the field path as a tuple (("phases", 2, "pattern", "size")) and the
message says what was expected and what was found. Supported annotations:
bool, int, float, str, Literal[...], `X | None`, tuple[X, ...] (a YAML list),
tuple[float, float] (a fixed-length list), dict[str, X] (a mapping of names),
a nested schema dataclass, a union of schema dataclasses told apart by their
`type: Literal[...]` field, and Any (kept as parsed).

Unknown keys are refused with the list of allowed ones. Numeric bounds of a
spec apply to a number or to each number of a list of numbers.
"""

from __future__ import annotations

import dataclasses
import math
import re
import types
import typing
from collections.abc import Callable, Mapping
from dataclasses import MISSING, dataclass
from typing import Any, Literal, TypeVar, Union

from groundstation.errors import did_you_mean

Path = tuple[str | int, ...]


class SchemaError(Exception):
    """A value that does not fit the schema: `path` is where, `message` what was expected and found."""

    def __init__(self, path: Path | str, message: str) -> None:
        self.path = parse_path(path) if isinstance(path, str) else tuple(path)
        self.message = message
        super().__init__(f"{format_path(self.path)}: {message}" if self.path else message)


def format_path(path: Path) -> str:
    """('phases', 2, 'pattern', 'size') -> 'phases[2].pattern.size'."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def parse_path(text: str) -> Path:
    """'phases[2].pattern.size' -> ('phases', 2, 'pattern', 'size')."""
    path: list[str | int] = []
    for name, index in re.findall(r"([^.\[\]]+)|\[(\d+)\]", text):
        path.append(int(index) if index else name)
    return tuple(path)


@dataclass(frozen=True)
class Spec:
    """What a field's value must satisfy beyond its type, and what it means (for docs/missions.md)."""

    doc: str
    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    pattern: str | None = None
    pattern_hint: str | None = None
    min_items: int | None = None
    from_key: bool = False  # filled from the mapping key this record sits under (robots: name -> {...})
    internal: bool = False  # set by the loader, never read from the file
    shown_as: str | None = None  # how docs/missions.md names the type, where the annotation says little (Any)


def spec(default: Any = MISSING, *, default_factory: Callable[[], Any] | Any = MISSING, doc: str, **rules: Any) -> Any:
    """A dataclass field with a Spec; no default and no default_factory = required."""
    metadata = {"spec": Spec(doc=doc, **rules)}
    if default_factory is not MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


def field_spec(field: dataclasses.Field) -> Spec:
    return field.metadata.get("spec") or Spec(doc="")


_HINTS: dict[type, dict[str, Any]] = {}


def field_types(cls: type) -> dict[str, Any]:
    """The resolved annotation of each dataclass field of `cls` (cached)."""
    if cls not in _HINTS:
        hints = typing.get_type_hints(cls)
        _HINTS[cls] = {f.name: hints[f.name] for f in dataclasses.fields(cls)}
    return _HINTS[cls]


def schema_fields(cls: type) -> list[dataclasses.Field]:
    """The fields a file may set (not those filled from a key or by the loader)."""
    return [f for f in dataclasses.fields(cls) if not (field_spec(f).from_key or field_spec(f).internal)]


def is_required(field: dataclasses.Field) -> bool:
    return field.default is MISSING and field.default_factory is MISSING


def show(value: Any) -> str:
    """A found value as a person reads it in YAML."""
    if value is None:
        return "nothing (null)"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        text = repr(value)
        return f"the text {text if len(text) <= 40 else text[:37] + '...'}"
    if isinstance(value, (int, float)):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return f"a list of {len(value)} item{'s' if len(value) != 1 else ''}"
    if isinstance(value, Mapping):
        return "a mapping"
    return type(value).__name__


def _dotted(text: str) -> str:
    """1e9 -> 1.0e+9: the form PyYAML (YAML 1.1) reads as a number."""
    mantissa, exponent = re.split("[eE]", text)
    return f"{mantissa}.0e{'' if exponent[0] in '+-' else '+'}{exponent}"


def _is_record(tp: Any) -> bool:
    return isinstance(tp, type) and dataclasses.is_dataclass(tp)


def _union_records(tp: Any) -> tuple[type, ...] | None:
    if typing.get_origin(tp) in (Union, types.UnionType):
        options = typing.get_args(tp)
        if all(_is_record(o) for o in options):
            return options
    return None


def expected(tp: Any) -> str:
    """How to describe a value of annotation `tp` to a person ("a list of 3 numbers")."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is bool:
        return "true or false"
    if tp is int:
        return "a whole number"
    if tp is float:
        return "a number"
    if tp is str:
        return "a text"
    if tp is Any:
        return "any value"
    if origin is Literal:
        return "one of " + ", ".join(repr(a) for a in args)
    if _union_records(tp):
        return "a mapping with a type (" + ", ".join(repr(typing.get_args(field_types(o)["type"])[0]) for o in args) + ")"
    if origin in (Union, types.UnionType):
        return " or ".join("null" if a is type(None) else expected(a) for a in args)
    if origin is tuple:
        if len(args) == 2 and args[1] is Ellipsis:
            return f"a list of {_plural(args[0])}"
        if len(set(args)) == 1:
            return f"a list of {len(args)} {_plural(args[0])}"
    if origin is dict:
        return f"a mapping of names to {_plural(args[1])}"
    if _is_record(tp):
        return "a mapping"
    return str(tp)


def _plural(tp: Any) -> str:
    args = typing.get_args(tp)
    if typing.get_origin(tp) is tuple and args and args[-1] is not Ellipsis and len(set(args)) == 1:
        return f"lists of {len(args)} {_plural(args[0])}"
    return {bool: "true/false values", int: "whole numbers", float: "numbers", str: "texts", Any: "values"}.get(
        tp, "mappings" if _is_record(tp) or _union_records(tp) else f"({expected(tp)})")


R = TypeVar("R")


def build(cls: type[R], data: Any, path: Path = ()) -> R:
    """An instance of schema dataclass `cls` from parsed YAML `data`; SchemaError at the first problem."""
    return _record(cls, data, path, key=None)


def _record(cls: type, data: Any, path: Path, key: str | None) -> Any:
    if not isinstance(data, Mapping):
        raise SchemaError(path, f"expected a mapping, found {show(data)}")
    fields = schema_fields(cls)
    allowed = [f.name for f in fields]
    for k in data:
        if not isinstance(k, str):
            raise SchemaError(path, f"keys must be texts, found {show(k)}")
        if k not in allowed:
            raise SchemaError(path + (k,), f"unknown key {k!r}{did_you_mean(k, allowed)}; allowed keys: "
                                           f"{', '.join(allowed)}")
    hints = field_types(cls)
    values: dict[str, Any] = {}
    for f in fields:
        if f.name in data:
            values[f.name] = _value(data[f.name], hints[f.name], field_spec(f), path + (f.name,))
        elif is_required(f):
            raise SchemaError(path + (f.name,), f"required field missing: {field_spec(f).doc}")
    for f in dataclasses.fields(cls):
        if field_spec(f).from_key:
            values[f.name] = key
    return cls(**values)


def _value(value: Any, tp: Any, rules: Spec, path: Path) -> Any:
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is Any:
        return value
    records = _union_records(tp)
    if records:
        return _tagged(value, records, path)
    if origin in (Union, types.UnionType):
        if value is None and type(None) in args:
            return None
        inner = [a for a in args if a is not type(None)]
        if len(inner) == 1:
            return _value(value, inner[0], rules, path)
        raise TypeError(f"{format_path(path)}: unsupported union {tp!r}")
    if tp is bool:
        if not isinstance(value, bool):
            raise SchemaError(path, f"expected true or false, found {show(value)}")
        return value
    if tp in (int, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (tp is int and not isinstance(value, int)):
            hint = ""
            if tp is float and isinstance(value, str) and re.fullmatch(r"[-+]?\d+[eE][-+]?\d+", value.strip()):
                hint = f" (YAML reads an exponent without a dot as text: write {_dotted(value.strip())})"
            raise SchemaError(path, f"expected {expected(tp)}, found {show(value)}{hint}")
        if not math.isfinite(value):
            raise SchemaError(path, f"expected a finite number, found {value}")
        _bounds(value, rules, path)
        return tp(value)
    if tp is str:
        if not isinstance(value, str):
            raise SchemaError(path, f"expected a text, found {show(value)}")
        if rules.pattern is not None and not re.fullmatch(rules.pattern, value):
            raise SchemaError(path, f"expected {rules.pattern_hint or 'a text matching ' + rules.pattern}, found {show(value)}")
        return value
    if origin is Literal:
        if value not in args or isinstance(value, bool):
            raise SchemaError(path, f"expected {expected(tp)}, found {show(value)}")
        return value
    if origin is tuple:
        variadic = len(args) == 2 and args[1] is Ellipsis
        if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (list, tuple)):
            raise SchemaError(path, f"expected {expected(tp)}, found {show(value)}")
        if not variadic and len(value) != len(args):
            raise SchemaError(path, f"expected {expected(tp)}, found {show(value)}")
        if rules.min_items is not None and len(value) < rules.min_items:
            raise SchemaError(path, f"expected at least {rules.min_items} item{'s' if rules.min_items > 1 else ''}, "
                                    f"found {show(value)}")
        item_types = [args[0]] * len(value) if variadic else list(args)
        item_rules = dataclasses.replace(rules, min_items=None)
        return tuple(_value(v, t, item_rules, path + (i,)) for i, (v, t) in enumerate(zip(value, item_types)))
    if origin is dict:
        key_tp, item_tp = args
        if not isinstance(value, Mapping):
            raise SchemaError(path, f"expected {expected(tp)}, found {show(value)}")
        if rules.min_items is not None and len(value) < rules.min_items:
            raise SchemaError(path, f"expected at least {rules.min_items} entr{'ies' if rules.min_items > 1 else 'y'}, "
                                    f"found {'none' if not value else len(value)}")
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise SchemaError(path, f"keys must be names (texts), found {show(k)}")
            if rules.pattern is not None and not re.fullmatch(rules.pattern, k):
                raise SchemaError(path + (k,), f"expected {rules.pattern_hint or 'a name matching ' + rules.pattern}, found {k!r}")
            out[k] = _record(item_tp, v, path + (k,), key=k) if _is_record(item_tp) else _value(v, item_tp, Spec(doc=""), path + (k,))
        return out
    if _is_record(tp):
        return _record(tp, value, path, key=None)
    raise TypeError(f"{format_path(path)}: annotation {tp!r} is not supported by the mission schema")


def _tagged(value: Any, records: tuple[type, ...], path: Path) -> Any:
    tags = {typing.get_args(field_types(r)["type"])[0]: r for r in records}
    if not isinstance(value, Mapping):
        raise SchemaError(path, f"expected a mapping with a type ({', '.join(tags)}), found {show(value)}")
    if "type" not in value:
        raise SchemaError(path + ("type",), f"required field missing: one of {', '.join(map(repr, tags))}")
    tag = value["type"]
    if not isinstance(tag, str) or tag not in tags:
        raise SchemaError(path + ("type",), f"expected one of {', '.join(map(repr, tags))}, found {show(tag)}")
    return _record(tags[tag], value, path, key=None)


def _bounds(value: float, rules: Spec, path: Path) -> None:
    if rules.gt == 0 and not value > 0:
        raise SchemaError(path, f"expected a positive number, found {show(value)}")
    for bound, holds, op in ((rules.ge, value >= (rules.ge or 0), ">="), (rules.gt, value > (rules.gt or 0), ">"),
                             (rules.le, value <= (rules.le or 0), "<="), (rules.lt, value < (rules.lt or 0), "<")):
        if bound is not None and not holds:
            raise SchemaError(path, f"expected a number {op} {bound:g}, found {show(value)}")
