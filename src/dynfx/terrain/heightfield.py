"""The ground of the exercise: a grid of heights in the local east/north/up frame, and the
deformations craters cut into it (numpy only; loading real elevation data is in
:mod:`dynfx.terrain.elevation`).

Two levels, so that a 4 m crater shows on an 80 m elevation grid:

* the **base**: heights (float32) at the nodes of a regular grid, ``x = x0 + i * cell``,
  ``y = y0 + j * cell``; row ``j`` runs north, column ``i`` east;
* **deformation blocks**: offsets in whole millimetres (int32) at the nodes of the global **fine
  lattice**, ``k`` times finer than the base (``fine = cell / k``, about 0.5 m; fine node
  ``(b, a)`` is at ``x0 + a * fine, y0 + b * fine``), kept in square blocks of :data:`BLOCK` x
  :data:`BLOCK` nodes that exist only where a crater's box reaches: a crater costs in proportion
  to its own area, and memory in proportion to the cratered area, whatever the base cell.

The height is the bilinear base plus the bilinear offsets of the fine cell a point lies in (within
its base cell). Offsets are integers, so adding and removing craters is exact and commutative: the
same set of craters gives the same bits whatever order they were applied in (the canonical order
-- owner, then object ID -- is what a rebuild uses), and removing a crater restores the ground
exactly. A block whose offsets return to zero is freed, so the sparse form, and the
:meth:`HeightField.digest` (blocks in lattice order), are canonical too.
"""

from __future__ import annotations

import hashlib
import math
import struct
from collections.abc import Iterable
from dataclasses import dataclass
from itertools import repeat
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
#: fine nodes along a side of a deformation block (8 m at 0.5 m: a 4 m crater's box spans 2 x 2)
BLOCK = 16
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


