"""The exercise's world: where it is on the Earth (the origin of its local frame) and its ground.

Every tool of one exercise uses the same world: the same origin, so that local east/north/up
metres map to the same DIS world coordinates (ECEF), and the same height field, so that every
host deforms the same bits. A flat world is today's thesis database: level ground at sea level,
``extent`` metres east and north of the origin. A world on real elevation data comes from
:func:`dynfx.terrain.elevation.load_ground`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dynfx.terrain.frame import ORIGIN, WORLD_SIZE, Frame
from dynfx.terrain.heightfield import HeightField

LatLonAlt = tuple[float, float, float]


@dataclass
class World:
    """The origin (latitude, longitude in degrees, altitude in metres), the ground, its source."""

    origin: LatLonAlt
    ground: HeightField
    source: str = "flat"
    frame: Frame = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.frame = Frame(*self.origin)

    @classmethod
    def flat(cls, origin: LatLonAlt = ORIGIN, extent: float = WORLD_SIZE) -> World:
        """Level ground over ``[0, extent]`` metres east and north of the origin."""
        return cls(origin, HeightField.flat(0.0, 0.0, extent, extent), "flat")

    @property
    def box(self) -> tuple[float, float, float, float]:
        """(x0, y0, x1, y1): the local east/north metres the exercise happens in."""
        return self.ground.bounds

    @property
    def flat_ground(self) -> bool:
        return self.source == "flat"

    def to_json(self) -> dict[str, Any]:
        return {
            "origin": list(self.origin),
            "source": self.source,
            "box": list(self.box),
            "cell_m": self.ground.cell,
            "base_digest": self.ground.base_digest(),
        }

    def save(self, path: Path) -> None:
        """The ground (``.npz``) for host processes: every host then starts from the same bits."""
        self.ground.save(path)

    @classmethod
    def load(cls, origin: LatLonAlt, path: Path, source: str) -> World:
        return cls(origin, HeightField.load(path), source)
