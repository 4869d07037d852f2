"""Ray picking against polygons (the thesis's "intersection routine" for the S key).

Möller-Trumbore over every triangle at once (quads as two triangles), both faces count.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]

#: the thesis's reach: "in front of and close enough to the viewer ... (within 5000 meters)"
MAX_RANGE = 5000.0


@dataclass(frozen=True)
class Hit:
    """Where a ray met a polygon: distance along the (unit) ray, the point and the polygon."""

    distance: float
    point: F64
    polygon: int


def triangles_of(polygons: F64) -> tuple[F64, NDArray[np.int64]]:
    """(m, 3, 3) triangles of (n, k, 3) polygons (k = 3 or 4) and each one's polygon number."""
    n, k = polygons.shape[0], polygons.shape[1]
    if k == 3:
        return polygons, np.arange(n, dtype=np.int64)
    first = polygons[:, [0, 1, 2]]
    second = polygons[:, [0, 2, 3]]
    tris = np.stack([first, second], axis=1).reshape(-1, 3, 3)
    return tris, np.repeat(np.arange(n, dtype=np.int64), 2)


def ray_hit(polygons: F64, origin: F64, direction: F64, max_range: float = MAX_RANGE) -> Hit | None:
    """The nearest polygon of (n, k, 3) ``polygons`` the ray meets within ``max_range``, or None."""
    origin = np.asarray(origin, dtype=np.float64).reshape(3)
    d = np.asarray(direction, dtype=np.float64).reshape(3)
    d = d / np.linalg.norm(d)
    if len(polygons) == 0:
        return None
    tris, owner = triangles_of(np.asarray(polygons, dtype=np.float64))
    v0 = tris[:, 0]
    e1 = tris[:, 1] - v0
    e2 = tris[:, 2] - v0
    p = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, p)
    ok = np.abs(det) > 1e-12
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = origin - v0
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    v = (q @ d) * inv
    t = np.einsum("ij,ij->i", e2, q) * inv
    inside = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 1e-9) & (t <= max_range)
    if not inside.any():
        return None
    t = np.where(inside, t, np.inf)
    i = int(np.argmin(t))
    return Hit(distance=float(t[i]), point=origin + d * t[i], polygon=int(owner[i]))
