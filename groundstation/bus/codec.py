"""Typed records that travel as compact JSON: the machinery behind groundstation.bus.payloads.

A payload is a frozen dataclass deriving from `Payload`. Its field annotations
are the schema: bool, int, float, str, Literal[...], `X | None`, tuple[X, ...],
dict[str, X], a nested `Record`, `Any` (any JSON value) and numpy arrays of
float64 declared as `Annotated[np.ndarray, Shape(dims)]` (None = any length).
Construction validates and normalises every field (lists -> tuples, arrays ->
read-only float64 of the declared shape, non-finite numbers refused), so a
publisher's bug surfaces where it is made; `decode` parses JSON, checks the
schema version "v" and builds the dataclass the same way. Every failure is a
PayloadError whose reason names the field, e.g.
"DroneState.position: expected an array of shape (3,), found shape (2,)".

Numbers are physical quantities and stamps: any float beyond MAX_MAGNITUDE is refused like a
non-finite one (1e308 overflowed a CRTP packet's float32, a tick's integer physics step and a
pattern's grid in the processes that read it), and `Any` values nest at most MAX_DEPTH deep.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar, Literal, TypeVar, Union

import numpy as np
import orjson


MAX_MAGNITUDE = 1e12  # above any coordinate (m), speed, duration or Unix-time stamp (s) a payload carries
MAX_DEPTH = 32  # nesting of an `Any` value (Event.data, a pattern description): orjson parses 1024 levels


class PayloadError(ValueError):
    """A payload that cannot be encoded or decoded; `reason` says which field and why."""

    def __init__(self, reason: str) -> None:
        self.reason = reason
        super().__init__(reason)


@dataclass(frozen=True)
class Shape:
    """Declared shape of a float64 array field; None stands for any length on that axis."""

    dims: tuple[int | None, ...]

    def matches(self, shape: tuple[int, ...]) -> bool:
        return len(shape) == len(self.dims) and all(d is None or d == s for d, s in zip(self.dims, shape))

    def __str__(self) -> str:
        inner = ", ".join("N" if d is None else str(d) for d in self.dims)
        return f"({inner},)" if len(self.dims) == 1 else f"({inner})"


def array(*dims: int | None) -> Any:
    """The annotation of a float64 array field of shape `dims`, e.g. array(None, 3) for [N, 3]."""
    return typing.Annotated[np.ndarray, Shape(tuple(dims))]


def _show(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return f"a list of {len(value)}"
    if isinstance(value, Mapping):
        return "a mapping"
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


Converter = typing.Callable[[Any, str], Any]


@functools.cache
def _converter(tp: Any) -> Converter:
    """converter(value, where): `value` checked against annotation `tp` and normalised, PayloadError naming
    `where` otherwise. Built once per annotation: payloads arrive at hundreds a second, and walking the
    annotation with typing.get_origin for every value cost more than the JSON parse itself."""
    origin = typing.get_origin(tp)
    if tp is Any:
        return _finite_json
    if origin is typing.Annotated:
        base, *extras = typing.get_args(tp)
        shape = next(e for e in extras if isinstance(e, Shape))
        return lambda value, where: _array(value, shape, where)
    if origin in (Union, types.UnionType):
        options = typing.get_args(tp)
        (inner,) = [o for o in options if o is not type(None)]  # payloads only use `X | None`
        inner_conv = _converter(inner)
        if type(None) not in options:
            return inner_conv
        return lambda value, where: None if value is None else inner_conv(value, where)
    if tp is bool:
        return _to_bool
    if tp is int:
        return _to_int
    if tp is float:
        return _to_float
    if tp is str:
        return _to_str
    if origin is Literal:
        return _literal(typing.get_args(tp))
    if origin is tuple:
        return _sequence(_converter(typing.get_args(tp)[0]))
    if origin is dict:
        return _mapping(_converter(typing.get_args(tp)[1]))
    if isinstance(tp, type) and issubclass(tp, Record):
        return _record(tp)
    raise TypeError(f"annotation {tp!r} is not supported by groundstation.bus.codec")


def _finite_json(value: Any, where: str, depth: int = 0) -> Any:
    """Any JSON value, every number in it finite and within MAX_MAGNITUDE, nested at most MAX_DEPTH deep."""
    if depth > MAX_DEPTH:
        raise PayloadError(f"{where}: nested deeper than {MAX_DEPTH} levels")
    if isinstance(value, (float, int)) and not isinstance(value, bool):
        _bounded(value, where)
    elif isinstance(value, (list, tuple)):
        for i, item in enumerate(value):
            _finite_json(item, f"{where}[{i}]", depth + 1)
    elif isinstance(value, Mapping):
        for k, item in value.items():
            _finite_json(item, f"{where}.{k}", depth + 1)
    return value


def _bounded(value: float | int, where: str) -> float | int:
    if isinstance(value, float) and not math.isfinite(value):  # (isfinite of an int past float's range raises)
        raise PayloadError(f"{where}: expected a finite number, found {value}")
    if abs(value) > MAX_MAGNITUDE:
        # an int past float's range cannot be formatted with :g, nor one of 4300 digits with str
        found = f"{value:g}" if isinstance(value, float) or abs(value) < 10**300 else \
            f"an integer of {value.bit_length()} bits"
        raise PayloadError(f"{where}: expected a number within +-{MAX_MAGNITUDE:g}, found {found}")
    return value


def _to_bool(value: Any, where: str) -> bool:
    if not isinstance(value, bool):
        raise PayloadError(f"{where}: expected true or false, found {_show(value)}")
    return value


def _to_int(value: Any, where: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise PayloadError(f"{where}: expected an integer, found {_show(value)}")
    return _bounded(int(value), where)  # type: ignore[return-value]  # an int stays an int


def _to_float(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise PayloadError(f"{where}: expected a number, found {_show(value)}")
    return _bounded(float(value), where)


def _to_str(value: Any, where: str) -> str:
    if not isinstance(value, str):
        raise PayloadError(f"{where}: expected a string, found {_show(value)}")
    return value


def _literal(allowed: tuple[Any, ...]) -> Converter:
    def convert(value: Any, where: str) -> Any:
        if value not in allowed or isinstance(value, bool) != isinstance(allowed[0], bool):
            raise PayloadError(f"{where}: expected one of {', '.join(map(repr, allowed))}, found {_show(value)}")
        return value
    return convert


def _sequence(item: Converter) -> Converter:
    def convert(value: Any, where: str) -> tuple[Any, ...]:
        if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, (list, tuple)):
            raise PayloadError(f"{where}: expected a list, found {_show(value)}")
        return tuple(item(v, f"{where}[{i}]") for i, v in enumerate(value))
    return convert


def _mapping(item: Converter) -> Converter:
    def convert(value: Any, where: str) -> dict[str, Any]:
        if not isinstance(value, Mapping):
            raise PayloadError(f"{where}: expected a mapping, found {_show(value)}")
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise PayloadError(f"{where}: expected string keys, found {_show(k)}")
            out[k] = item(v, f"{where}.{k}")
        return out
    return convert


def _record(tp: type[Record]) -> Converter:
    def convert(value: Any, where: str) -> Record:
        if isinstance(value, tp):
            return value
        if not isinstance(value, Mapping):
            raise PayloadError(f"{where}: expected a mapping ({tp.__name__}), found {_show(value)}")
        return tp._from_json(value, where)
    return convert


def _array(value: Any, shape: Shape, where: str) -> np.ndarray:
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):  # ragged nested lists
        raise PayloadError(f"{where}: expected an array of shape {shape}, found a ragged list") from None
    if arr.dtype.kind not in "iuf" and not (arr.size == 0 and arr.dtype.kind in "fO"):
        raise PayloadError(f"{where}: expected an array of numbers of shape {shape}, found elements of type {arr.dtype}")
    if arr.size == 0 and arr.ndim < len(shape.dims):
        arr = arr.reshape((0,) + tuple(d or 0 for d in shape.dims[1:]))  # [] stands for an empty [0, k] array
    if not shape.matches(arr.shape):
        raise PayloadError(f"{where}: expected an array of shape {shape}, found shape {arr.shape}")
    # a private copy (nobody else may write to a frozen payload); one made from a list is already ours
    arr = arr.astype(np.float64, copy=arr is value or not isinstance(value, (list, tuple)))
    if not np.isfinite(arr).all():
        raise PayloadError(f"{where}: expected finite numbers, found NaN or infinity")
    if arr.size and np.abs(arr).max() > MAX_MAGNITUDE:
        raise PayloadError(f"{where}: expected numbers within +-{MAX_MAGNITUDE:g}, found {np.abs(arr).max():g}")
    arr.flags.writeable = False
    return arr


def check_covariance(cov: np.ndarray, where: str) -> None:
    """cov [..., n, n]: each matrix symmetric and positive semi-definite (the receivers take its Cholesky
    factor after adding their process noise); PayloadError naming `where` otherwise."""
    if not cov.size:
        return
    # plain max and eigvalsh: np.allclose alone cost 15 us a matrix, on snapshots of 15 states at 40 Hz
    scale = max(1.0, float(np.abs(cov).max()))
    if float(np.abs(cov - np.swapaxes(cov, -1, -2)).max()) > 1e-9 * scale:
        raise PayloadError(f"{where}: expected symmetric covariance matrices")
    lowest = float(np.linalg.eigvalsh(cov).min())
    if lowest < -1e-9 * scale:
        raise PayloadError(f"{where}: expected positive semi-definite covariance matrices, found an eigenvalue "
                           f"{lowest:g}")


def _to_json(value: Any) -> Any:
    """The JSON shape of a field value; arrays stay arrays (orjson writes them itself)."""
    if isinstance(value, Record):
        return value._to_json()
    if isinstance(value, tuple):
        return [_to_json(v) for v in value]
    if isinstance(value, dict):
        return {k: _to_json(v) for k, v in value.items()}
    return value


def _same(a: Any, b: Any) -> bool:
    """Equality that compares arrays by value, also inside tuples and dicts."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return isinstance(a, np.ndarray) and isinstance(b, np.ndarray) and np.array_equal(a, b)
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b


