"""The physical motion's kernel: one internal step of fragments in flight, written in place.

:func:`flight_step_in_place` moves fragments' centres, velocities, spins and orientations where
they lie, with its temporaries in a reusable :class:`FlightWork`, so that stepping an explosion
(or a batch of them) allocates no array of the fragments' size per step while they all fly.
:func:`flight_step` is the same arithmetic on copies. :func:`step_fragments` steps a selection of
any holder of those arrays (a slice in place, or indices gathered into the work arrays and
scattered back).

Every result is the same IEEE-754 operations, in the same order, as the arithmetic written with
fresh arrays (``v - (drag h) |v| v``, ``x + v h``, the Hamilton product, the normalisation), so the
bits do not depend on whether a step ran in place, gathered, or alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from dynfx.explosions.pose import align, dot3, identity, qmul, rotate, small_rotation
from dynfx.terrain.heightfield import HeightField

if TYPE_CHECKING:  # pragma: no cover
    from dynfx.explosions.physical import PhysicalParams

F64 = NDArray[np.float64]
B = NDArray[np.bool_]
Index = NDArray[np.intp]

#: fragments stepped at a time: their arrays and temporaries (some 180 bytes each) stay in cache
CHUNK = 32768


@dataclass(frozen=True)
class TerrainView:
    """A height field seen from level frames, one for all fragments or one per fragment:
    origins ``(ox, oy, oz)`` (terrain ENU metres) and headings as ``c = cos``, ``s = sin``
    (scalars, or (m,) arrays aligned with the fragments). A frame point ``(x, y)`` is the
    terrain point ``(ox + c x - s y, oy + s x + c y)``.

    What :func:`flight_step` takes as its ``ground``; element-wise IEEE-754 arithmetic and the
    field's bilinear heights, so a fragment gets the same bits whichever others share the view.
    """

    field: HeightField
    ox: F64 | float
    oy: F64 | float
    oz: F64 | float
    c: F64 | float
    s: F64 | float

    def take(self, sel: Index | slice) -> TerrainView:
        """The view of the fragments ``sel`` (indices or a slice of the arrays; scalars stay)."""

        def pick(a: F64 | float) -> F64 | float:
            return a[sel] if isinstance(a, np.ndarray) else a

        return TerrainView(
            self.field, pick(self.ox), pick(self.oy), pick(self.oz), pick(self.c), pick(self.s)
        )

    def _world(self, x: F64, y: F64) -> tuple[F64, F64]:
        return self.ox + self.c * x - self.s * y, self.oy + self.s * x + self.c * y

    def height(self, x: F64, y: F64) -> F64:
        """The ground's height (frame metres) under frame points ``x, y``."""
        wx, wy = self._world(x, y)
        out: F64 = self.field.height(wx, wy) - self.oz
        return out

    def normal(self, x: F64, y: F64) -> F64:
        """(m, 3) unit ground normals (frame axes) under frame points ``x, y``: central
        differences of the heights, as :meth:`HeightField.normal`; level ground gives
        ``(+-0, +-0, 1)`` exactly."""
        wx, wy = self._world(x, y)
        f = self.field
        e = 0.5 * min(f.fine, f.cell)
        k = len(wx)
        z = f.height(  # the four neighbours in one call
            np.concatenate([wx + e, wx - e, wx, wx]), np.concatenate([wy, wy, wy + e, wy - e])
        )
        gx = (z[:k] - z[k : 2 * k]) / (2.0 * e)
        gy = (z[2 * k : 3 * k] - z[3 * k :]) / (2.0 * e)
        length = np.sqrt(gx * gx + gy * gy + 1.0)
        nx, ny = -gx / length, -gy / length
        n = np.empty((len(wx), 3))
        n[:, 0] = self.c * nx + self.s * ny
        n[:, 1] = self.c * ny - self.s * nx
        n[:, 2] = 1.0 / length
        return n


Ground = F64 | float | TerrainView


