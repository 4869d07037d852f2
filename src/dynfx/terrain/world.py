"""The exercise's world: where it is on the Earth (the origin of its local frame) and its ground.

Every tool of one exercise uses the same world: the same origin, so that local east/north/up
metres map to the same DIS world coordinates (ECEF), and the same height field, so that every
host deforms the same bits. A flat world is today's thesis database: level ground at sea level,
``extent`` metres east and north of the origin. A world on real elevation data comes from
:func:`dynfx.terrain.elevation.load_ground`.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dynfx.errors import UserError
from dynfx.terrain.frame import ORIGIN, WORLD_SIZE, Frame
from dynfx.terrain.heightfield import HeightField

LatLonAlt = tuple[float, float, float]
FORMAT = "dynfx-ground-1"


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
        """The world as a numpy ``.npz`` (origin, source, base grid; craters come from the host
        matrix): the exercise's hosts load it, so every host starts from the same bits."""
        g = self.ground
        with open(path, "wb") as fh:
            np.savez(
                fh,
                format=np.array(FORMAT),
                origin=np.array(self.origin, dtype=np.float64),
                source=np.array(self.source),
                placement=np.array([g.x0, g.y0, g.cell]),
                z=g.z,
                datum=g.datum,
            )

    @classmethod
    def load(cls, path: Path) -> World:
        """A world saved by :meth:`save`; anything else is a :class:`UserError`."""
        try:
            with np.load(path, allow_pickle=False) as f:
                if str(f["format"]) != FORMAT:
                    raise UserError(f"{path}: not a dynfx ground file ({FORMAT})")
                lat, lon, alt = (float(v) for v in f["origin"])
                x0, y0, cell = (float(v) for v in f["placement"])
                ground = HeightField(f["z"], x0, y0, cell, datum=f["datum"])
                return cls((lat, lon, alt), ground, str(f["source"]))
        except OSError as exc:
            raise UserError(f"{path}: cannot read ({exc.strerror or exc})") from None
        except (KeyError, ValueError, zipfile.BadZipFile) as exc:
            raise UserError(f"{path}: not a dynfx ground file ({exc})") from None
