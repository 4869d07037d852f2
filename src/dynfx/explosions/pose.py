"""Fragment poses: a centre and a unit quaternion per fragment, and the vertices they give.

Every operation here is IEEE-754 addition, multiplication, division or square root on float64,
element by element -- operations whose results are exactly the same on every CPU -- so that every host
of an exercise computes the same fragment vertices bit for bit. No reductions (their summation order
may vary), no vectorised transcendental functions (numpy's SIMD ``sin``/``cos`` differ in the last bits
between CPUs).

Quaternions are ``(w, x, y, z)``, shape ``(n, 4)``.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from dynfx.explosions.form import ExplodableForm

F64 = NDArray[np.float64]


class Pose(Protocol):
    """Anything that places fragments: both motion models' states are poses."""

    @property
    def centres(self) -> F64:
        """(n, 3) fragment centres."""
        ...

    @property
    def orientations(self) -> F64:
        """(n, 4) unit quaternions (w, x, y, z), rotation from the model's rest pose."""
        ...


def identity(n: int) -> F64:
    q = np.zeros((n, 4))
    q[:, 0] = 1.0
    return q


def dot3(a: F64, b: F64) -> F64:
    """Row-wise dot product of (n, 3) arrays, in a fixed order."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def cross3(a: F64, b: F64) -> F64:
    """Row-wise cross product of (n, 3) arrays."""
    return np.stack(
        [
            a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1],
            a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
            a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0],
        ],
        axis=1,
    )


def normalise3(v: F64, fallback: F64 | None = None) -> F64:
    """Unit rows of (n, 3) ``v``; rows of zero length become ``fallback`` rows (or stay zero)."""
    length = np.sqrt(dot3(v, v))
    zero = length == 0.0
    out = v / np.where(zero, 1.0, length)[:, None]
    if fallback is not None and zero.any():
        out[zero] = fallback[zero]
    return out


def qmul(a: F64, b: F64) -> F64:
    """Hamilton product ``a * b`` of (n, 4) quaternions (``b`` is applied first)."""
    aw, ax, ay, az = np.ascontiguousarray(a.T)  # contiguous rows: 4x faster than column views
    bw, bx, by, bz = np.ascontiguousarray(b.T)
    out = np.empty((4, len(a)))
    out[0] = aw * bw - ax * bx - ay * by - az * bz
    out[1] = aw * bx + ax * bw + ay * bz - az * by
    out[2] = aw * by - ax * bz + ay * bw + az * bx
    out[3] = aw * bz + ax * by - ay * bx + az * bw
    return out.T


def qnormalise(q: F64) -> F64:
    w, x, y, z = np.ascontiguousarray(q.T)
    length = np.sqrt(w * w + x * x + y * y + z * z)
    result: F64 = q / length[:, None]
    return result


def rotate(q: F64, v: F64) -> F64:
    """Rotate vectors ``v`` by unit quaternions ``q``.

    ``q`` is (n, 4); ``v`` is (n, 3) or (n, k, 3) (each fragment's k corners rotate together).
    """
    w = q[:, 0]
    u = q[:, 1:]
    if v.ndim == 3:
        w3 = w[:, None, None]
        u3 = np.broadcast_to(u[:, None, :], v.shape)
    else:
        w3 = w[:, None]
        u3 = u
    # v' = v + 2w (u x v) + 2 u x (u x v)
    t = 2.0 * _cross_any(u3, v)
    return v + w3 * t + _cross_any(u3, t)


def _cross_any(a: F64, b: F64) -> F64:
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def small_rotation(half_angle_vectors: F64) -> F64:
    """Unit quaternions for rotations given as ``axis * angle / 2`` (n, 3), for small angles.

    ``cos`` and ``sin(x)/x`` come from their Taylor series to the x^8 term (an error below 1e-12 for
    half angles up to 0.2 rad), so this needs only multiplication and addition.
    """
    h = half_angle_vectors
    x2 = dot3(h, h)
    c = 1.0 + x2 * (-1.0 / 2 + x2 * (1.0 / 24 + x2 * (-1.0 / 720 + x2 * (1.0 / 40320))))
    s = 1.0 + x2 * (-1.0 / 6 + x2 * (1.0 / 120 + x2 * (-1.0 / 5040 + x2 * (1.0 / 362880))))
    return qnormalise(np.concatenate([c[:, None], h * s[:, None]], axis=1))


def align(a: F64, b: F64) -> F64:
    """Quaternions of the shortest rotations taking unit vectors ``a`` onto unit vectors ``b``.

    Opposite vectors turn half a turn about an axis perpendicular to ``a``.
    """
    c = dot3(a, b)
    axis = cross3(a, b)
    q = np.concatenate([(1.0 + c)[:, None], axis], axis=1)
    opposite = (1.0 + c) < 1e-12
    if opposite.any():
        q[opposite] = np.concatenate(
            [np.zeros((int(opposite.sum()), 1)), perpendicular(a[opposite])], axis=1
        )
    return qnormalise(q)


def perpendicular(v: F64) -> F64:
    """A unit vector perpendicular to each row of ``v``: ``v`` crossed with the world axis least
    aligned with it (ties go to x, then y)."""
    a = np.abs(v)
    pick = np.where(
        (a[:, 0] <= a[:, 1]) & (a[:, 0] <= a[:, 2]), 0, np.where(a[:, 1] <= a[:, 2], 1, 2)
    )
    e = np.zeros_like(v)
    e[np.arange(len(v)), pick] = 1.0
    return normalise3(cross3(v, e))


def matrices(q: F64) -> F64:
    """(n, 3, 3) rotation matrices of unit quaternions (n, 4)."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    m = np.empty((len(q), 3, 3))
    m[:, 0, 0] = 1.0 - 2.0 * (y * y + z * z)
    m[:, 0, 1] = 2.0 * (x * y - z * w)
    m[:, 0, 2] = 2.0 * (x * z + y * w)
    m[:, 1, 0] = 2.0 * (x * y + z * w)
    m[:, 1, 1] = 1.0 - 2.0 * (x * x + z * z)
    m[:, 1, 2] = 2.0 * (y * z - x * w)
    m[:, 2, 0] = 2.0 * (x * z - y * w)
    m[:, 2, 1] = 2.0 * (y * z + x * w)
    m[:, 2, 2] = 1.0 - 2.0 * (x * x + y * y)
    return m


def place(centres: F64, q: F64, local: F64) -> F64:
    """Corners (n, k, 3): ``local`` (3, n, k) corner offsets turned by ``q`` and moved to
    ``centres`` (each product written out, summed in a fixed order)."""
    w, x, y, z = np.ascontiguousarray(q.T)
    cx, cy, cz = np.ascontiguousarray(centres.T)
    lx, ly, lz = local
    rows = (
        (1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w), cx),
        (2.0 * (x * y + z * w), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w), cy),
        (2.0 * (x * z - y * w), 2.0 * (y * z + x * w), 1.0 - 2.0 * (x * x + y * y), cz),
    )
    out = np.empty((lx.shape[0], lx.shape[1], 3))
    for r, (m0, m1, m2, c) in enumerate(rows):
        out[..., r] = m0[:, None] * lx + m1[:, None] * ly + m2[:, None] * lz + c[:, None]
    return out


def fragment_vertices(form: ExplodableForm, pose: Pose) -> list[F64]:
    """Each polygon set's corners (n_j, k_j, 3) placed by ``pose``.

    A fragment's corners are its rest corners relative to its rest centre, rotated by its
    orientation and moved to its centre.
    """
    out: list[F64] = []
    offsets = form.offsets
    for j, s in enumerate(form.sets):
        sl = slice(int(offsets[j]), int(offsets[j + 1]))
        out.append(place(pose.centres[sl], pose.orientations[sl], s.local_corners))
    return out


def fragment_normals(form: ExplodableForm, pose: Pose) -> list[F64]:
    """Each polygon set's normals (n_j, 3) turned by ``pose``."""
    offsets = form.offsets
    return [
        rotate(pose.orientations[int(offsets[j]) : int(offsets[j + 1])], s.normals)
        for j, s in enumerate(form.sets)
    ]


def all_vertices(form: ExplodableForm, pose: Pose) -> F64:
    """(total corners, 3) every fragment's corners, set by set (``--dump-fragments`` writes this)."""
    parts = [v.reshape(-1, 3) for v in fragment_vertices(form, pose)]
    return np.concatenate(parts) if parts else np.zeros((0, 3))