class FlightWork:
    """The temporaries of flight steps, kept between steps (they grow to the largest seen): two
    scalars per fragment and the new orientations before normalising (of one chunk), which
    fragments stop, and the gathered arrays of :func:`step_fragments`."""

    def __init__(self) -> None:
        self.size = -1
        self.stop = np.empty(0, dtype=bool)
        self._gathered = [np.empty((0, 3))]
        self.ready(0)

    def ready(self, m: int) -> FlightWork:
        """Make room for ``m`` fragments; returns itself."""
        if m > self.size:
            self.size = m
            self.a, self.b = np.empty(m), np.empty(m)
            self.q = np.empty((4, m))  # rows w, x, y, z: the product before normalising
        return self

    def gathered(self, m: int) -> list[F64]:
        """(m, 3) centres, velocities, spins, (m, 4) spin steps, orientations, (m, 3) normals:
        room for ``m`` gathered fragments (kept between steps; columns contiguous)."""
        if len(self._gathered[0]) < m:
            self._gathered = [np.empty((m, k), order="F") for k in (3, 3, 3, 4, 4, 3)]
        return [b[:m] for b in self._gathered]

    def stop_all(self, m: int) -> B:
        """(m,) which of ``m`` fragments stop in a step (kept between steps)."""
        if len(self.stop) < m:
            self.stop = np.empty(m, dtype=bool)
        return self.stop[:m]


def _qmul_into(out: F64, a: F64, b: F64, t: F64) -> None:
    """``out`` (4, m) rows w, x, y, z of the Hamilton product ``a * b`` of (m, 4) quaternions,
    each sum in :func:`dynfx.explosions.pose.qmul`'s order; ``t`` (m,) a temporary."""
    aw, ax, ay, az = a[:, 0], a[:, 1], a[:, 2], a[:, 3]
    bw, bx, by, bz = b[:, 0], b[:, 1], b[:, 2], b[:, 3]
    rows = (  # (first product, then (sign, product) in order)
        ((aw, bw), ((-1, ax, bx), (-1, ay, by), (-1, az, bz))),
        ((aw, bx), ((1, ax, bw), (1, ay, bz), (-1, az, by))),
        ((aw, by), ((-1, ax, bz), (1, ay, bw), (1, az, bx))),
        ((aw, bz), ((1, ax, by), (-1, ay, bx), (1, az, bw))),
    )
    for r, ((f, g), terms) in enumerate(rows):
        o = out[r]
        np.multiply(f, g, out=o)
        for sign, u, w in terms:
            np.multiply(u, w, out=t)
            (np.add if sign > 0 else np.subtract)(o, t, out=o)


def _normalise_into(q: F64, rows: F64, a: F64, t: F64) -> None:
    """``q`` (m, 4) the unit quaternions of ``rows`` (4, m), as :func:`~dynfx.explosions.pose.
    qnormalise` computes them; ``a``, ``t`` (m,) temporaries."""
    np.multiply(rows[0], rows[0], out=a)
    for r in (1, 2, 3):
        np.multiply(rows[r], rows[r], out=t)
        np.add(a, t, out=a)
    np.sqrt(a, out=a)
    for r in range(4):
        np.divide(rows[r], a, out=q[:, r])


def flight_step_in_place(
    p: PhysicalParams,
    x: F64,
    v: F64,
    spins: F64,
    spin_steps: F64,
    q: F64,
    normals: F64,
    ground: Ground,
    expired: B | bool,
    work: FlightWork | None = None,
) -> B:
    """One internal step ``1 / step_hz`` of fragments in flight, written into their arrays:
    drag, gravity, tumbling, ground contact and coming to rest.

    Parameters
    ----------
    p : the motion constants
    x, v : (m, 3) centres and velocities (changed in place)
    spins : (m, 3) spins in rad/s (changed in place where a fragment touches the ground)
    spin_steps : (m, 4) the per-step rotation quaternions belonging to ``spins`` (likewise)
    q : (m, 4) orientations from the rest pose (changed in place)
    normals : (m, 3) rest normals (to lie a fragment flat when it stops)
    ground : the ground height, one for all or (m,) per fragment; or a :class:`TerrainView`
        of the fragments: the height under each where it is after the step, and the normal
        it bounces about and lies down on
    expired : whether the lifetime ends with this step, one for all or (m,) per fragment; an
        expired fragment lies down on the ground below where it is
    work : the temporaries (a fresh set when not given)

    Returns
    -------
    ``stop`` (m,): which fragments came to rest in this step -- an array of ``work``, valid until
    its next step.
    """
    m = len(x)
    w = (work or FlightWork()).ready(min(m, CHUNK))
    stop = w.stop_all(m)
    ground_arr = ground if isinstance(ground, TerrainView) else np.broadcast_to(ground, (m,))
    gone = np.broadcast_to(np.asarray(expired), (m,))
    for lo in range(0, m, CHUNK):
        c = slice(lo, min(m, lo + CHUNK))
        g = ground_arr.take(c) if isinstance(ground_arr, TerrainView) else ground_arr[c]
        chunk = _Chunk(x[c], v[c], spins[c], spin_steps[c], q[c], normals[c])
        _flight_chunk(p, chunk, g, gone[c], w, stop[c])
    return stop


