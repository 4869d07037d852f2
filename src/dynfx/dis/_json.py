"""Readers shared by the PDU modules' JSON forms (each names the field and what was expected)."""

from __future__ import annotations

from typing import Any

from dynfx.dis.errors import JsonError

Json = dict[str, Any]


def get(obj: Json, key: str, where: str) -> Any:
    if not isinstance(obj, dict) or key not in obj:
        raise JsonError(f"{where}: missing field '{key}'")
    return obj[key]


def integer(obj: Json, key: str, where: str, default: int | None = None) -> int:
    v = obj.get(key, default) if default is not None else get(obj, key, where)
    if type(v) is not int:
        raise JsonError(f"{where}.{key}: expected an integer, got {v!r}")
    return v


def integers(
    obj: Json, key: str, where: str, n: int, default: list[int] | None = None
) -> tuple[int, ...]:
    v = obj.get(key, default) if default is not None else get(obj, key, where)
    if not isinstance(v, list) or len(v) != n or any(type(x) is not int for x in v):
        raise JsonError(f"{where}.{key}: expected a list of {n} integers, got {v!r}")
    return tuple(v)


def floats(
    obj: Json, key: str, where: str, n: int, default: list[float] | None = None
) -> tuple[float, ...]:
    v = obj.get(key, default) if default is not None else get(obj, key, where)
    if not isinstance(v, list) or len(v) != n or any(type(x) not in (int, float) for x in v):
        raise JsonError(f"{where}.{key}: expected a list of {n} numbers, got {v!r}")
    return tuple(float(x) for x in v)


def hexbytes(obj: Json, key: str, where: str, default: str | None = None) -> bytes:
    v = obj.get(key, default) if default is not None else get(obj, key, where)
    try:
        return bytes.fromhex(v)
    except (TypeError, ValueError):
        raise JsonError(f"{where}.{key}: expected a hex string, got {v!r}") from None


def items(o: Json, key: str, where: str) -> list[Any]:
    v = o.get(key, [])
    if not isinstance(v, list):
        raise JsonError(f"{where}.{key}: expected a list, got {v!r}")
    return v


def checked_count(o: Json, n: int, where: str) -> None:
    if "count" in o and o["count"] != n:
        raise JsonError(f"{where}.count: says {o['count']} but the list has {n} items")


def z3() -> list[float]:
    return [0.0, 0.0, 0.0]
