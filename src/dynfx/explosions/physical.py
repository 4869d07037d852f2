"""The physical explosion motion (the default): the same fragments on every host.

What the thesis's conclusion asked for, with every constant in :class:`PhysicalParams`:

- **Blast impulse** falls off with distance by Hopkinson-Cranz scaling: the specific impulse (Pa s) at
  range ``R`` from a charge of ``W`` kg TNT is ``i = C * W^(2/3) / R`` (the far-field form of the
  Kingery-Bulmash curves, scaled impulse ``i / W^(1/3)`` inversely proportional to scaled distance
  ``Z = R / W^(1/3)``), with ``R`` taken no smaller than ``Z_min * W^(1/3)`` near the charge;
  a polygon facing the blast takes all of it, one edge-on a floor fraction.
- **Bonding**: a polygon breaks free only when its impulse exceeds ``bond_impulse`` (Pa s); what
  is left over sets it moving: ``dv = (i - bond) / sigma``, ``sigma`` the areal density (kg/m^2:
  thickness times density), so fragment mass is area times ``sigma``.
- **Flight**: gravity and quadratic air drag, ``a = g - (rho Cd / (2 sigma)) |v| v`` (a tumbling
  plate's mean drag), semi-implicit (Cromer) Euler at a fixed internal step; tumbling at a constant
  spin drawn at detonation.
- **Ground**: fragments bounce (restitution, friction), and below ``rest_speed`` lie down flat on
  the ground and stay; after ``lifetime`` seconds every fragment is at rest and the debris can be
  handed over as a destructible entity (rubble). The ground is a plane ``ground_z``, or a
  :class:`Terrain`: a :class:`~dynfx.terrain.heightfield.HeightField` (craters included, read as
  it is at each step) under the explosion's *level frame* -- its origin a point of the terrain, its
  axes east/north/up turned by a heading, so a target's model coordinates when it stands level.
  On terrain a fragment bounces about the ground's normal (the normal share of its velocity
  reflected with ``restitution``, the tangential share losing ``ground_friction``) and lies down
  flat on the slope; where the ground is level this is exactly the plane's arithmetic.

Determinism: the step is fixed (``step_hz``), so any frame rate sees the same states at the same
simulation time; random choices come from SplitMix64 seeded from the detonation's DIS event ID; the
per-step arithmetic is element-wise IEEE-754 (+, -, *, /, sqrt) -- angles use ``math`` on scalars
or Taylor series (see :mod:`dynfx.explosions.pose`) -- so every host gets the same bits.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from dataclasses import field as _field

import numpy as np
from numpy.typing import NDArray

from dynfx.explosions.form import ExplodableForm
from dynfx.explosions.geometry import corner_mean
from dynfx.explosions.pose import (
    align,
    all_vertices,
    dot3,
    identity,
    normalise3,
    perpendicular,
    qmul,
    qnormalise,
    rotate,
    small_rotation,
)
from dynfx.terrain.heightfield import HeightField

F64 = NDArray[np.float64]
B = NDArray[np.bool_]
Index = NDArray[np.intp]

_MASK64 = (1 << 64) - 1


@dataclass(frozen=True)
class EventId:
    """A DIS event identifier: (site, application, event number)."""

    site: int
    application: int
    event_number: int

    def seed(self) -> int:
        """A 64-bit seed: the three 16-bit fields packed and mixed (SplitMix64)."""
        packed = (
            ((self.site & 0xFFFF) << 32)
            | ((self.application & 0xFFFF) << 16)
            | (self.event_number & 0xFFFF)
        )
        return _splitmix_scalar(packed)


def _splitmix_scalar(x: int) -> int:
    z = (x + 0x9E3779B97F4A7C15) & _MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return z ^ (z >> 31)


def uniforms(seed: int, n: int, k: int) -> F64:
    """(n, k) uniform numbers in [0, 1): SplitMix64 of ``seed`` and each (row, column) counter.

    The same seed gives the same numbers on every machine and numpy version (no library RNG).
    """
    counter = np.arange(n * k, dtype=np.uint64)
    with np.errstate(over="ignore"):
        z = counter * np.uint64(0x9E3779B97F4A7C15) + np.uint64(seed & _MASK64)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        z = z ^ (z >> np.uint64(31))
    return ((z >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)).reshape(n, k)


@dataclass(frozen=True)
class PhysicalParams:
    """Constants of the physical motion model (SI units)."""

    step_hz: int = 120  # fixed internal step
    charge_kg: float = 5.0  # W, TNT equivalent
    impulse_coefficient: float = 250.0  # C in i = C W^(2/3) / R, Pa s m / kg^(2/3)
    min_scaled_distance: float = 0.5  # Z_min, m / kg^(1/3)
    incidence_floor: float = 0.3  # share of the impulse an edge-on polygon takes
    areal_density: float = 20.0  # sigma, kg/m^2 (about 2.5 mm of steel)
    bond_impulse: float = 30.0  # Pa s a polygon must take to break free
    direction_jitter: float = 0.35  # random share added to the radial direction
    spin_coefficient: float = 0.5  # spin ~ coefficient * dv / fragment radius
    max_spin: float = 40.0  # rad/s (keeps the per-step rotation small)
    air_density: float = 1.225  # kg/m^3
    drag_coefficient: float = 1.0  # tumbling plate, projected area included
    gravity: float = 9.80665  # m/s^2
    restitution: float = 0.3  # vertical speed kept on a bounce
    ground_friction: float = 0.5  # horizontal speed lost on each ground contact
    rest_speed: float = 0.6  # m/s: slower than this on the ground, a fragment lies down
    rest_height: float = 0.01  # m a resting fragment lies above the ground (no z-fighting)
    lifetime: float = 20.0  # s after which every fragment is rubble

    def __post_init__(self) -> None:
        if self.step_hz < 1:
            raise ValueError(f"step_hz must be at least 1, got {self.step_hz}")
        if self.charge_kg <= 0 or self.areal_density <= 0:
            raise ValueError("charge_kg and areal_density must be positive")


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

    def take(self, sel: Index) -> TerrainView:
        """The view of the fragments ``sel`` (indices into the arrays; scalars stay)."""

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


@dataclass(frozen=True)
class Terrain:
    """The ground under one explosion: ``field`` (terrain ENU metres), and the explosion's level
    frame on it: ``origin`` (terrain ENU metres) and ``heading_deg`` (Panda3D's: +y turned
    towards -x), as a target's position and heading. The field is read as it is at each step."""

    field: HeightField
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    heading_deg: float = 0.0
    _view: TerrainView = _field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        h = math.radians(self.heading_deg)
        ox, oy, oz = (float(v) for v in self.origin)
        view = TerrainView(self.field, ox, oy, oz, math.cos(h), math.sin(h))
        object.__setattr__(self, "_view", view)

    def view(self) -> TerrainView:
        return self._view


