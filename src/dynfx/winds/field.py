"""The wind-field interface every wind source implements, and the world it blows over.

A wind field answers two questions for many points at once: what is the wind here and now
(:meth:`WindField.wind_at`), and which cell is this (:meth:`WindField.cell_at`). The thesis's ten
cells (:mod:`dynfx.winds.cells`) and gridded weather data (:mod:`dynfx.winds.gridded`) both
implement it, so the cloud population (:mod:`dynfx.winds.population`) never knows which it has.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
IntArray = npt.NDArray[np.int32]
BoolArray = npt.NDArray[np.bool_]


@dataclass(frozen=True, slots=True)
class World:
    """The simulated world's bounds in metres (thesis IV.D: 0-10,000 m in X and Y, ceiling 4000 m).

    A cloud whose middle puff leaves ``[x_min, x_max] x [y_min, y_max]`` or rises above ``ceiling``
    is switched off and at once switched back on at an X boundary.
    """

    x_min: float = 0.0
    x_max: float = 10_000.0
    y_min: float = 0.0
    y_max: float = 10_000.0
    ceiling: float = 4000.0

    def __post_init__(self) -> None:
        if not (self.x_max > self.x_min and self.y_max > self.y_min and self.ceiling > 0.0):
            raise ValueError(f"empty world {self}")

    def outside(self, xyz: FloatArray) -> BoolArray:
        """``(n,)`` bool: which points of ``xyz (n, 3)`` have left the world."""
        x, y, z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
        out: BoolArray = (
            (x < self.x_min) | (x > self.x_max) | (y < self.y_min) | (y > self.y_max)
        ) | (z > self.ceiling)
        return out


@runtime_checkable
class WindField(Protocol):
    """A wind field over the world.

    ``wind_at(xyz (n, 3), t) -> (n, 3)`` gives the wind (u east = +X, v north = +Y, w up = +Z) in
    m/s at world points ``xyz`` (metres) at time ``t`` (seconds since the start of the run),
    vertical motion included. ``cell_at(xyz (n, 3)) -> (n,)`` int32 names the cell of each point:
    0-9 for the thesis's cells, the flat index of the data's grid cell for gridded fields, -1 for a
    point outside every cell. Both are vectorised and side-effect free.
    """

    def wind_at(self, xyz: FloatArray, t: float) -> FloatArray: ...

    def cell_at(self, xyz: FloatArray) -> IntArray: ...


def as_points(xyz: npt.ArrayLike) -> FloatArray:
    """Convert once at the boundary: ``(n, 3)`` float64 (a single point ``(3,)`` becomes ``(1, 3)``)."""
    arr = np.asarray(xyz, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr.reshape(1, -1)
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"expected points of shape (n, 3), got {arr.shape}")
    return arr
