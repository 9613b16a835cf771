"""The payload tables of docs/bus.md, printed from the dataclasses: `python -m groundstation.bus.reference`.

A test checks that docs/bus.md holds exactly this output.
"""

from __future__ import annotations

import dataclasses
import inspect
import json
import types
import typing
from typing import Any, Literal

from groundstation.bus.codec import Payload, Record, Shape
from groundstation.bus.payloads import PAYLOAD_TYPES


def type_name(tp: Any) -> str:
    """How a field's annotation reads in the docs: `float[N, 3]`, `list[str]`, `int | null`, ..."""
    origin, args = typing.get_origin(tp), typing.get_args(tp)
    if tp is Any:
        return "any JSON"
    if origin is typing.Annotated:
        shape = next(a for a in args[1:] if isinstance(a, Shape))
        return "float[" + ", ".join("N" if d is None else str(d) for d in shape.dims) + "]"
    if origin in (typing.Union, types.UnionType):
        return " \\| ".join("null" if a is type(None) else type_name(a) for a in args)
    if origin is Literal:
        return " \\| ".join(f'"{a}"' for a in args)
    if origin is tuple:
        return f"list[{type_name(args[0])}]"
    if origin is dict:
        return f"{{str: {type_name(args[1])}}}"
    if isinstance(tp, type) and issubclass(tp, Record):
        return tp.__name__
    return {bool: "bool", int: "int", float: "float", str: "str"}[tp]


def _records_below(cls: type[Record]) -> list[type[Record]]:
    found: list[type[Record]] = []

    def walk(tp: Any) -> None:
        if isinstance(tp, type) and issubclass(tp, Record) and not issubclass(tp, Payload) and tp not in found:
            found.append(tp)
            for inner in tp._field_types().values():
                walk(inner)
        for arg in typing.get_args(tp):
            walk(arg)

    for tp in cls._field_types().values():
        walk(tp)
    return found


def _table(cls: type[Record]) -> list[str]:
    doc = " ".join(inspect.cleandoc(cls.__doc__ or "").split())
    version = f" (v{cls.VERSION})" if issubclass(cls, Payload) else " (nested record)"
    lines = [f"#### {cls.__name__}{version}", "", doc, "", "| field | type | default |", "|---|---|---|"]
    if issubclass(cls, Payload):
        lines.append(f"| `v` | int | `{cls.VERSION}` (must match) |")
    for f in dataclasses.fields(cls):
        if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            default = "required"
        else:
            value = f.default if f.default is not dataclasses.MISSING else f.default_factory()
            default = f"`{json.dumps(list(value) if isinstance(value, tuple) else value)}`"
        lines.append(f"| `{f.name}` | {type_name(cls._field_types()[f.name])} | {default} |")
    return lines + [""]


def markdown() -> str:
    parts: list[str] = []
    done: set[type] = set()
    for cls in PAYLOAD_TYPES:
        parts.extend(_table(cls))
        for nested in _records_below(cls):
            if nested not in done:
                parts.extend(_table(nested))
                done.add(nested)
    return "\n".join(parts)


if __name__ == "__main__":
    print(markdown(), end="")
