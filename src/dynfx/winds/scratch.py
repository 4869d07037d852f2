"""Work arrays kept from call to call, one set per thread: the step's temporaries, allocated once.

A frame at 100,000 clouds needs a dozen temporaries of a few hundred kilobytes to a few megabytes.
Fresh ones each frame come, once the allocator has handed the last frame's memory back to the
system, from fresh pages, and touching fresh pages (a page fault each 4 KiB) costs more than the
arithmetic done in them: four fresh 2.4 MB arrays measured 15 ms against 0.3 ms reused on the
project's 2-core machines. A work array is never returned to a caller and never outlives the call
that asked for it, so results do not depend on it; each name belongs to one function, and
threads each have their own set, so concurrent steps do not share one.
"""

from __future__ import annotations

import math
import threading
from typing import Any

import numpy as np
import numpy.typing as npt

_LOCAL = threading.local()


def work_array(name: str, shape: tuple[int, ...], dtype: npt.DTypeLike) -> npt.NDArray[Any]:
    """A C-contiguous array of ``shape`` and ``dtype`` for ``name``'s use; contents undefined.

    The same name on the same thread gets the same memory back (grown when a call needs more),
    so a caller must be done with it before it asks for ``name`` again.
    """
    dt = np.dtype(dtype)
    size = math.prod(shape)
    pool: dict[tuple[str, str], npt.NDArray[Any]] = _LOCAL.__dict__.setdefault("pool", {})
    key = (name, dt.str)
    flat = pool.get(key)
    if flat is None or flat.size < size:
        flat = np.empty(max(size, 1), dtype=dt)
        pool[key] = flat
    return flat[:size].reshape(shape)
