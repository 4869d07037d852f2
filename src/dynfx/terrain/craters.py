"""Craters as deformations of the ground (the thesis's open problem, VII.B): a bowl with a rim.

A crater record of the host matrix (object type CRATER) maps to a :class:`CraterShape`: its
centre is the record's location plus the middle of its length/width extents, its radii are half
those extents, its depth is ``-height[0]`` and its heading the orientation's psi. The profile,
with ``rho`` the elliptical distance from the centre in units of the radius, is

* inside the bowl (``rho < 1``): ``(d + h) rho^2 - d`` -- the floor at ``-d``, the rim crest at ``+h``;
* on the rim's outer slope (``1 <= rho < 2``): ``h (2 - rho)^2`` -- down to the undisturbed ground;

with the rim height ``h = 3 d / 8``: the bowl's volume ``pi R^2 (d - h) / 2`` then equals the
rim's ``5 pi h R^2 / 6``, so the crater conserves volume (the dug soil is the rim). Only ``+ - * /``
and ``sqrt`` are used, which IEEE 754 rounds exactly, so every host computes the same bits; a
crater turned by a heading psi other than 0 also uses ``cos``/``sin``, whose last bit may differ
between C libraries (dynfx's own craters have psi 0).

A record larger than :data:`MAX_RADIUS_M` or deeper than :data:`MAX_DEPTH_M` deforms nothing (every
host refuses it alike): the Create/Modify fields are any float32, and a remote 1e30 m crater must
not exhaust memory or overflow the millimetre offsets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from dynfx.dis.enums import ObjectType
from dynfx.terrain.matrix import HostKey, Record

#: the rim crest as a fraction of the depth that makes the crater conserve volume
RIM = 3.0 / 8.0
#: the outer edge of the rim's slope, in radii
REACH = 2.0
#: the largest crater that deforms the ground (a 500 m bowl; the default table's largest is 120 m)
MAX_RADIUS_M = 250.0
MAX_DEPTH_M = 100.0

F64 = npt.NDArray[np.float64]
CraterKey = tuple[int, int, int]  # (site, host, object ID): the canonical order


@dataclass(frozen=True, slots=True)
class CraterShape:
    """An elliptical crater: centre (ENU metres), radii along its heading and across, depth."""

    cx: float
    cy: float
    rx: float
    ry: float
    depth: float
    psi: float = 0.0

    def bounds(self) -> tuple[float, float, float, float]:
        """The axis-aligned box (x0, y0, x1, y1) outside which the crater changes nothing."""
        c, s = math.cos(self.psi), math.sin(self.psi)
        ex = REACH * math.hypot(self.rx * c, self.ry * s)
        ey = REACH * math.hypot(self.rx * s, self.ry * c)
        return (self.cx - ex, self.cy - ey, self.cx + ex, self.cy + ey)

    def offsets(self, x: F64, y: F64) -> F64:
        """The change of height in metres at points ``x, y`` (arrays of one shape)."""
        dx, dy = x - self.cx, y - self.cy
        if self.psi:
            c, s = math.cos(self.psi), math.sin(self.psi)
            dx, dy = dx * c + dy * s, dy * c - dx * s
        rho2 = (dx / self.rx) ** 2 + (dy / self.ry) ** 2
        d, h = self.depth, RIM * self.depth
        bowl = (d + h) * rho2 - d
        rim = h * (REACH - np.sqrt(rho2)) ** 2
        out: F64 = np.where(rho2 < 1.0, bowl, np.where(rho2 < REACH * REACH, rim, 0.0))
        return out


def crater_shape(rec: Record) -> CraterShape | None:
    """The deformation a host-matrix record makes: a standing crater of some size, else None."""
    if rec.deleted or rec.object_type != ObjectType.CRATER:
        return None
    rx = (rec.length[1] - rec.length[0]) / 2.0
    ry = (rec.width[1] - rec.width[0]) / 2.0
    depth = -rec.height[0]
    if not (0.0 < rx <= MAX_RADIUS_M and 0.0 < ry <= MAX_RADIUS_M and 0.0 < depth <= MAX_DEPTH_M):
        return None
    if not all(math.isfinite(v) for v in (rx, ry, depth, *rec.location, rec.orientation[0])):
        return None
    psi = rec.orientation[0]
    c, s = math.cos(psi), math.sin(psi)
    mx, my = (rec.length[0] + rec.length[1]) / 2.0, (rec.width[0] + rec.width[1]) / 2.0
    cx = rec.location[0] + (mx * c - my * s if psi else mx)
    cy = rec.location[1] + (mx * s + my * c if psi else my)
    return CraterShape(cx, cy, rx, ry, depth, psi)


def crater_key(owner: HostKey, object_id: int) -> CraterKey:
    return (owner[0], owner[1], object_id)