def _empty_pool() -> I32:
    """A pool of deformation blocks holding only slot 0, the level block."""
    return np.zeros((1, BLOCK, BLOCK), dtype=np.int32)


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
        # blocks of the fine lattice: row ``key // _blocks_x``, column ``key % _blocks_x``
        self._blocks_x = (self.nx * self.k) // BLOCK + 1
        self._slot_of: dict[int, int] = {}  # block key -> its slot in _pool
        self._pool: I32 = _empty_pool()  # slot 0: the level block, read where no block is
        self._free: list[int] = []  # slots holding zeros, to reuse
        self._key_of: list[int] = [-1]  # slot -> the key of the block it holds
        # per base cell, how many of its (k + 1)^2 fine nodes (edges included) are not zero
        self._nonzero: I32 = np.zeros((self.ny, self.nx), dtype=np.int32)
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
        if self._slot_of:
            m = self._nonzero[j, i] > 0
            if m.any():
                out[m] += self._offset_in(j[m], i[m], u[m], v[m])
        return out.reshape(shape)

    def cells_at(self, x: F64, y: F64) -> list[tuple[int, int]]:
        """The base cell ``(i, j)`` whose heights and offsets :meth:`height` reads at each point."""
        fx = np.clip((x - self.x0) / self.cell, 0.0, self.nx)
        fy = np.clip((y - self.y0) / self.cell, 0.0, self.ny)
        i = np.minimum(fx.astype(np.intp), self.nx - 1)
        j = np.minimum(fy.astype(np.intp), self.ny - 1)
        return list(zip(i.tolist(), j.tolist(), strict=True))

    def _offset_in(self, j: npt.NDArray[np.intp], i: npt.NDArray[np.intp], u: F64, v: F64) -> F64:
        """Bilinear deformation (metres) at fractions ``u, v`` of base cells ``(j, i)``."""
        k = self.k
        gx, gy = u * k, v * k
        a = np.minimum(gx.astype(np.intp), k - 1)
        b = np.minimum(gy.astype(np.intp), k - 1)
        s, r = gx - a, gy - b
        col, row = i * k + a, j * k + b  # the fine cell's lower-left node in the lattice
        n = len(col)
        o = self._nodes(np.concatenate([row, row, row + 1, row + 1]),
                        np.concatenate([col, col + 1, col, col + 1])).astype(np.float64)  # fmt: skip
        o00, o10, o01, o11 = o[:n], o[n : 2 * n], o[2 * n : 3 * n], o[3 * n :]
        mm: F64 = (o00 * (1 - s) + o10 * s) * (1 - r) + (o01 * (1 - s) + o11 * s) * r
        return mm * 0.001

    def _nodes(self, row: npt.NDArray[np.intp], col: npt.NDArray[np.intp]) -> I32:
        """The offsets (mm) at fine-lattice nodes ``(row, col)``: 0 where no block is."""
        keys = (row // BLOCK) * self._blocks_x + col // BLOCK
        slots = np.fromiter(map(self._slot_of.get, keys.tolist(), repeat(0)), np.intp, len(keys))
        out: I32 = self._pool[slots, row % BLOCK, col % BLOCK]
        return out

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
        self._slot_of.clear()
        self._pool = _empty_pool()
        self._free.clear()
        self._key_of = [-1]
        self._nonzero.fill(0)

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
        # rounds to 0 mm) within its window's cells are computed: whole fine indices, so every
        # crater computes a node alike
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
        rows, cols = mm.shape
        slots = self._block_slots(b0, a0, rows, cols, make=True)
        lattice = self._lattice(slots)
        r, c = b0 % BLOCK, a0 % BLOCK
        box = lattice[r : r + rows, c : c + cols]
        old = box.copy()
        box += mm
        self._store(slots, lattice)
        self._count_nonzero(b0, a0, old, box)
        return win

    def _block_slots(self, b0: int, a0: int, rows: int, cols: int, make: bool) -> I32:
        """The slots of the blocks the box of ``rows x cols`` fine nodes from node ``(b0, a0)``
        meets, as a grid over them; where no block is, a new one if ``make``, else 0 (the level
        block)."""
        by0, bx0 = b0 // BLOCK, a0 // BLOCK
        nby, nbx = (b0 + rows - 1) // BLOCK - by0 + 1, (a0 + cols - 1) // BLOCK - bx0 + 1
        slot_of, grid = self._slot_of, []
        for y in range(nby):
            key0 = (by0 + y) * self._blocks_x + bx0
            row = [slot_of.get(key0 + x, 0) for x in range(nbx)]
            for x in range(nbx) if make else ():
                if not row[x]:  # a new block: the first crater reaching it
                    row[x] = slot_of[key0 + x] = self._new_block(key0 + x)
            grid.append(row)
        return np.array(grid, dtype=np.int32)

    def _lattice(self, slots: I32) -> I32:
        """The offsets of a grid of blocks, as one array of the fine lattice (a copy)."""
        nby, nbx = slots.shape
        out: I32 = self._pool[slots].transpose(0, 2, 1, 3).reshape(nby * BLOCK, nbx * BLOCK)
        return out

    def _store(self, slots: I32, lattice: I32) -> None:
        """Write back the offsets ``lattice`` of the grid of blocks ``slots``, freeing the blocks
        that went back to level (so the sparse form stays canonical)."""
        nby, nbx = slots.shape
        blocks = lattice.reshape(nby, BLOCK, nbx, BLOCK)
        self._pool[slots] = blocks.transpose(0, 2, 1, 3)
        level = ~blocks.any(axis=(1, 3))
        for slot in slots[level].tolist():
            del self._slot_of[self._key_of[slot]]
            self._free.append(slot)

    def _count_nonzero(self, b0: int, a0: int, old: I32, new: I32) -> None:
        """Keep each base cell's count of nonzero fine nodes as the box of offsets from node
        ``(b0, a0)`` goes from ``old`` to ``new``: a cell's nodes are its rows ``j k .. (j + 1)
        k`` and columns ``i k .. (i + 1) k``, edges shared with its neighbours."""
        k = self.k
        rows, cols = new.shape
        j, i = b0 // k, a0 // k
        if b0 > j * k and a0 > i * k and b0 + rows <= (j + 1) * k and a0 + cols <= (i + 1) * k:
            # inside one cell, off its edges (a crater smaller than a cell, most often)
            self._nonzero[j, i] += np.count_nonzero(new) - np.count_nonzero(old)
            return
        change = (new != 0).astype(np.int32) - (old != 0)
        total = np.zeros((rows + 1, cols + 1), dtype=np.int32)  # sums of change[:r, :c]
        np.cumsum(np.cumsum(change, axis=0), axis=1, out=total[1:, 1:])
        j0, j1 = max(0, -(-b0 // k) - 1), min(self.ny, (b0 + rows - 1) // k + 1)
        i0, i1 = max(0, -(-a0 // k) - 1), min(self.nx, (a0 + cols - 1) // k + 1)
        lo = [min(max(j * k - b0, 0), rows) for j in range(j0, j1)]
        hi = [min(max((j + 1) * k + 1 - b0, 0), rows) for j in range(j0, j1)]
        left = [min(max(i * k - a0, 0), cols) for i in range(i0, i1)]
        right = [min(max((i + 1) * k + 1 - a0, 0), cols) for i in range(i0, i1)]
        below, above = total[lo], total[hi]
        in_cell = above[:, right] - below[:, right] - above[:, left] + below[:, left]
        self._nonzero[j0:j1, i0:i1] += in_cell

    def _new_block(self, key: int) -> int:
        """A slot, holding zeros, for the block ``key``."""
        if not self._free:  # grow by doubling; the new slots are free, lowest first
            n = len(self._pool)
            size = max(64, 2 * n)
            try:  # in place (realloc moves the pages of a large array instead of copying them)
                self._pool.resize((size, BLOCK, BLOCK), refcheck=True)
            except ValueError:  # a view, or referenced elsewhere: copy
                grown = np.zeros((size, BLOCK, BLOCK), dtype=np.int32)
                grown[:n] = self._pool
                self._pool = grown
            self._free.extend(range(size - 1, n - 1, -1))
            self._key_of.extend([-1] * (size - n))
        slot = self._free.pop()
        self._key_of[slot] = key
        return slot

    def _gather(self, b0: int, a0: int, rows: int, cols: int) -> I32:
        """The offsets (mm) of the box of ``rows x cols`` fine nodes from node ``(b0, a0)``."""
        lattice = self._lattice(self._block_slots(b0, a0, rows, cols, make=False))
        r, c = b0 % BLOCK, a0 % BLOCK
        out: I32 = lattice[r : r + rows, c : c + cols]
        return out

    # -- drawing and sharing ---------------------------------------------------------------------
    def tiled_cells(self) -> npt.NDArray[np.intp]:
        """(n, 2) ``(j, i)`` of the base cells a crater deforms (a fine node of theirs, edges
        included, is not at 0), in row order."""
        out: npt.NDArray[np.intp] = np.argwhere(self._nonzero > 0)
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
        if self._nonzero[j, i] > 0:
            out = out + self._gather(j * k, i * k, k + 1, k + 1).astype(np.float64) * 0.001
        return out

    def digest(self) -> str:
        """SHA-256 of the grid, its placement and every deformation (the blocks not at 0, in
        lattice order: the same bits for the same craters whatever order they came in)."""
        h = hashlib.sha256(b"dynfx-heightfield-2")
        h.update(struct.pack("<4i3d", self.nx, self.ny, self.k, BLOCK, self.x0, self.y0, self.cell))
        h.update(self.z.astype("<f4").tobytes())
        h.update(self.datum.astype("<f4").tobytes())
        for key in sorted(self._slot_of):
            h.update(struct.pack("<2i", *divmod(key, self._blocks_x)))
            h.update(self._pool[self._slot_of[key]].astype("<i4").tobytes())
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
            "deformed_cells": int((self._nonzero > 0).sum()),
            "deformation_blocks": len(self._slot_of),
            "deformation_bytes": len(self._slot_of) * BLOCK * BLOCK * 4,  # the blocks in use
        }
