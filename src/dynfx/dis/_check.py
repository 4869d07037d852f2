"""Validators used by the PDU models' ``__post_init__`` (local misuse raises FieldError)."""

from __future__ import annotations

import math
import struct
from typing import Any

from dynfx.dis.errors import FieldError

Vec3 = tuple[float, float, float]
Pair = tuple[float, float]

F32_MAX = 3.4028234663852886e38
_F32 = struct.Struct(">f")


def uint(obj: object, name: str, value: Any, bits: int) -> None:
    if type(value) is bool or not isinstance(value, int):
        raise FieldError(f"{type(obj).__name__}.{name}: expected an integer, got {value!r}")
    if not 0 <= value < (1 << bits):
        raise FieldError(
            f"{type(obj).__name__}.{name}: {value} is out of range for an unsigned {bits}-bit field"
        )


def _float(obj: object, name: str, value: Any, f32: bool) -> float:
    if type(value) is bool or not isinstance(value, int | float):
        raise FieldError(f"{type(obj).__name__}.{name}: expected a number, got {value!r}")
    v = float(value)
    if f32 and math.isfinite(v) and abs(v) > F32_MAX:
        raise FieldError(f"{type(obj).__name__}.{name}: {v} does not fit a 32-bit float")
    if f32:
        # round to the value the wire will carry, so decode(encode(pdu)) == pdu
        try:
            v = _F32.unpack(_F32.pack(v))[0]
        except OverflowError:  # a value just above F32_MAX that rounds out of range
            raise FieldError(
                f"{type(obj).__name__}.{name}: {v} does not fit a 32-bit float"
            ) from None
    return v


def f32(obj: object, name: str, value: Any) -> None:
    object.__setattr__(obj, name, _float(obj, name, value, True))


def f64(obj: object, name: str, value: Any) -> None:
    object.__setattr__(obj, name, _float(obj, name, value, False))


def vec(obj: object, name: str, value: Any, n: int, single: bool) -> None:
    """A fixed-size float tuple; lists and numpy arrays are converted once here."""
    try:
        items = tuple(value)
    except TypeError:
        raise FieldError(
            f"{type(obj).__name__}.{name}: expected {n} numbers, got {value!r}"
        ) from None
    if len(items) != n:
        raise FieldError(f"{type(obj).__name__}.{name}: expected {n} numbers, got {len(items)}")
    object.__setattr__(obj, name, tuple(_float(obj, name, v, single) for v in items))


def vec3_f32(obj: object, name: str, value: Any) -> None:
    vec(obj, name, value, 3, True)


def vec3_f64(obj: object, name: str, value: Any) -> None:
    vec(obj, name, value, 3, False)


def pair_f32(obj: object, name: str, value: Any) -> None:
    vec(obj, name, value, 2, True)


def uints(obj: object, name: str, value: Any, widths: tuple[int, ...]) -> None:
    """A fixed tuple of unsigned integers (entity IDs, entity types)."""
    try:
        items = tuple(value)
    except TypeError:
        raise FieldError(
            f"{type(obj).__name__}.{name}: expected {len(widths)} integers, got {value!r}"
        ) from None
    if len(items) != len(widths):
        raise FieldError(
            f"{type(obj).__name__}.{name}: expected {len(widths)} integers, got {len(items)}"
        )
    for i, (v, bits) in enumerate(zip(items, widths, strict=True)):
        uint(obj, f"{name}[{i}]", v, bits)
    object.__setattr__(obj, name, tuple(int(v) for v in items))


def raw(obj: object, name: str, value: Any, size: int) -> None:
    if not isinstance(value, bytes | bytearray | memoryview):
        raise FieldError(f"{type(obj).__name__}.{name}: expected {size} bytes, got {value!r}")
    b = bytes(value)
    if len(b) != size:
        raise FieldError(f"{type(obj).__name__}.{name}: expected {size} bytes, got {len(b)}")
    object.__setattr__(obj, name, b)


def tuple_of(obj: object, name: str, value: Any, cls: type, limit: int) -> None:
    try:
        items = tuple(value)
    except TypeError:
        raise FieldError(
            f"{type(obj).__name__}.{name}: expected a sequence, got {value!r}"
        ) from None
    for i, it in enumerate(items):
        if not isinstance(it, cls):
            raise FieldError(
                f"{type(obj).__name__}.{name}[{i}]: expected {cls.__name__}, got {type(it).__name__}"
            )
    if len(items) > limit:
        raise FieldError(
            f"{type(obj).__name__}.{name}: {len(items)} items exceed the count field's limit {limit}"
        )
    object.__setattr__(obj, name, items)