def tilt_quaternion(pitch_deg: float, roll_deg: float) -> F64:
    """(4,) the rotation of Panda3D's pitch (about +x) after its roll (about +y): a model tilted
    in its level frame, as ``setHpr(heading, pitch, roll)`` places it (the heading is the frame's).
    """
    p, r = math.radians(pitch_deg) / 2.0, math.radians(roll_deg) / 2.0
    qp = np.array([[math.cos(p), math.sin(p), 0.0, 0.0]])
    qr = np.array([[math.cos(r), 0.0, math.sin(r), 0.0]])
    out: F64 = qmul(qp, qr)[0]
    return out


@dataclass(frozen=True)
class FragmentState:
    """One explosion's fragments in physical mode (structure of arrays, never changed in place).

    Attributes
    ----------
    start_step : global step index of the detonation (``ceil(t0 * step_hz)``)
    step : steps taken since the detonation
    step_hz : the internal step rate the state was made with
    ground_z : height of the ground plane (with ``terrain``: the terrain's under the frame origin)
    centres, velocities, spins : (n, 3); spins in rad/s
    orientations : (n, 4) unit quaternions from the rest pose
    normals : (n, 3) rest normals
    free : (n,) polygons that broke free
    resting : (n,) polygons that no longer move (never-freed polygons rest from the start)
    terrain : the ground, when it is a height field rather than the plane ``ground_z``
    """

    start_step: int
    step: int
    step_hz: int
    ground_z: float
    centres: F64
    velocities: F64
    spins: F64
    orientations: F64
    normals: F64
    free: B
    resting: B
    spin_steps: F64
    terrain: Terrain | None = None

    @property
    def ground(self) -> TerrainView | float:
        """What :func:`flight_step` takes as the ground of these fragments."""
        return self.ground_z if self.terrain is None else self.terrain.view()

    @property
    def time(self) -> float:
        """Seconds since the detonation."""
        return self.step / self.step_hz

    @property
    def settled(self) -> bool:
        """Every fragment is at rest."""
        return bool(self.resting.all())

    @property
    def num_moving(self) -> int:
        return int((~self.resting).sum())


