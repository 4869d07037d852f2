"""The ground of the exercise: a grid of heights in the local east/north/up frame, and the
deformations craters cut into it (numpy only; loading real elevation data is in
:mod:`dynfx.terrain.elevation`).

Two levels, so that a 4 m crater shows on an 80 m elevation grid:

* the **base**: heights (float32) at the nodes of a regular grid, ``x = x0 + i * cell``,
  ``y = y0 + j * cell``; row ``j`` runs north, column ``i`` east;
* **deformation tiles**: for each base cell under a crater, offsets in whole millimetres (int32)
  at the nodes of a finer ``k x k`` grid over that cell (``fine = cell / k``, about 0.5 m).

The height is the bilinear base plus the bilinear offsets. Offsets are integers, so adding and
removing craters is exact and commutative: the same set of craters gives the same bits whatever
order they were applied in (the canonical order -- owner, then object ID -- is what a rebuild
uses), and removing a crater restores the ground exactly. A tile whose offsets return to zero is
freed, so the sparse form, and the :meth:`HeightField.digest`, are canonical too.
"""

from __future__ import annotations

import hashlib
import math
import struct
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from dynfx.terrain.craters import CraterKey, CraterShape, crater_key, crater_shape
from dynfx.terrain.matrix import Record

F32 = npt.NDArray[np.float32]
F64 = npt.NDArray[np.float64]
I32 = npt.NDArray[np.int32]

#: the finest deformation cell wanted, metres (the fine factor k is the base cell over this)
FINE_CELL = 0.5
#: bisection steps refining a segment's hit point (2^-30 of one sampling step)
_BISECT = 30


@dataclass(frozen=True, slots=True)
class Window:
    """Base cells ``i0 <= i < i1``, ``j0 <= j < j1`` (what a change touched, for re-drawing)."""

    i0: int
    j0: int
    i1: int
    j1: int

    def union(self, other: Window | None) -> Window:
        if other is None:
            return self
        return Window(
            min(self.i0, other.i0),
            min(self.j0, other.j0),
            max(self.i1, other.i1),
            max(self.j1, other.j1),
        )


@dataclass(frozen=True, slots=True)
class Hits:
    """Where segments meet the ground: ``hit`` per segment, ``t`` in [0, 1] along it (nan when
    it does not), and the points (n, 3)."""

    hit: npt.NDArray[np.bool_]
    t: F64
    points: F64