class _Chunk(NamedTuple):
    """Some fragments' arrays (views), as :func:`flight_step_in_place` takes them."""

    x: F64
    v: F64
    spins: F64
    spin_steps: F64
    q: F64
    normals: F64


def _flight_chunk(
    p: PhysicalParams, f: _Chunk, ground: Ground, expired: B, w: FlightWork, stop: B
) -> None:
    """:func:`flight_step_in_place` of a chunk small enough for its temporaries to stay in the
    CPU's cache (each of its few dozen numpy passes then reads the cache, not memory)."""
    x, v, q = f.x, f.v, f.q
    m = len(x)
    a, t, qn = w.a[:m], w.b[:m], w.q[:, :m]
    h = 1.0 / p.step_hz
    drag = p.air_density * p.drag_coefficient / (2.0 * p.areal_density)
    vx, vy, vz = v[:, 0], v[:, 1], v[:, 2]
    np.multiply(vx, vx, out=a)  # |v|, summed as dot3 sums
    np.multiply(vy, vy, out=t)
    np.add(a, t, out=a)
    np.multiply(vz, vz, out=t)
    np.add(a, t, out=a)
    np.sqrt(a, out=a)
    np.multiply(a, drag * h, out=a)
    for c in (vx, vy, vz):  # v - ((drag h) |v|) v
        np.multiply(a, c, out=t)
        np.subtract(c, t, out=c)
    np.subtract(vz, p.gravity * h, out=vz)
    for r in range(3):  # x + v h
        np.multiply(v[:, r], h, out=t)
        np.add(x[:, r], t, out=x[:, r])
    _qmul_into(qn, f.spin_steps, q, t)
    _contact(p, f._replace(q=qn.T), ground, expired, stop)  # on the product, not yet unit
    _normalise_into(q, qn, a, t)


def _contact(p: PhysicalParams, f: _Chunk, ground: Ground, expired: B | bool, stop: B) -> None:
    """Ground contact and coming to rest after the free flight of a step: bounces, and the
    fragments that stop (written into ``stop``) laid flat on the ground."""
    x, v, spins, spin_steps, q, normals = f
    m = len(x)
    h = 1.0 / p.step_hz
    terrain = ground if isinstance(ground, TerrainView) else None
    if terrain is None:
        ground_arr = np.broadcast_to(np.asarray(ground, dtype=np.float64), (m,))
    else:
        ground_arr = terrain.height(x[:, 0], x[:, 1])
    on_ground = np.less(x[:, 2], ground_arr, out=stop)
    gi = np.flatnonzero(on_ground)  # indices, not masks: each fancy index is then one pass
    stop[:] = False
    up = None if terrain is None else np.empty((m, 3))  # ground normals where needed
    if gi.size:
        x[gi, 2] = ground_arr[gi]
        if terrain is None:
            vz = v[gi, 2]
            v[gi, 2] = np.where(vz < 0.0, -p.restitution * vz, vz)
            v[gi, 0:2] *= 1.0 - p.ground_friction
        else:
            assert up is not None
            up[gi] = terrain.take(gi).normal(x[gi, 0], x[gi, 1])
            v[gi] = _bounce(p, v[gi], up[gi])
        spins[gi] *= 0.5
        spin_steps[gi] = small_rotation(spins[gi] * (0.5 * h))
        vg = v[gi]
        stop[gi] = np.sqrt(dot3(vg, vg)) < p.rest_speed
    stop |= np.broadcast_to(np.asarray(expired), (m,))  # the end: all is rubble
    si = np.flatnonzero(stop)
    if si.size:
        if terrain is None:
            q[si] = _lie_flat(q[si], normals[si])
        else:
            assert up is not None
            ni = np.setdiff1d(si, gi, assume_unique=True)  # expired in the air: the ground below
            if ni.size:
                up[ni] = terrain.take(ni).normal(x[ni, 0], x[ni, 1])
            q[si] = _lie_flat(q[si], normals[si], up[si])
        x[si, 2] = ground_arr[si] + p.rest_height
        v[si] = 0.0
        spins[si] = 0.0
        spin_steps[si] = identity(si.size)


