"""The thesis's wind world: ten cells of constant wind (thesis Figure 11, spec winds.md).

Cells are 2000 m (X) by 5000 m (Y); cells 0-4 run along X in the row Y 0-5000 m, cells 5-9 in the
row Y 5000-10,000 m. Headings are degrees from +X towards +Y, so cells 2|3 and 6|7 oppose each
other as the thesis says. Pitch is zero in every cell: the vertical motion comes from the
convergence of the cells' horizontal winds (:mod:`dynfx.winds.convergence`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from dynfx.winds.convergence import Convergence
from dynfx.winds.field import FloatArray, IntArray, World
from dynfx.winds.scratch import work_array

THESIS_SPEED = (5.0, 25.0, 5.0, 5.0, 20.0, 10.0, 10.0, 10.0, 10.0, 35.0)
"""Wind speed of cells 0-9 in m/s (thesis Figure 11)."""
THESIS_HEADING = (5.0, 5.0, 20.0, 160.0, 180.0, 0.0, 30.0, 170.0, 135.0, 180.0)
"""Wind heading of cells 0-9 in degrees from +X towards +Y (thesis Figure 11)."""


def wind_components(
    speed: FloatArray, heading_deg: FloatArray, pitch_deg: FloatArray
) -> FloatArray:
    """``(n, 3)`` wind from speed, heading and pitch (thesis Eq. 4.1-4.3 with their typos fixed).

    vx = v cos(pitch) cos(heading), vy = v cos(pitch) sin(heading), vz = v sin(pitch).
    """
    h = np.radians(heading_deg)
    p = np.radians(pitch_deg)
    out: FloatArray = np.stack(
        [speed * np.cos(p) * np.cos(h), speed * np.cos(p) * np.sin(h), speed * np.sin(p)], axis=-1
    )
    return out


@dataclass(frozen=True, slots=True)
class CellField:
    """A world of ``columns x rows`` cells of constant horizontal wind plus convergence lift.

    speed, heading : tuple of float
        Per cell, numbered along X first (cell = column + columns * row).
    world : World
        The area the cells tile.
    convergence : Convergence
        How vertical motion is derived from the cells' horizontal winds.
    """

    speed: tuple[float, ...] = THESIS_SPEED
    heading: tuple[float, ...] = THESIS_HEADING
    columns: int = 5
    rows: int = 2
    world: World = field(default_factory=World)
    convergence: Convergence = field(default_factory=Convergence)
    _uv: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = self.columns * self.rows
        if len(self.speed) != n or len(self.heading) != n:
            raise ValueError(
                f"need {n} speeds and headings, got {len(self.speed)}/{len(self.heading)}"
            )
        uvw = wind_components(np.asarray(self.speed), np.asarray(self.heading), np.zeros(n))
        object.__setattr__(self, "_uv", np.ascontiguousarray(uvw[:, :2]))

    @property
    def cell_width(self) -> float:
        return (self.world.x_max - self.world.x_min) / self.columns

    @property
    def cell_depth(self) -> float:
        return (self.world.y_max - self.world.y_min) / self.rows

    def cell_bounds(self, cell: int) -> tuple[float, float, float, float]:
        """``(x0, x1, y0, y1)`` of ``cell``."""
        col, row = cell % self.columns, cell // self.columns
        x0 = self.world.x_min + col * self.cell_width
        y0 = self.world.y_min + row * self.cell_depth
        return (x0, x0 + self.cell_width, y0, y0 + self.cell_depth)

    def cell_wind(self, cell: int) -> FloatArray:
        """``(3,)`` horizontal wind of ``cell`` (w = 0)."""
        return np.array([self._uv[cell, 0], self._uv[cell, 1], 0.0])

    def _column(self, x: FloatArray) -> npt.NDArray[np.intp]:
        col = (x - self.world.x_min) * (1.0 / self.cell_width)
        # clip below the last column's upper edge, then truncate: floor for non-negative values
        np.clip(col, 0.0, self.columns - 1e-9, out=col)
        return col.astype(np.intp)

    def _row(self, y: FloatArray) -> npt.NDArray[np.intp]:
        row = (y - self.world.y_min) * (1.0 / self.cell_depth)
        np.clip(row, 0.0, self.rows - 1e-9, out=row)
        return row.astype(np.intp)

    def _nearest_cell(self, xyz: FloatArray) -> IntArray:
        out: IntArray = (self._column(xyz[:, 0]) + self.columns * self._row(xyz[:, 1])).astype(
            np.int32
        )
        return out

    def horizontal_at(self, xyz: FloatArray, t: float) -> FloatArray:
        """``(n, 2)`` the cell wind (u, v); a point outside takes its nearest cell's wind."""
        out: FloatArray = self._uv[self._nearest_cell(xyz)]
        return out

    def _index_into(
        self, coord: FloatArray, shift: float, origin: float, inv: float, top: float, out: IntArray
    ) -> None:
        """``out (n,)``: the column (or row) of ``coord + shift``, with the arithmetic of
        :meth:`_column` / :meth:`_row` on shifted probes, step by step in one work array."""
        f = work_array("cells.index", coord.shape, np.float64)
        if shift:
            np.add(coord, shift, out=f)
            f -= origin
        else:
            np.subtract(coord, origin, out=f)
        f *= inv
        np.clip(f, 0.0, top, out=f)
        np.copyto(out, f, casting="unsafe")  # truncation: the floor, the values being >= 0

    def _columns_into(self, x: FloatArray, shift: float, out: IntArray) -> None:
        w = self.world
        self._index_into(x, shift, w.x_min, 1.0 / self.cell_width, self.columns - 1e-9, out)

    def _rows_into(self, y: FloatArray, shift: float, out: IntArray) -> None:
        w = self.world
        self._index_into(y, shift, w.y_min, 1.0 / self.cell_depth, self.rows - 1e-9, out)

    def wind_at(self, xyz: FloatArray, t: float) -> FloatArray:
        # The same as horizontal_at + convergence.vertical_motion (tests hold them equal), with
        # the probes' cells found per axis: a point's X neighbours share its row, its Y neighbours
        # its column, so six 1-D lookups replace four full ones (the step's hot path). The
        # temporaries are work arrays (dynfx.winds.scratch): a step allocates only its result.
        n = xyz.shape[0]
        x, y = xyz[:, 0], xyz[:, 1]
        h = 0.5 * self.convergence.length
        c = self.columns
        u = np.ascontiguousarray(self._uv[:, 0])
        v = np.ascontiguousarray(self._uv[:, 1])
        col = work_array("cells.col", (n,), np.int32)
        row = work_array("cells.row", (n,), np.int32)  # row * columns
        probe = work_array("cells.probe", (n,), np.int32)
        div = work_array("cells.div", (n,), np.float64)
        part = work_array("cells.part", (n,), np.float64)
        out = np.empty((n, 3), dtype=np.float64)
        self._columns_into(x, 0.0, col)
        self._rows_into(y, 0.0, row)
        row *= c
        np.add(col, row, out=probe)
        np.take(u, probe, out=part, mode="clip")
        out[:, 0] = part
        np.take(v, probe, out=part, mode="clip")
        out[:, 1] = part
        self._columns_into(x, h, probe)  # east
        probe += row
        np.take(u, probe, out=div, mode="clip")
        self._columns_into(x, -h, probe)  # west
        probe += row
        np.take(u, probe, out=part, mode="clip")
        div -= part
        self._rows_into(y, h, probe)  # north
        probe *= c
        probe += col
        np.take(v, probe, out=part, mode="clip")
        div += part
        self._rows_into(y, -h, probe)  # south
        probe *= c
        probe += col
        np.take(v, probe, out=part, mode="clip")
        div -= part
        div *= 1.0 / self.convergence.length
        np.clip(xyz[:, 2], 0.0, self.convergence.depth, out=part)
        div *= part
        np.negative(div, out=out[:, 2])
        return out

    def cell_at(self, xyz: FloatArray) -> IntArray:
        n = xyz.shape[0]
        x, y = xyz[:, 0], xyz[:, 1]
        w = self.world
        out = np.empty(n, dtype=np.int32)
        col = work_array("cells.col", (n,), np.int32)
        self._columns_into(x, 0.0, col)
        self._rows_into(y, 0.0, out)
        out *= self.columns
        out += col
        inside = work_array("cells.inside", (n,), np.bool_)
        test = work_array("cells.test", (n,), np.bool_)
        np.greater_equal(x, w.x_min, out=inside)
        inside &= np.less_equal(x, w.x_max, out=test)
        inside &= np.greater_equal(y, w.y_min, out=test)
        inside &= np.less_equal(y, w.y_max, out=test)
        np.copyto(out, -1, where=np.logical_not(inside, out=test))
        return out
