"""Geometry that the explodable form and the model readers share, written to give the same bits
on every CPU: points through a 4x4 matrix, matrix products, polygon centres and normals, and ear
clipping of a simple planar polygon."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]

#: a polygon whose doubled area is below this (relative to its longest edge squared) is degenerate
DEGENERATE_RELATIVE_AREA = 1e-12


def transform_points(points: F64, m: F64) -> F64:
    """(n, 3) ``points`` through the 4x4 column-vector matrix ``m`` (``m @ [p, 1]``), each product
    written out: no BLAS, whose fused multiply-adds give other bits on other CPUs."""
    out = np.empty((len(points), 3))
    for r in range(3):
        out[:, r] = (points[:, 0] * m[r, 0] + points[:, 1] * m[r, 1] + points[:, 2] * m[r, 2]) + m[
            r, 3
        ]
    return out


def compose(a: F64, b: F64) -> F64:
    """The 4x4 product ``a @ b`` summed in a fixed order on Python floats."""
    return np.array(
        [
            [sum(float(a[r, k]) * float(b[k, c]) for k in range(4)) for c in range(4)]
            for r in range(4)
        ]
    )


def corner_mean(positions: F64) -> F64:
    """(n, 3) the mean of each polygon's k corners of (n, k, 3), summed in corner order (the same
    bits on every CPU, unlike a vectorised reduction)."""
    total = positions[:, 0].copy()
    for c in range(1, positions.shape[1]):
        total = total + positions[:, c]
    return total / float(positions.shape[1])


def triangulate_polygon(points: F64) -> list[tuple[int, int, int]]:
    """Triangles (corner numbers, in the polygon's winding) of a simple planar polygon (k, 3),
    concave or not, by ear clipping in the plane of its Newell normal."""
    pts = np.asarray(points, dtype=np.float64)
    k = len(pts)
    if k < 3:
        return []
    nxt = np.roll(pts, -1, axis=0)
    normal = np.cross(pts, nxt).sum(axis=0)  # Newell: twice the area vector
    if not np.any(normal):
        return [(0, i, i + 1) for i in range(1, k - 1)]
    drop = int(np.argmax(np.abs(normal)))
    keep = [a for a in range(3) if a != drop]
    uv = pts[:, keep]
    if normal[drop] * (1 if drop != 1 else -1) < 0:  # make the 2-D outline counter-clockwise
        uv = uv[:, ::-1]

    def cross2(o: F64, a: F64, b: F64) -> float:
        return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))

    ring = list(range(k))
    tris: list[tuple[int, int, int]] = []
    guard = 0
    while len(ring) > 3 and guard < 4 * k * k:
        guard += 1
        clipped = False
        for j in range(len(ring)):
            a, b, c = ring[j - 1], ring[j], ring[(j + 1) % len(ring)]
            if cross2(uv[a], uv[b], uv[c]) <= 1e-15:
                continue  # reflex or flat corner: not an ear
            inside = False
            for m in ring:
                if (
                    m in (a, b, c)
                    or (uv[m] == uv[a]).all()
                    or (uv[m] == uv[b]).all()
                    or (uv[m] == uv[c]).all()
                ):
                    continue
                if (
                    cross2(uv[a], uv[b], uv[m]) >= 0
                    and cross2(uv[b], uv[c], uv[m]) >= 0
                    and cross2(uv[c], uv[a], uv[m]) >= 0
                ):
                    inside = True
                    break
            if not inside:
                tris.append((a, b, c))
                ring.pop(j)
                clipped = True
                break
        if not clipped:  # not simple: finish as a fan rather than loop
            break
    tris += [(ring[0], ring[i], ring[i + 1]) for i in range(1, len(ring) - 1)]
    return tris


def polygon_normals(positions: F64) -> tuple[F64, NDArray[np.bool_]]:
    """Unit normals of (n, k, 3) polygons and which polygons are non-degenerate."""
    if positions.shape[1] == 4:  # a quad: cross product of its diagonals (twice its area vector)
        n = np.cross(positions[:, 2] - positions[:, 0], positions[:, 3] - positions[:, 1])
    else:
        n = np.cross(positions[:, 1] - positions[:, 0], positions[:, 2] - positions[:, 0])
    # written-out sums, not einsum: the same bits on every CPU (the normals feed the motion)
    length = np.sqrt(n[:, 0] * n[:, 0] + n[:, 1] * n[:, 1] + n[:, 2] * n[:, 2])
    edges = np.roll(positions, -1, axis=1) - positions
    e2 = (
        edges[..., 0] * edges[..., 0]
        + edges[..., 1] * edges[..., 1]
        + edges[..., 2] * edges[..., 2]
    )
    scale = e2.max(axis=1) if len(positions) else np.zeros(0)
    ok = length > DEGENERATE_RELATIVE_AREA * scale
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = n / np.where(ok, length, 1.0)[:, None]
    return unit, ok
