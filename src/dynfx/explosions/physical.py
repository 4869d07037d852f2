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

The step's kernel is :mod:`dynfx.explosions.flight`: :func:`advance_to` copies a state's arrays
once and steps them in place (the state given stays as it was; while every fragment flies, no
array of their size is allocated per step), and :func:`step` is one such step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from dataclasses import field as _field

import numpy as np
from numpy.typing import NDArray

from dynfx.explosions.flight import (
    FlightWork,
    TerrainView,
    contiguous,
    flight_step,
    step_fragments,
)
from dynfx.explosions.form import ExplodableForm
from dynfx.explosions.geometry import corner_mean
from dynfx.explosions.pose import (
    all_vertices,
    dot3,
    identity,
    normalise3,
    perpendicular,
    qmul,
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
    out: F64 = ((z >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)).reshape(n, k)
    return out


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


class _Flight:
    """One explosion's arrays being stepped: copies of a state's, written in place step after
    step (the state they came from stays as it was)."""

    def __init__(self, state: FragmentState) -> None:
        self.state = state
        self.step = state.step
        # each column contiguous (Fortran order): the step works column by column
        self.centres = np.array(state.centres, order="F")
        self.velocities = np.array(state.velocities, order="F")
        self.spins = np.array(state.spins, order="F")
        self.spin_steps = np.array(state.spin_steps, order="F")
        self.orientations = np.array(state.orientations, order="F")
        self.normals = state.normals
        self.resting = np.array(state.resting)
        self.work = FlightWork()

    def run(self, p: PhysicalParams, target: int) -> FragmentState:
        """Step to ``target`` steps since the detonation; the state there."""
        n, ground = len(self.resting), self.state.ground
        while self.step < target:
            sel: slice | NDArray[np.intp] = slice(0, n)  # all in flight: nothing to gather
            if self.resting.any():
                sel = contiguous(np.flatnonzero(~self.resting))
            if not isinstance(sel, slice) and sel.size == 0:  # settled: nothing moves any more
                self.step = target
                break
            expired = self.step + 1 >= p.lifetime * p.step_hz
            step_fragments(p, self, sel, ground, expired, self.work)
            self.step += 1
        return replace(
            self.state,
            step=self.step,
            centres=self.centres,
            velocities=self.velocities,
            spins=self.spins,
            spin_steps=self.spin_steps,
            orientations=self.orientations,
            resting=self.resting,
        )


def _run(params: PhysicalParams, state: FragmentState, target: int) -> FragmentState:
    """``state`` stepped to ``target`` steps since its detonation (a settled one shares its
    arrays: nothing in them changes)."""
    if state.step >= target:
        return state
    if state.settled:
        return replace(state, step=target)
    return _Flight(state).run(params, target)


def step(params: PhysicalParams, state: FragmentState) -> FragmentState:
    """Advance by one internal step ``1 / step_hz`` (pure: returns a new state)."""
    return _run(params, state, state.step + 1)


def advance_to(params: PhysicalParams, state: FragmentState, t: float) -> FragmentState:
    """Take every internal step due by simulation time ``t`` (none when ``t`` is not later);
    the arrays are copied once and stepped in place (``state`` stays as it is)."""
    return _run(params, state, step_index(t, params.step_hz) - state.start_step)


def advance(params: PhysicalParams, state: FragmentState, steps: int) -> FragmentState:
    """Take ``steps`` internal steps (copied once, stepped in place)."""
    return _run(params, state, state.step + max(0, steps))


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