def cube_root(x: float) -> float:
    """x^(1/3) by Newton's iteration on IEEE arithmetic (libm's pow may differ between hosts)."""
    y = max(x, 1.0)
    for _ in range(200):
        nxt = (2.0 * y + x / (y * y)) / 3.0
        if nxt >= y:  # from above, the iteration decreases until it settles
            break
        y = nxt
    return y


def step_index(t: float, step_hz: int) -> int:
    """The last whole internal step at or before simulation time ``t`` (tolerant of the rounding
    that summing frame times leaves)."""
    return math.floor(t * step_hz + 1e-6)


def detonate(
    form: ExplodableForm,
    impact: F64 | tuple[float, float, float],
    event: EventId,
    params: PhysicalParams | None = None,
    ground_z: float | None = None,
    time: float = 0.0,
    *,
    terrain: Terrain | HeightField | None = None,
    tilt_deg: tuple[float, float] = (0.0, 0.0),
) -> FragmentState:
    """The fragments' state at the detonation at simulation time ``time``.

    ``ground_z`` defaults to the model's lowest point (a model standing on the ground).
    ``terrain`` makes the ground a height field instead (a bare field: the frame is the
    field's own); ``impact`` and the fragments are then in the terrain's level frame.
    ``tilt_deg`` (pitch, roll; Panda3D's) tilts the model in that frame, as a vehicle on a slope:
    its fragments start turned by :func:`tilt_quaternion`.
    """
    p = params or PhysicalParams()
    impact = np.asarray(impact, dtype=np.float64).reshape(1, 3)
    rest_normals = form.normals()
    centres = form.centroids()
    normals = rest_normals
    n = len(centres)
    orientations = identity(n)
    if tilt_deg != (0.0, 0.0):
        qt = np.broadcast_to(tilt_quaternion(*tilt_deg), (n, 4))
        centres, normals = rotate(qt, centres), rotate(qt, rest_normals)
        orientations = np.array(qt)
    if isinstance(terrain, HeightField):
        terrain = Terrain(terrain)
    if ground_z is None:
        if terrain is not None:
            ground_z = float(terrain.view().height(np.zeros(1), np.zeros(1))[0])
        else:
            ground_z = float(_lowest(form, centres, orientations)) if n else 0.0
    offset = centres - impact
    r = np.sqrt(dot3(offset, offset))
    w13 = cube_root(p.charge_kg)
    r_eff = np.maximum(r, p.min_scaled_distance * w13)
    radial = normalise3(offset, fallback=normals)
    incidence = np.abs(dot3(radial, normals))
    impulse = p.impulse_coefficient * (w13 * w13) / r_eff
    impulse = impulse * (p.incidence_floor + (1.0 - p.incidence_floor) * incidence)
    free = impulse > p.bond_impulse
    speed = np.where(free, (impulse - p.bond_impulse) / p.areal_density, 0.0)

    u = uniforms(event.seed(), n, 7)
    jitter = (2.0 * u[:, 0:3] - 1.0) * p.direction_jitter
    direction = normalise3(radial + jitter, fallback=radial)
    velocities = direction * speed[:, None]

    radius = _radii(form)
    axis = normalise3(2.0 * u[:, 3:6] - 1.0, fallback=perpendicular(normals))
    spin = np.minimum(p.spin_coefficient * speed / radius * (0.5 + u[:, 6]), p.max_spin)
    spins = axis * spin[:, None]
    start = math.ceil(time * p.step_hz - 1e-6)
    return FragmentState(
        start_step=start,
        step=0,
        step_hz=p.step_hz,
        ground_z=float(ground_z),
        centres=centres,
        velocities=velocities,
        spins=spins,
        orientations=orientations,
        normals=rest_normals,
        free=free,
        resting=~free,
        spin_steps=small_rotation(spins * (0.5 / p.step_hz)),
        terrain=terrain,
    )


