"""Building validated-by-construction models from wire values without re-validating them.

Decoders get their values from ``struct`` unpacking, which already guarantees every integer's range
and every float's width, so running ``__post_init__`` again would only cost time. ``builder(cls)``
returns a positional constructor that allocates a bare instance of a mutable twin of the frozen,
slotted class (same slots, so the same memory layout), fills the slots with plain attribute stores
and then gives the object its real class. No ``__init__`` runs and no descriptor is called through
Python: one function call per object, less than half of what the validating constructor costs, and
the result is an ordinary frozen instance (``==``, ``hash``, ``FrozenInstanceError`` on
assignment).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")


def builder(cls: type[T]) -> Callable[..., T]:
    """A positional constructor of ``cls`` (a frozen, slotted dataclass) that skips validation:
    only for values whose ranges the wire format already bounds."""
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    if tuple(getattr(cls, "__slots__", ())) != tuple(names):
        raise TypeError(f"builder: {cls.__name__} must be a slotted dataclass")
    twin = type(f"_{cls.__name__}Twin", (object,), {"__slots__": tuple(names)})
    args = ", ".join(names)
    stores = "".join(f"    o.{n} = {n}\n" for n in names)
    env: dict[str, Any] = {"_new": object.__new__, "_twin": twin, "_cls": cls}
    source = (
        f"def build({args}):\n    o = _new(_twin)\n{stores}    o.__class__ = _cls\n    return o\n"
    )
    exec(source, env)  # noqa: S102 - generated from the dataclass's own field names only
    fn: Callable[..., T] = env["build"]
    return fn
