"""Building validated-by-construction models from wire values without re-validating them.

Decoders get their values from ``struct`` unpacking, which already guarantees every integer's range
and every float's width, so running ``__post_init__`` again would only cost time. ``builder(cls)``
compiles a positional constructor that writes the slots directly (the slot descriptors bypass the
frozen ``__setattr__``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")


def builder(cls: type[T]) -> Callable[..., T]:
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    env: dict[str, Any] = {"_new": object.__new__, "_cls": cls}
    lines = [f"def build({', '.join(names)}):", "    o = _new(_cls)"]
    for n in names:
        env[f"_s_{n}"] = cls.__dict__[n].__set__
        lines.append(f"    _s_{n}(o, {n})")
    lines.append("    return o")
    exec("\n".join(lines), env)  # noqa: S102 - generated from dataclass field names only
    fn: Callable[..., T] = env["build"]
    return fn