_R = TypeVar("_R", bound="Record")


class Record:
    """Base of the payload dataclasses and of the records nested in them.

    Subclasses are `@dataclass(frozen=True, kw_only=True, eq=False)`; equality
    compares field by field, arrays by value.
    """

    _hints: ClassVar[dict[type, dict[str, Any]]] = {}

    @classmethod
    def _field_types(cls) -> dict[str, Any]:
        hints = Record._hints.get(cls)
        if hints is None:
            all_hints = typing.get_type_hints(cls, include_extras=True)
            hints = {f.name: all_hints[f.name] for f in dataclasses.fields(cls)}
            Record._hints[cls] = hints
        return hints

    @classmethod
    @functools.cache
    def _field_plan(cls) -> tuple[tuple[str, str, Converter], ...]:
        """(field, where, converter) for every field, built once per class."""
        return tuple((field, f"{cls.__name__}.{field}", _converter(tp)) for field, tp in cls._field_types().items())

    @classmethod
    @functools.cache
    def _wire_fields(cls) -> tuple[frozenset[str], tuple[str, ...]]:
        """(every field name, the fields without a default), built once per class."""
        fields = dataclasses.fields(cls)
        required = tuple(f.name for f in fields
                         if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING)
        return frozenset(f.name for f in fields), required

    def __post_init__(self) -> None:
        for field, where, convert in self._field_plan():
            object.__setattr__(self, field, convert(getattr(self, field), where))
        self._check()

    def _check(self) -> None:
        """Checks across fields (shapes that must agree); raise PayloadError."""

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return all(_same(getattr(self, f), getattr(other, f)) for f in self._field_types())

    __hash__ = None  # type: ignore[assignment]  # arrays inside: not hashable

    def _to_json(self) -> dict[str, Any]:
        return {field: _to_json(getattr(self, field)) for field in self._field_types()}

    @classmethod
    def _from_json(cls: type[_R], obj: Mapping[str, Any], where: str) -> _R:
        names, required = cls._wire_fields()
        unknown = [k for k in obj if k not in names]
        if unknown:
            raise PayloadError(f"{where}: unknown field {unknown[0]!r}")
        missing = [n for n in required if n not in obj]
        if missing:
            raise PayloadError(f"{where}: missing field {missing[0]!r}")
        try:
            return cls(**obj)
        except PayloadError as exc:
            # __post_init__ names fields from the class down; re-root them at `where` for nested records
            prefix = f"{cls.__name__}."
            reason = exc.reason[len(prefix):] if exc.reason.startswith(prefix) else exc.reason
            raise PayloadError(f"{where}.{reason}") from None