@dataclass(frozen=True)
class _At:
    centres: F64
    orientations: F64


def _lowest(form: ExplodableForm, centres: F64, orientations: F64) -> float:
    """The lowest corner of the model in its pose (its bounds' when at rest)."""
    if not orientations[:, 1:].any():
        return float(form.bounds()[0][2])
    return float(all_vertices(form, _At(centres, orientations))[:, 2].min())


def _radii(form: ExplodableForm) -> F64:
    parts = []
    for s in form.sets:
        local = s.positions - corner_mean(s.positions)[:, None, :]
        d2 = (
            local[..., 0] * local[..., 0]
            + local[..., 1] * local[..., 1]
            + local[..., 2] * local[..., 2]
        )
        parts.append(np.sqrt(d2.max(axis=1)))
    r = np.concatenate(parts) if parts else np.zeros(0)
    return np.maximum(r, 1e-3)


def flight_step(
    p: PhysicalParams,
    x: F64,
    v: F64,
    spins: F64,
    spin_steps: F64,
    q: F64,
    normals: F64,
    ground: F64 | float | TerrainView,
    expired: B | bool,
) -> tuple[F64, F64, F64, F64, F64, B]:
    """One internal step ``1 / step_hz`` of fragments in flight: drag, gravity, tumbling, ground
    contact and coming to rest.

    The kernel of :func:`step` and of :class:`dynfx.explosions.batch.ExplosionBatch`; callers pass
    the arrays of the moving fragments only, gathered from one explosion or from many.

    Parameters
    ----------
    p : the motion constants
    x, v : (m, 3) centres and velocities
    spins : (m, 3) spins in rad/s
    spin_steps : (m, 4) the per-step rotation quaternions belonging to ``spins``
    q : (m, 4) orientations from the rest pose
    normals : (m, 3) rest normals (to lie a fragment flat when it stops)
    ground : the ground height, one for all or (m,) per fragment; or a :class:`TerrainView`
        of the fragments: the height under each where it is after the step, and the normal
        it bounces about and lies down on
    expired : whether the lifetime ends with this step, one for all or (m,) per fragment; an
        expired fragment lies down on the ground below where it is

    Returns
    -------
    The new centres, velocities, spins, spin steps and orientations, and ``stop`` (m,): which
    fragments came to rest in this step. The arguments are left unchanged (what is written in
    place is a fresh array), so state arrays may be passed as they are. Element-wise IEEE-754
    arithmetic only, so each fragment gets the same bits whichever fragments it is stepped with.
    """
    h = 1.0 / p.step_hz
    drag = p.air_density * p.drag_coefficient / (2.0 * p.areal_density)
    speed = np.sqrt(dot3(v, v))
    v = v - (drag * h) * speed[:, None] * v
    v[:, 2] -= p.gravity * h
    x = x + v * h
    q = qmul(spin_steps, q)
    terrain = ground if isinstance(ground, TerrainView) else None
    if terrain is None:
        ground_arr = np.broadcast_to(np.asarray(ground, dtype=np.float64), (len(x),))
    else:
        ground_arr = terrain.height(x[:, 0], x[:, 1])
    on_ground = x[:, 2] < ground_arr
    stop = np.zeros(len(x), dtype=bool)
    up = None if terrain is None else np.empty((len(x), 3))  # ground normals where needed
    if on_ground.any():
        g = on_ground
        x[g, 2] = ground_arr[g]
        if terrain is None:
            vz = v[g, 2]
            v[g, 2] = np.where(vz < 0.0, -p.restitution * vz, vz)
            v[g, 0:2] *= 1.0 - p.ground_friction
        else:
            assert up is not None
            gi = np.flatnonzero(g)
            up[gi] = terrain.take(gi).normal(x[gi, 0], x[gi, 1])
            v[gi] = _bounce(p, v[gi], up[gi])
        spins = spins.copy()
        spins[g] *= 0.5
        spin_steps = spin_steps.copy()
        spin_steps[g] = small_rotation(spins[g] * (0.5 * h))
        vg = v[g]
        stop[g] = np.sqrt(dot3(vg, vg)) < p.rest_speed
    stop |= np.broadcast_to(np.asarray(expired), (len(x),))  # the end: all is rubble
    if stop.any():
        if terrain is None:
            q[stop] = _lie_flat(q[stop], normals[stop])
        else:
            assert up is not None
            ni = np.flatnonzero(stop & ~on_ground)  # expired in the air: the ground below
            if ni.size:
                up[ni] = terrain.take(ni).normal(x[ni, 0], x[ni, 1])
            si = np.flatnonzero(stop)
            q[si] = _lie_flat(q[si], normals[si], up[si])
        x[stop, 2] = ground_arr[stop] + p.rest_height
        v[stop] = 0.0
        spins = spins.copy()
        spins[stop] = 0.0
        spin_steps = spin_steps.copy()
        spin_steps[stop] = identity(int(stop.sum()))
    return x, v, spins, spin_steps, qnormalise(q), stop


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


