"""The thesis's explosion motion (VI.B.2), reproduced with its constants.

Per call of the thesis's ``blowup()`` (one call per simulation frame, ``dt`` = that frame's time):

- first call only: each polygon's initial speed, Eq. 6.1,
  ``V_i = dt * (force / (1 + dist_i)) - mass * k``, along the unit vector from the impact point to
  the polygon's centre;
- every call: Cromer-Euler ballistic motion with linear air friction, as the text names it --
  ``F = -air_friction * V - mass * gravity * z``, ``a = F / mass``, ``V += a * dt``, ``x += V * dt``
  (Figure 23 prints ``V = a * dt``, which throws the velocity away every call; that is a misprint:
  the text keeps "the previous call's calculated velocities");
- every call: each polygon turns another 10 degrees about ``normalise(direction x normal)`` through
  its centre. The axis is fixed at the first call. When the direction is parallel to the normal the
  cross product vanishes; the fallback axis is the normal crossed with the world axis least aligned
  with it (:func:`dynfx.explosions.pose.perpendicular`);
- after 150 calls the motion stops.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from dynfx.explosions.form import ExplodableForm
from dynfx.explosions.pose import cross3, dot3, identity, normalise3, perpendicular

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class ThesisParams:
    """The thesis's constants (VI.B.2 and VI.C)."""

    force: float = 1000.0  # N, at the point of impact
    mass: float = 10.0  # kg, every polygon
    k: float = 0.001  # bonding term of Eq. 6.1
    gravity: float = 9.8  # m/s^2
    air_friction: float = 2.0  # N s/m, linear
    degrees_per_call: float = 10.0
    calls: int = 150


@dataclass(frozen=True)
class ThesisState:
    """One explosion in thesis mode.

    Attributes
    ----------
    impact : (3,) float, the point of impact
    rest_centres : (n, 3) the polygons' centres before the explosion
    normals : (n, 3) the polygons' unit normals before the explosion
    calls : how many times the motion has been applied
    centres, velocities, axes : (n, 3)
    """

    impact: F64
    rest_centres: F64
    normals: F64
    calls: int
    centres: F64
    velocities: F64
    axes: F64
    radians_per_call: float = math.radians(10.0)
    max_calls: int = 150

    @property
    def orientations(self) -> F64:
        """(n, 4) quaternions: ``calls`` times 10 degrees about each polygon's axis."""
        return _turn(self.axes, self.radians_per_call * self.calls)

    @property
    def finished(self) -> bool:
        return self.calls >= self.max_calls


def _turn(axes: F64, angle: float) -> F64:
    # one angle for every polygon: math on a scalar, the same bits everywhere
    q = identity(len(axes))
    q[:, 0] = math.cos(angle / 2.0)
    q[:, 1:] = axes * math.sin(angle / 2.0)
    return q


def thesis_start(
    form: ExplodableForm, impact: F64, params: ThesisParams | None = None
) -> ThesisState:
    """The state at the moment of impact (nothing has moved; Eq. 6.1 is applied by the first step)."""
    params = params or ThesisParams()
    centres = form.centroids()
    n = len(centres)
    return ThesisState(
        impact=np.asarray(impact, dtype=np.float64).reshape(3),
        rest_centres=centres,
        normals=form.normals(),
        calls=0,
        centres=centres.copy(),
        velocities=np.zeros((n, 3)),
        axes=np.zeros((n, 3)),
        radians_per_call=math.radians(params.degrees_per_call),
        max_calls=params.calls,
    )


def initial_speed(params: ThesisParams, dist: F64, dt: float) -> F64:
    """Eq. 6.1: ``dt * (force / (1 + dist)) - mass * k``."""
    return dt * (params.force / (1.0 + dist)) - params.mass * params.k


def thesis_step(params: ThesisParams, state: ThesisState, dt: float) -> ThesisState:
    """One call of the thesis's explosion function; after ``params.calls`` calls nothing moves."""
    if state.calls >= params.calls:
        return state
    v = state.velocities
    axes = state.axes
    if state.calls == 0:
        offset = state.centres - state.impact
        dist = np.sqrt(dot3(offset, offset))
        # a polygon centred on the impact point flies along its own normal
        direction = normalise3(offset, fallback=state.normals)
        v = direction * initial_speed(params, dist, dt)[:, None]
        axes = normalise3(cross3(direction, state.normals), fallback=perpendicular(state.normals))
    m = params.mass
    force = -params.air_friction * v
    force[:, 2] -= m * params.gravity
    v = v + (force / m) * dt  # Cromer-Euler: velocity first ...
    centres = state.centres + v * dt  # ... then position with the new velocity
    return replace(state, calls=state.calls + 1, centres=centres, velocities=v, axes=axes)