_P = TypeVar("_P", bound="Payload")


_NON_NUMBERS = ("NaN", "Infinity")  # orjson points past the sign of -Infinity


def parse_json(data: bytes | bytearray | memoryview | str) -> Any:
    """The JSON value in `data` (orjson: the bus parses hundreds of payloads a second), or PayloadError
    "not JSON: ..." saying where it breaks; NaN and Infinity, which the wire format does not have, by name."""
    try:
        return orjson.loads(data)
    except orjson.JSONDecodeError as exc:
        # orjson's doc is the text and pos a character index into it, whatever the input type
        word = next((w for w in _NON_NUMBERS if exc.doc.startswith(w, exc.pos)), None)
        reason = f"{word} is not a number" if word else exc.msg
        raise PayloadError(f"not JSON: {reason} (at character {exc.pos})") from None
    except TypeError as exc:
        raise PayloadError(f"not JSON: {exc}") from None


class Payload(Record):
    """A versioned message on one bus key: `encode()` -> compact JSON bytes, `decode(bytes)` -> instance.

    VERSION is bumped whenever a field changes meaning, is added or removed; a
    decoder refuses any other version rather than guess.
    """

    VERSION: ClassVar[int] = 1

    @property
    def v(self) -> int:
        """The schema version this payload is written in (the "v" field on the wire)."""
        return self.VERSION

    def encode(self) -> bytes:
        # orjson (not the standard json module): a 15-drone state snapshot is 0.7 ms to dump with json and
        # 0.03 ms with orjson, at 120 snapshots a second; every value was checked finite at construction
        obj = {"v": self.VERSION, **self._to_json()}
        return orjson.dumps(obj, option=orjson.OPT_SERIALIZE_NUMPY)

    @classmethod
    def decode(cls: type[_P], data: bytes | bytearray | memoryview | str) -> _P:
        """The payload in `data` (JSON bytes), or PayloadError: not JSON, not an object, wrong version, bad field."""
        obj = parse_json(data)
        if not isinstance(obj, dict):
            raise PayloadError(f"{cls.__name__}: expected a JSON object, found {_show(obj)}")
        version = obj.pop("v", None)
        if version is None:
            raise PayloadError(f"{cls.__name__}: missing schema version 'v'")
        if version != cls.VERSION or isinstance(version, bool):
            raise PayloadError(f"{cls.__name__}: wrong schema version: expected v={cls.VERSION}, found v={_show(version)}")
        return cls._from_json(obj, cls.__name__)