class HeightField:
    """Heights (ENU metres) over ``[x0, x0 + nx * cell] x [y0, y0 + ny * cell]``."""

    def __init__(
        self,
        z: npt.ArrayLike,
        x0: float,
        y0: float,
        cell: float,
        *,
        datum: npt.ArrayLike | None = None,
        fine_cell: float = FINE_CELL,
    ) -> None:
        base = np.ascontiguousarray(z, dtype=np.float32)
        if base.ndim != 2 or base.shape[0] < 2 or base.shape[1] < 2:
            raise ValueError(
                f"heights must be a 2-D grid of at least 2 x 2 nodes, not {base.shape}"
            )
        if not (cell > 0 and math.isfinite(cell)):
            raise ValueError(f"cell size must be a positive number of metres, not {cell}")
        if not np.isfinite(base).all():
            raise ValueError("heights must be finite (fill nodata before making a height field)")
        self.z: F32 = base
        self.datum: F32 = (
            np.zeros_like(base)
            if datum is None
            else np.ascontiguousarray(np.broadcast_to(datum, base.shape), dtype=np.float32)
        )
        self.x0, self.y0, self.cell = float(x0), float(y0), float(cell)
        self.ny, self.nx = base.shape[0] - 1, base.shape[1] - 1
        self.k = max(1, math.ceil(self.cell / fine_cell - 1e-9))
        self.fine = self.cell / self.k
        self._tile_of: I32 = np.full((self.ny, self.nx), -1, dtype=np.int32)
        self._tiles: I32 = np.zeros((0, self.k + 1, self.k + 1), dtype=np.int32)
        self._free: list[int] = []
        self.craters: dict[CraterKey, CraterShape] = {}
        self.refused = 0  # crater changes that fell wholly outside the field
        self._dirty: Window | None = None  # cells changed since the last take_dirty()
        self.changes = 0  # crater changes applied (the view re-draws when this moves)

    # -- shape ---------------------------------------------------------------------------------
    @classmethod
    def flat(cls, x0: float, y0: float, x1: float, y1: float, cell: float = 100.0) -> HeightField:
        """Level ground at z = 0 (sea level) over the box, ``cell`` metres or a little less."""
        nx = max(1, math.ceil((x1 - x0) / cell))
        ny = max(1, math.ceil((y1 - y0) / cell))
        c = max((x1 - x0) / nx, (y1 - y0) / ny)
        return cls(np.zeros((ny + 1, nx + 1), np.float32), x0, y0, c)

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        return (self.x0, self.y0, self.x0 + self.nx * self.cell, self.y0 + self.ny * self.cell)

    def contains(self, x: npt.ArrayLike, y: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """Whether points lie in the field (a micrometre's slack: an ECEF round trip moves a point
        on the edge by about a nanometre)."""
        x0, y0, x1, y1 = self.bounds
        x0, y0, x1, y1 = x0 - 1e-6, y0 - 1e-6, x1 + 1e-6, y1 + 1e-6
        xa, ya = np.asarray(x, np.float64), np.asarray(y, np.float64)
        out: npt.NDArray[np.bool_] = (xa >= x0) & (xa <= x1) & (ya >= y0) & (ya <= y1)
        return out

    # -- queries ---------------------------------------------------------------------------------
    def height(self, x: npt.ArrayLike, y: npt.ArrayLike) -> F64:
        """Bilinear height at points (arrays of one shape, or scalars); outside the field, the
        nearest edge's."""
        xa, ya = np.broadcast_arrays(np.asarray(x, np.float64), np.asarray(y, np.float64))
        shape = xa.shape
        xa, ya = xa.ravel(), ya.ravel()
        fx = np.clip((xa - self.x0) / self.cell, 0.0, self.nx)
        fy = np.clip((ya - self.y0) / self.cell, 0.0, self.ny)
        i = np.minimum(fx.astype(np.intp), self.nx - 1)
        j = np.minimum(fy.astype(np.intp), self.ny - 1)
        u, v = fx - i, fy - j
        z = self.z
        z00, z10 = z[j, i].astype(np.float64), z[j, i + 1].astype(np.float64)
        z01, z11 = z[j + 1, i].astype(np.float64), z[j + 1, i + 1].astype(np.float64)
        out: F64 = (z00 * (1 - u) + z10 * u) * (1 - v) + (z01 * (1 - u) + z11 * u) * v
        if len(self._tiles):
            t = self._tile_of[j, i]
            m = t >= 0
            if m.any():
                out[m] += self._offset_in(t[m], u[m], v[m])
        return out.reshape(shape)

    def cells_at(self, x: F64, y: F64) -> list[tuple[int, int]]:
        """The base cell ``(i, j)`` whose tile :meth:`height` reads at each point."""
        fx = np.clip((x - self.x0) / self.cell, 0.0, self.nx)
        fy = np.clip((y - self.y0) / self.cell, 0.0, self.ny)
        i = np.minimum(fx.astype(np.intp), self.nx - 1)
        j = np.minimum(fy.astype(np.intp), self.ny - 1)
        return list(zip(i.tolist(), j.tolist(), strict=True))

    def _offset_in(self, t: I32, u: F64, v: F64) -> F64:
        """Bilinear deformation (metres) at fractions ``u, v`` of tiled cells ``t``."""
        k = self.k
        gx, gy = u * k, v * k
        a = np.minimum(gx.astype(np.intp), k - 1)
        b = np.minimum(gy.astype(np.intp), k - 1)
        s, r = gx - a, gy - b
        tl = self._tiles
        o00, o10 = tl[t, b, a].astype(np.float64), tl[t, b, a + 1].astype(np.float64)
        o01, o11 = tl[t, b + 1, a].astype(np.float64), tl[t, b + 1, a + 1].astype(np.float64)
        mm: F64 = (o00 * (1 - s) + o10 * s) * (1 - r) + (o01 * (1 - s) + o11 * s) * r
        return mm * 0.001

    def elevation(self, x: npt.ArrayLike, y: npt.ArrayLike) -> F64:
        """Height above mean sea level (the datum) at points: below 0 is water."""
        xa = np.asarray(x, dtype=np.float64)
        ya = np.asarray(y, dtype=np.float64)
        return self.height(xa, ya) - self._bilinear(self.datum, xa, ya)

    def _bilinear(self, grid: F32, x: F64, y: F64) -> F64:
        fx = np.clip((x - self.x0) / self.cell, 0.0, self.nx)
        fy = np.clip((y - self.y0) / self.cell, 0.0, self.ny)
        i = np.minimum(fx.astype(np.intp), self.nx - 1)
        j = np.minimum(fy.astype(np.intp), self.ny - 1)
        u, v = fx - i, fy - j
        g = grid.astype(np.float64)
        out: F64 = (g[j, i] * (1 - u) + g[j, i + 1] * u) * (1 - v) + (
            g[j + 1, i] * (1 - u) + g[j + 1, i + 1] * u
        ) * v
        return out

    def normal(self, x: npt.ArrayLike, y: npt.ArrayLike) -> F64:
        """Unit surface normals (..., 3) at points, from central differences of :meth:`height`."""
        xa = np.asarray(x, dtype=np.float64)
        ya = np.asarray(y, dtype=np.float64)
        e = 0.5 * min(self.fine, self.cell)
        dzdx = (self.height(xa + e, ya) - self.height(xa - e, ya)) / (2 * e)
        dzdy = (self.height(xa, ya + e) - self.height(xa, ya - e)) / (2 * e)
        n = np.stack([-dzdx, -dzdy, np.ones_like(dzdx)], axis=-1)
        out: F64 = n / np.linalg.norm(n, axis=-1, keepdims=True)
        return out

    def intersect(self, p0: npt.ArrayLike, p1: npt.ArrayLike, step: float | None = None) -> Hits:
        """Where segments ``p0 -> p1`` ((n, 3) or (3,)) first meet the ground.

        Each segment is sampled every ``step`` metres along the ground (half a base cell, and no
        more than 1 m where craters are, by default), and the first crossing is refined by
        bisection. A segment that starts below the ground hits at ``t = 0``.
        """
        a = np.atleast_2d(np.asarray(p0, dtype=np.float64))
        b = np.atleast_2d(np.asarray(p1, dtype=np.float64))
        a, b = np.broadcast_arrays(a, b)
        n = len(a)
        if step is None:
            step = min(0.5 * self.cell, 1.0) if len(self.craters) else 0.5 * self.cell
        d = b - a
        horiz = np.hypot(d[:, 0], d[:, 1])
        samples = int(min(max(2, np.ceil(horiz.max(initial=0.0) / step) + 1), 1 << 16))
        ts = np.linspace(0.0, 1.0, samples)
        px = a[:, 0:1] + d[:, 0:1] * ts
        py = a[:, 1:2] + d[:, 1:2] * ts
        pz = a[:, 2:3] + d[:, 2:3] * ts
        below = pz <= self.height(px, py)
        hit = np.asarray(below.any(axis=1))
        first = np.argmax(below, axis=1)
        t = np.full(n, np.nan)
        idx = np.flatnonzero(hit)
        if len(idx):
            k = first[idx]
            at_start = k == 0
            lo = np.where(at_start, 0.0, ts[np.maximum(k - 1, 0)])
            hi = ts[k]
            aa, dd = a[idx], d[idx]
            for _ in range(_BISECT):
                mid = 0.5 * (lo + hi)
                q = aa + dd * mid[:, None]
                under = q[:, 2] <= self.height(q[:, 0], q[:, 1])
                hi = np.where(under, mid, hi)
                lo = np.where(under, lo, mid)
            t[idx] = np.where(at_start, 0.0, hi)
        points = a + d * np.nan_to_num(t)[:, None]
        points[~hit] = np.nan
        return Hits(hit, t, points)

    # -- deformation ----------------------------------------------------------------------------
    def set_crater(self, key: CraterKey, shape: CraterShape | None) -> Window | None:
        """Make the crater ``key`` have ``shape`` (None removes it); the cells it changed."""
        old = self.craters.get(key)
        if old == shape:
            return None
        win = None
        if old is not None:
            del self.craters[key]
            win = self._add(old, -1)
        if shape is not None:
            w = self._add(shape, +1)
            if w is None:
                self.refused += 1
            else:
                self.craters[key] = shape
                win = w.union(win)
        if win is not None:
            self._dirty = win.union(self._dirty)
            self.changes += 1
        return win

    def take_dirty(self) -> Window | None:
        """The cells changed since the last call (what a view must re-draw), then forget them."""
        win, self._dirty = self._dirty, None
        return win

    def follow(self, old: Record | None, new: Record | None) -> Window | None:
        """Keep up with one change of the host matrix (the matrix's watcher)."""
        rec = new if new is not None else old
        if rec is None:
            return None
        return self.set_crater(
            crater_key(rec.owner, rec.object_id), None if new is None else crater_shape(new)
        )

    def rebuild(self, records: Iterable[Record]) -> None:
        """Forget every crater, then apply those of ``records`` in the canonical order."""
        self.clear()
        shapes = {}
        for r in records:
            s = crater_shape(r)
            if s is not None:
                shapes[crater_key(r.owner, r.object_id)] = s
        for key in sorted(shapes):
            self.set_crater(key, shapes[key])

    def clear(self) -> None:
        if self.craters:
            self._dirty = Window(0, 0, self.nx, self.ny)
            self.changes += 1
        self.craters.clear()
        self._tile_of.fill(-1)
        self._tiles = self._tiles[:0]
        self._free.clear()

    def crater_window(self, shape: CraterShape) -> Window | None:
        """The base cells ``shape`` can change (None: it lies wholly outside the field)."""
        x0, y0, x1, y1 = shape.bounds()
        c = self.cell
        i0 = max(0, math.floor((x0 - self.x0) / c))
        j0 = max(0, math.floor((y0 - self.y0) / c))
        i1 = min(self.nx, math.floor((x1 - self.x0) / c) + 1)
        j1 = min(self.ny, math.floor((y1 - self.y0) / c) + 1)
        if i0 >= i1 or j0 >= j1:
            return None
        return Window(i0, j0, i1, j1)

    def _add(self, shape: CraterShape, sign: int) -> Window | None:
        win = self.crater_window(shape)
        if win is None:
            return None
        k, f = self.k, self.fine
        # only the fine nodes of the crater's box (one node of margin; beyond it the profile
        # rounds to 0 mm) are computed: whole fine indices, so neighbouring tiles share the bits
        x0, y0, x1, y1 = shape.bounds()
        a0 = max(win.i0 * k, math.floor((x0 - self.x0) / f) - 1)
        a1 = min(win.i1 * k, math.ceil((x1 - self.x0) / f) + 1)
        b0 = max(win.j0 * k, math.floor((y0 - self.y0) / f) - 1)
        b1 = min(win.j1 * k, math.ceil((y1 - self.y0) / f) + 1)
        xs = self.x0 + np.arange(a0, a1 + 1, dtype=np.float64) * f
        ys = self.y0 + np.arange(b0, b1 + 1, dtype=np.float64) * f
        mm = np.rint(shape.offsets(xs[None, :], ys[:, None]) * 1000.0).astype(np.int32)
        if sign < 0:
            mm = -mm
        for j in range(win.j0, win.j1):
            r0, r1 = max(j * k, b0), min((j + 1) * k, b1)  # the cell's rows, edges shared
            for i in range(win.i0, win.i1):
                c0, c1 = max(i * k, a0), min((i + 1) * k, a1)
                part = mm[r0 - b0 : r1 - b0 + 1, c0 - a0 : c1 - a0 + 1]
                if part.any():
                    self._add_to_tile(j, i, r0 - j * k, c0 - i * k, part)
        return win

    def _add_to_tile(self, j: int, i: int, r: int, c: int, part: I32) -> None:
        """Add millimetres ``part`` at fine node (r, c) of base cell (j, i)'s tile."""
        slot = int(self._tile_of[j, i])
        if slot < 0:  # a new tile: only on a cell's first crater
            slot = self._new_tile()
            self._tile_of[j, i] = slot
        tile = self._tiles[slot]
        here = tile[r : r + part.shape[0], c : c + part.shape[1]]
        here += part
        if (
            not here.any() and not tile.any()
        ):  # back to level: freed, so the sparse form stays canonical
            self._tile_of[j, i] = -1
            self._free.append(slot)

    def _new_tile(self) -> int:
        if not self._free:  # grow by doubling; the new slots are free, lowest first
            n = len(self._tiles)
            size = max(8, 2 * n)
            try:  # in place (realloc moves the pages of a large array instead of copying them)
                self._tiles.resize((size, self.k + 1, self.k + 1), refcheck=True)
            except ValueError:  # a view, or referenced elsewhere: copy
                grown = np.zeros((size, self.k + 1, self.k + 1), dtype=np.int32)
                grown[:n] = self._tiles
                self._tiles = grown
            self._free.extend(range(size - 1, n - 1, -1))
        return self._free.pop()

    # -- drawing and sharing ---------------------------------------------------------------------
    def tiled_cells(self) -> npt.NDArray[np.intp]:
        """(n, 2) ``(j, i)`` of the base cells a crater deforms."""
        out: npt.NDArray[np.intp] = np.argwhere(self._tile_of >= 0)
        return out

    def fine_heights(self, j: int, i: int) -> F64:
        """Heights at the (k + 1) x (k + 1) fine nodes of base cell ``(j, i)``."""
        k = self.k
        s = np.linspace(0.0, 1.0, k + 1)
        u, v = np.meshgrid(s, s)
        z = self.z
        z00, z10 = float(z[j, i]), float(z[j, i + 1])
        z01, z11 = float(z[j + 1, i]), float(z[j + 1, i + 1])
        out: F64 = (z00 * (1 - u) + z10 * u) * (1 - v) + (z01 * (1 - u) + z11 * u) * v
        t = int(self._tile_of[j, i])
        if t >= 0:
            out = out + self._tiles[t].astype(np.float64) * 0.001
        return out

    def digest(self) -> str:
        """SHA-256 of the grid, its placement and every deformation (sparse, in cell order)."""
        h = hashlib.sha256(b"dynfx-heightfield-1")
        h.update(struct.pack("<3i3d", self.nx, self.ny, self.k, self.x0, self.y0, self.cell))
        h.update(self.z.astype("<f4").tobytes())
        h.update(self.datum.astype("<f4").tobytes())
        for j, i in self.tiled_cells():
            h.update(struct.pack("<2i", int(j), int(i)))
            h.update(self._tiles[self._tile_of[j, i]].astype("<i4").tobytes())
        return h.hexdigest()

    def base_digest(self) -> str:
        """SHA-256 of the undeformed grid (what every host must load before any crater)."""
        h = hashlib.sha256(b"dynfx-heightfield-base-1")
        h.update(struct.pack("<2i3d", self.nx, self.ny, self.x0, self.y0, self.cell))
        h.update(self.z.astype("<f4").tobytes())
        h.update(self.datum.astype("<f4").tobytes())
        return h.hexdigest()

    def describe(self) -> dict[str, Any]:
        x0, y0, x1, y1 = self.bounds
        return {
            "bounds": [x0, y0, x1, y1],
            "cell_m": self.cell,
            "fine_cell_m": self.fine,
            "nodes": [self.nx + 1, self.ny + 1],
            "height_range_m": [float(self.z.min()), float(self.z.max())],
            "craters": len(self.craters),
            "deformed_cells": int((self._tile_of >= 0).sum()),
        }
