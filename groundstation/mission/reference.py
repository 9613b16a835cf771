"""The field reference of docs/missions.md, printed from the schema: `python -m groundstation.mission.reference`.

One Markdown table per section: field path, type, default, meaning. A test
checks that docs/missions.md holds exactly this output, so the page stays true.
"""

from __future__ import annotations

import dataclasses
import re
import types
import typing
from typing import Any, Literal

from groundstation.mission.declarative import expected, field_spec, field_types, is_required, schema_fields
from groundstation.mission.schema import Mission

Row = tuple[str, str, str, str]  # path, type, default, meaning


def _default(field: dataclasses.Field) -> str:
    if is_required(field):
        return "required"
    value = field.default if field.default is not dataclasses.MISSING else field.default_factory()
    if value is None:
        return "-"
    if dataclasses.is_dataclass(value):
        tag = getattr(value, "type", None)
        return f"`{{type: {tag}}}`" if tag else "(its defaults)"
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if value == "":
        return '`""`'
    if isinstance(value, dict):
        return "`{}`"
    if isinstance(value, tuple):
        return f"`{list(value)}`"
    return f"`{value}`"


def _records(tp: Any) -> list[type]:
    """The schema dataclasses an annotation holds (directly, in a list, a mapping or a union)."""
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        return [tp]
    return [r for arg in typing.get_args(tp) if arg is not Ellipsis for r in _records(arg)]


def _suffix(tp: Any) -> str:
    """How a path continues into the records of `tp`: '[]' through a list, '.<name>' through a mapping."""
    origin, args = typing.get_origin(tp), [a for a in typing.get_args(tp) if a is not type(None)]
    if origin in (typing.Union, types.UnionType) and len(args) == 1:
        return _suffix(args[0])
    if origin is tuple and len(args) == 2 and args[1] is Ellipsis:
        return "[]"
    if origin is dict:
        return ".<name>"
    return ""


def _tag(record: type) -> str | None:
    tp = field_types(record).get("type")
    return typing.get_args(tp)[0] if typing.get_origin(tp) is Literal else None


def rows(cls: type, prefix: str = "") -> list[Row]:
    """Every field of `cls`, then the fields of the records below it, depth first."""
    out: list[Row] = []
    below: list[Row] = []
    hints = field_types(cls)
    for f in schema_fields(cls):
        tp, path = hints[f.name], f"{prefix}{f.name}"
        records = _records(tp)
        kind = field_spec(f).shown_as or (expected(tp) if not records or _suffix(tp) else "mapping")
        if len(records) > 1:
            kind = "mapping with a type: " + ", ".join(f"`{_tag(r)}`" for r in records)
        out.append((path, kind, _default(f), field_spec(f).doc))
        for record in records:
            tag = _tag(record)
            below.extend(rows(record, f"{path}{_suffix(tp)}" + (f"{{type: {tag}}}" if len(records) > 1 else "") + "."))
    return out + below


def _section(path: str) -> str:
    head = re.split(r"[.\[{]", path, maxsplit=1)[0]
    return "" if head == path else head


def markdown() -> str:
    """The reference tables, one per top-level section, in schema order."""
    sections: dict[str, list[Row]] = {}
    for row in rows(Mission):
        sections.setdefault(_section(row[0]), []).append(row)
    parts = []
    for section, section_rows in sections.items():
        parts.append(f"#### {section or 'Top level'}\n")
        parts.append("| field | type | default | meaning |\n|---|---|---|---|")
        parts.extend(f"| `{p}` | {t} | {d} | {m.replace('|', '/')} |" for p, t, d, m in section_rows)
        parts.append("")
    return "\n".join(parts)


if __name__ == "__main__":
    print(markdown(), end="")
