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

    def wind_at(self, xyz: FloatArray, t: float) -> FloatArray:
        # The same as horizontal_at + convergence.vertical_motion (tests hold them equal), with
        # the probes' cells found per axis: a point's X neighbours share its row, its Y neighbours
        # its column, so six 1-D lookups replace four full ones (the step's hot path).
        x, y = xyz[:, 0], xyz[:, 1]
        h = 0.5 * self.convergence.length
        c = self.columns
        col, row = self._column(x), self._row(y) * c
        u, v = self._uv[:, 0], self._uv[:, 1]
        out = np.empty((xyz.shape[0], 3), dtype=np.float64)
        here = col + row
        out[:, 0] = u[here]
        out[:, 1] = v[here]
        east = self._column(x + h) + row
        west = self._column(x - h) + row
        north = col + self._row(y + h) * c
        south = col + self._row(y - h) * c
        div = (u[east] - u[west] + v[north] - v[south]) * (1.0 / self.convergence.length)
        out[:, 2] = -div * np.clip(xyz[:, 2], 0.0, self.convergence.depth)
        return out

    def cell_at(self, xyz: FloatArray) -> IntArray:
        cell = self._nearest_cell(xyz)
        w = self.world
        inside = (
            (xyz[:, 0] >= w.x_min)
            & (xyz[:, 0] <= w.x_max)
            & (xyz[:, 1] >= w.y_min)
            & (xyz[:, 1] <= w.y_max)
        )
        out: IntArray = np.where(inside, cell, -1).astype(np.int32)
        return out