def step(params: PhysicalParams, state: FragmentState) -> FragmentState:
    """Advance by one internal step ``1 / step_hz`` (pure: returns a new state)."""
    p = params
    idx = np.flatnonzero(~state.resting)
    if idx.size == 0:
        return replace(state, step=state.step + 1)
    expired = state.step + 1 >= p.lifetime * p.step_hz
    ground = state.ground
    if idx.size == len(state.resting):  # all in flight: no gathering and scattering
        x, v, w, dq, q, stop = flight_step(
            p,
            state.centres,
            state.velocities,
            state.spins,
            state.spin_steps,
            state.orientations,
            state.normals,
            ground,
            expired,
        )
        return replace(
            state,
            step=state.step + 1,
            centres=x,
            velocities=v,
            spins=w,
            spin_steps=dq,
            orientations=q,
            resting=stop,
        )
    x, v, w, dq, q, stop = flight_step(
        p,
        state.centres[idx],
        state.velocities[idx],
        state.spins[idx],
        state.spin_steps[idx],
        state.orientations[idx],
        state.normals[idx],
        ground,
        expired,
    )
    centres, velocities = state.centres.copy(), state.velocities.copy()
    spins, spin_steps = state.spins.copy(), state.spin_steps.copy()
    orientations, resting = state.orientations.copy(), state.resting.copy()
    centres[idx], velocities[idx], spins[idx], spin_steps[idx] = x, v, w, dq
    orientations[idx], resting[idx] = q, stop
    return replace(
        state,
        step=state.step + 1,
        centres=centres,
        velocities=velocities,
        spins=spins,
        spin_steps=spin_steps,
        orientations=orientations,
        resting=resting,
    )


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


def advance_to(params: PhysicalParams, state: FragmentState, t: float) -> FragmentState:
    """Take every internal step due by simulation time ``t`` (none when ``t`` is not later)."""
    target = step_index(t, params.step_hz) - state.start_step
    while state.step < target:
        state = step(params, state)
    return state


def advance(params: PhysicalParams, state: FragmentState, steps: int) -> FragmentState:
    for _ in range(max(0, steps)):
        state = step(params, state)
    return state


def rubble(state: FragmentState) -> tuple[F64, float]:
    """Where the debris lies for a hand-over as a destructible entity: the mean position of the
    freed fragments and the radius of the circle (about that point, horizontally) holding them."""
    pts = state.centres[state.free] if state.free.any() else state.centres
    if len(pts) == 0:
        return np.zeros(3), 0.0
    centre = pts.sum(axis=0) / len(pts)
    d = pts[:, :2] - centre[:2]
    return centre, float(np.sqrt((d * d).sum(axis=1)).max())


__all__ = [
    "EventId",
    "FragmentState",
    "PhysicalParams",
    "Terrain",
    "TerrainView",
    "advance",
    "advance_to",
    "detonate",
    "flight_step",
    "rubble",
    "step",
    "step_index",
    "tilt_quaternion",
    "uniforms",
]
