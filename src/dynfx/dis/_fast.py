"""Building validated-by-construction models from wire values without re-validating them.

Decoders get their values from ``struct`` unpacking, which already guarantees every integer's range
and every float's width, so running ``__post_init__`` again would only cost time. ``builder(cls)``
returns a positional constructor that fills a mutable twin of the frozen, slotted class (same
slots, so the same memory layout) with plain attribute stores and then gives the object its real
class: half the cost of writing each slot through its descriptor, and the result is an ordinary
frozen instance (``==``, ``hash``, ``FrozenInstanceError`` on assignment).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")


def builder(cls: type[T]) -> Callable[..., T]:
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    if tuple(getattr(cls, "__slots__", ())) != tuple(names):
        raise TypeError(f"builder: {cls.__name__} must be a slotted dataclass")
    args = ", ".join(names)
    env: dict[str, Any] = {}
    body = "\n".join(f"    self.{n} = {n}" for n in names) or "    pass"
    exec(f"def __init__(self, {args}):\n{body}\n", env)  # noqa: S102 - field names only
    twin = type(
        f"_{cls.__name__}Twin", (object,), {"__slots__": tuple(names), "__init__": env["__init__"]}
    )
    env = {"_twin": twin, "_cls": cls}
    exec(f"def build({args}):\n    o = _twin({args})\n    o.__class__ = _cls\n    return o\n", env)  # noqa: S102
    fn: Callable[..., T] = env["build"]
    return fn
