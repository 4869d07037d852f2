"""Gridded wind fields (numpy only): each component on its own grid, linear in t, z, y and x.

Each wind component is a :class:`ComponentGrid`: values ``(nt, nz, ny, nx)`` on axes already in the
world's frame (seconds, metres). Keeping each component on its own axes is how staggered grids
(WRF's Arakawa C grid: U on the X-staggered points, V on the Y-staggered points, W on the staggered
levels) are handled without first averaging them to mass points, so at a grid point of a component
the field returns the file's value exactly.

Interpolation is linear along each axis (quadrilinear); outside an axis's range the end value holds
(time before the first record or after the last, heights below the lowest level or above the
highest). Level heights may change with time (``z`` of shape ``(nt, nz)``, e.g. WRF's geopotential
heights). Reading files is :mod:`dynfx.winds.weather`'s job; this module never imports xarray.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from dynfx.winds.convergence import Convergence, vertical_motion
from dynfx.winds.field import FloatArray, IntArray, World


def _bracket(axis: FloatArray, q: FloatArray) -> tuple[IntArray, FloatArray]:
    """Lower index and weight of the upper neighbour of ``q`` on increasing ``axis`` (clamped)."""
    n = axis.shape[0]
    if n == 1:
        return np.zeros(q.shape, dtype=np.int32), np.zeros(q.shape)
    i = np.clip(np.searchsorted(axis, q, side="right") - 1, 0, n - 2).astype(np.int32)
    lo, hi = axis[i], axis[i + 1]
    f = np.clip((q - lo) / (hi - lo), 0.0, 1.0)
    return i, f


@dataclass(frozen=True, slots=True)
class ComponentGrid:
    """One wind component on a rectilinear grid.

    values : (nt, nz, ny, nx) float64
        m/s.
    t : (nt,) float64
        Seconds since the run's start, increasing.
    z : (nt, nz) float64
        Level heights above ground in metres, increasing along each row.
    y, x : (ny,), (nx,) float64
        World metres, increasing.
    """

    values: FloatArray
    t: FloatArray
    z: FloatArray
    y: FloatArray
    x: FloatArray

    def __post_init__(self) -> None:
        nt, nz, ny, nx = self.values.shape
        if (
            self.t.shape != (nt,)
            or self.z.shape != (nt, nz)
            or self.y.shape != (ny,)
            or self.x.shape != (nx,)
        ):
            raise ValueError(
                f"axes t{self.t.shape} z{self.z.shape} y{self.y.shape} x{self.x.shape} do not fit values{self.values.shape}"
            )
        for name, ax in (("t", self.t), ("y", self.y), ("x", self.x)):
            if ax.shape[0] > 1 and not np.all(np.diff(ax) > 0):
                raise ValueError(f"axis {name} must increase")
        if nz > 1 and not np.all(np.diff(self.z, axis=1) > 0):
            raise ValueError("level heights must increase upwards")
        if not np.all(np.isfinite(self.values)):
            raise ValueError("wind values must be finite")

    def sample(self, xyz: FloatArray, t: float) -> FloatArray:
        """``(n,)`` the component at world points ``xyz (n, 3)`` and time ``t``."""
        n = xyz.shape[0]
        ti, tf = _bracket(self.t, np.array([t], dtype=np.float64))
        iy, fy = _bracket(self.y, xyz[:, 1])
        ix, fx = _bracket(self.x, xyz[:, 0])
        ny, nx = self.y.shape[0], self.x.shape[0]
        jy = np.minimum(iy + 1, ny - 1)
        jx = np.minimum(ix + 1, nx - 1)
        out = np.zeros(n, dtype=np.float64)
        nt = self.t.shape[0]
        for tk, tw in (
            (int(ti[0]), 1.0 - float(tf[0])),
            (min(int(ti[0]) + 1, nt - 1), float(tf[0])),
        ):
            if tw == 0.0:
                continue
            iz, fz = _bracket(self.z[tk], xyz[:, 2])
            jz = np.minimum(iz + 1, self.z.shape[1] - 1)
            v = self.values[tk]
            horiz = []
            for kz in (iz, jz):
                a = v[kz, iy, ix] * (1.0 - fx) + v[kz, iy, jx] * fx
                b = v[kz, jy, ix] * (1.0 - fx) + v[kz, jy, jx] * fx
                horiz.append(a * (1.0 - fy) + b * fy)
            out += tw * (horiz[0] * (1.0 - fz) + horiz[1] * fz)
        return out

    def covers(self, world: World) -> bool:
        """Whether the grid's horizontal extent contains the whole world."""
        return bool(
            self.x[0] <= world.x_min
            and self.x[-1] >= world.x_max
            and self.y[0] <= world.y_min
            and self.y[-1] >= world.y_max
        )


@dataclass(frozen=True, slots=True)
class GriddedField:
    """A :class:`dynfx.winds.field.WindField` from gridded components.

    u, v : ComponentGrid
        Horizontal wind. ``w`` is the data's vertical wind (m/s) when the file has one; without it,
        vertical motion comes from the horizontal convergence (:mod:`dynfx.winds.convergence`)
        measured over ``convergence.length``.
    cell_x, cell_y : (nx,), (ny,) float64
        Mass-point axes; :meth:`cell_at` names the grid cell ``j * (nx - 1) + i`` between
        ``cell_x[i]..cell_x[i+1]`` and ``cell_y[j]..cell_y[j+1]``, -1 outside the data.
    description : str
        Where the data came from and how it was mapped (for the viewer's parameter lines).
    """

    u: ComponentGrid
    v: ComponentGrid
    w: ComponentGrid | None
    cell_x: FloatArray
    cell_y: FloatArray
    convergence: Convergence = dataclasses.field(default_factory=Convergence)
    description: str = ""

    def horizontal_at(self, xyz: FloatArray, t: float) -> FloatArray:
        """``(n, 2)`` horizontal wind (u, v)."""
        return np.column_stack([self.u.sample(xyz, t), self.v.sample(xyz, t)])

    def wind_at(self, xyz: FloatArray, t: float) -> FloatArray:
        out = np.empty((xyz.shape[0], 3), dtype=np.float64)
        out[:, 0] = self.u.sample(xyz, t)
        out[:, 1] = self.v.sample(xyz, t)
        if self.w is not None:
            out[:, 2] = self.w.sample(xyz, t)
        else:
            out[:, 2] = vertical_motion(self.horizontal_at, xyz, t, self.convergence)
        return out

    def cell_at(self, xyz: FloatArray) -> IntArray:
        nx, ny = self.cell_x.shape[0], self.cell_y.shape[0]
        i = np.searchsorted(self.cell_x, xyz[:, 0], side="right") - 1
        j = np.searchsorted(self.cell_y, xyz[:, 1], side="right") - 1
        # a point exactly on the last edge belongs to the last cell
        i = np.where(xyz[:, 0] == self.cell_x[-1], nx - 2, i)
        j = np.where(xyz[:, 1] == self.cell_y[-1], ny - 2, j)
        inside = (i >= 0) & (i < nx - 1) & (j >= 0) & (j < ny - 1)
        out: IntArray = np.where(inside, j * (nx - 1) + i, -1).astype(np.int32)
        return out

    def covers(self, world: World) -> bool:
        return self.u.covers(world) and self.v.covers(world)