def flight_step(
    p: PhysicalParams,
    x: F64,
    v: F64,
    spins: F64,
    spin_steps: F64,
    q: F64,
    normals: F64,
    ground: Ground,
    expired: B | bool,
) -> tuple[F64, F64, F64, F64, F64, B]:
    """:func:`flight_step_in_place` on copies: the arguments are left unchanged.

    Returns the new centres, velocities, spins, spin steps and orientations, and ``stop`` (m,):
    which fragments came to rest in this step. Element-wise IEEE-754 arithmetic only, so each
    fragment gets the same bits whichever fragments it is stepped with.
    """
    x, v, spins, spin_steps, q = (np.array(a) for a in (x, v, spins, spin_steps, q))
    stop = flight_step_in_place(p, x, v, spins, spin_steps, q, normals, ground, expired)
    return x, v, spins, spin_steps, q, stop.copy()


class FlightArrays(Protocol):
    """What :func:`step_fragments` steps: fragments' state as (n, k) arrays it may write."""

    centres: F64
    velocities: F64
    spins: F64
    spin_steps: F64
    orientations: F64
    normals: F64
    resting: B


def step_fragments(
    p: PhysicalParams,
    arrays: FlightArrays,
    sel: slice | Index,
    ground: Ground,
    expired: B | bool,
    work: FlightWork,
) -> None:
    """One internal step of the fragments ``sel`` of ``arrays`` (a slice: in place; indices:
    gathered into ``work``, stepped, scattered back); their ``resting`` becomes whether they
    stopped. ``ground`` and ``expired`` are aligned with the selection."""
    names = ("centres", "velocities", "spins", "spin_steps", "orientations")
    if isinstance(sel, slice):
        x, v, w, dq, q = (getattr(arrays, n)[sel] for n in names)
        stop = flight_step_in_place(p, x, v, w, dq, q, arrays.normals[sel], ground, expired, work)
        arrays.resting[sel] = stop
        return
    m = len(sel)
    gathered = work.gathered(m)
    for name, buf in zip((*names, "normals"), gathered, strict=True):
        source = getattr(arrays, name)
        for c in range(buf.shape[1]):  # column by column: contiguous, numpy's fast path
            np.take(source[:, c], sel, out=buf[:, c], mode="clip")
    x, v, w, dq, q, normals = gathered
    stop = flight_step_in_place(p, x, v, w, dq, q, normals, ground, expired, work)
    for name, buf in zip(names, gathered[:5], strict=True):
        target = getattr(arrays, name)
        for c in range(buf.shape[1]):
            target[:, c][sel] = buf[:, c]
    arrays.resting[sel] = stop


def contiguous(idx: Index) -> slice | Index:
    """``idx`` (sorted, distinct) as a slice when it is one run of indices, else as it is."""
    if idx.size and int(idx[-1]) - int(idx[0]) + 1 == idx.size:
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx


def _level(n: F64) -> B:
    """Which normals are straight up: where the plane's arithmetic applies as it is."""
    out: B = (n[:, 0] == 0.0) & (n[:, 1] == 0.0)
    return out


def _bounce(p: PhysicalParams, v: F64, n: F64) -> F64:
    """Velocities ``v`` (k, 3) after a ground contact on ground of normals ``n``: the share
    along the normal reflected with ``restitution`` when it goes into the ground, the share
    along the ground losing ``ground_friction``; on level ground the plane's very bits."""
    keep = 1.0 - p.ground_friction
    vz = v[:, 2]
    plane = v * keep
    plane[:, 2] = np.where(vz < 0.0, -p.restitution * vz, vz)
    vn = dot3(v, n)
    out = (v - vn[:, None] * n) * keep
    out += np.where(vn < 0.0, -p.restitution * vn, vn)[:, None] * n
    result: F64 = np.where(_level(n)[:, None], plane, out)
    return result


def _lie_flat(q: F64, rest_normals: F64, up: F64 | None = None) -> F64:
    """Turn each fragment the shortest way so its face lies on the ground (normal to +z or -z;
    to the ground normals ``up``, or against them, where those are given and not level)."""
    n = rotate(q, rest_normals)
    target = np.zeros_like(n)
    target[:, 2] = np.where(n[:, 2] < 0.0, -1.0, 1.0)
    if up is not None:
        sloped = ~_level(up)
        if sloped.any():
            u = up[sloped]
            side = np.where(dot3(n[sloped], u) < 0.0, -1.0, 1.0)
            target[sloped] = u * side[:, None]
    return qmul(align(n, target), q)


__all__ = [
    "FlightArrays",
    "FlightWork",
    "Ground",
    "TerrainView",
    "contiguous",
    "flight_step",
    "flight_step_in_place",
    "step_fragments",
]
