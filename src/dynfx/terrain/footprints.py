"""The terrain manager's index of standing objects by footprint: which object an entity impact hit.

An impact damages the newest standing non-crater object whose footprint -- its location plus its
length and width extents, with a tolerance of :data:`TOLERANCE_M` -- holds the detonation's point
(docs/terrain.md, "The damage table"). Scanning every record for that is the cost of a full matrix
per impact; here each footprint is entered in the square cells of a grid (:data:`CELL_M`) it
covers, so a query looks at the few objects of one cell. A footprint over more than
:data:`MAX_CELLS` cells (a huge or malformed object) is kept in a short list every query checks.
"""

from __future__ import annotations

import math

from dynfx.dis.enums import ObjectType
from dynfx.terrain.matrix import HostKey, Record

TOLERANCE_M = 5.0
CELL_M = 64.0
MAX_CELLS = 64

ObjectKey = tuple[HostKey, int]  # (owner, object ID)
Cell = tuple[int, int]


def indexed(rec: Record) -> bool:
    """Whether an impact can hit ``rec``: standing, not a crater."""
    return not rec.deleted and rec.object_type != ObjectType.CRATER


def holds(rec: Record, x: float, y: float) -> bool:
    """Whether ``rec``'s footprint (with the tolerance) holds the point."""
    dx, dy = x - rec.location[0], y - rec.location[1]
    t = TOLERANCE_M
    return (
        rec.length[0] - t <= dx <= rec.length[1] + t and rec.width[0] - t <= dy <= rec.width[1] + t
    )


class FootprintIndex:
    """Standing non-crater objects in grid cells of their footprints."""

    def __init__(self) -> None:
        self._cells: dict[Cell, dict[ObjectKey, Record]] = {}
        self._where: dict[ObjectKey, list[Cell] | None] = {}  # None: in the large list
        self._large: dict[ObjectKey, Record] = {}

    def __len__(self) -> int:
        return len(self._where)

    def update(self, rec: Record) -> None:
        """Follow one change of a record (a Create/Modify or a Deletion of it)."""
        key = (rec.owner, rec.object_id)
        self._remove(key)
        if indexed(rec):
            self._add(key, rec)

    def _cells_of(self, rec: Record) -> list[Cell] | None:
        t = TOLERANCE_M
        x, y = rec.location[0], rec.location[1]
        box = (
            x + rec.length[0] - t,
            y + rec.width[0] - t,
            x + rec.length[1] + t,
            y + rec.width[1] + t,
        )
        if not all(math.isfinite(v) for v in box):
            return None
        i0, j0 = math.floor(box[0] / CELL_M), math.floor(box[1] / CELL_M)
        i1, j1 = math.floor(box[2] / CELL_M), math.floor(box[3] / CELL_M)
        if (i1 - i0 + 1) * (j1 - j0 + 1) > MAX_CELLS:
            return None
        return [(i, j) for i in range(i0, i1 + 1) for j in range(j0, j1 + 1)]

    def _add(self, key: ObjectKey, rec: Record) -> None:
        cells = self._cells_of(rec)
        self._where[key] = cells
        if cells is None:
            self._large[key] = rec
            return
        for c in cells:
            self._cells.setdefault(c, {})[key] = rec

    def _remove(self, key: ObjectKey) -> None:
        if key not in self._where:
            return
        cells = self._where.pop(key)
        if cells is None:
            del self._large[key]
            return
        for c in cells:
            objects = self._cells[c]
            del objects[key]
            if not objects:
                del self._cells[c]

    def object_at(self, x: float, y: float) -> Record | None:
        """The newest standing non-crater object whose footprint holds ``(x, y)``."""
        if not (math.isfinite(x) and math.isfinite(y)):
            return None
        here = self._cells.get((math.floor(x / CELL_M), math.floor(y / CELL_M)), {})
        best: Record | None = None
        for group in (here, self._large):
            for r in group.values():
                if holds(r, x, y) and (best is None or r.seq > best.seq):
                    best = r
        return best
