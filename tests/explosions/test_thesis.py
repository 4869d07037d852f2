"""The thesis's motion: Eq. 6.1, Cromer-Euler with linear air friction, 10 degrees per call, 150 calls."""

from __future__ import annotations

import math

import numpy as np

from dynfx.explosions.form import ExplodableForm, GeoSet, Primitive, convert
from dynfx.explosions.pose import all_vertices
from dynfx.explosions.thesis import ThesisParams, initial_speed, thesis_start, thesis_step

# one triangle centred on (3, 0, 0), facing +z
TRI = np.array([[2.0, -1.0, 0.0], [4.0, -1.0, 0.0], [3.0, 2.0, 0.0]])


def one_triangle(coords: np.ndarray = TRI) -> ExplodableForm:
    return convert([GeoSet(Primitive.TRIANGLES, coords)])


def test_eq_6_1() -> None:
    p = ThesisParams()
    # dt * (force / (1 + dist)) - mass * k
    assert math.isclose(float(initial_speed(p, np.array([3.0]), 0.1)[0]), 0.1 * 1000 / 4 - 0.01)
    assert math.isclose(float(initial_speed(p, np.array([0.0]), 1 / 30)[0]), 1000 / 30 - 0.01)


def test_hand_computed_two_calls() -> None:
    form = one_triangle()
    p = ThesisParams()
    s = thesis_start(form, np.zeros(3), p)
    s1 = thesis_step(p, s, 0.1)
    # V0 = 24.99 along +x; a = (-2 V - m g z) / m; V1 = V0 + a dt; x1 = x0 + V1 dt
    assert np.allclose(s1.velocities, [[24.4902, 0.0, -0.98]])
    assert np.allclose(s1.centres, [[5.44902, 0.0, -0.098]])
    s2 = thesis_step(p, s1, 0.1)
    assert np.allclose(s2.velocities, [[24.000396, 0.0, -1.9404]])
    assert np.allclose(s2.centres, [[7.8490596, 0.0, -0.29204]])
    # axis = normalise((1,0,0) x (0,0,1)) = (0,-1,0); two calls = 20 degrees about it
    assert np.allclose(s2.axes, [[0.0, -1.0, 0.0]])
    v = all_vertices(form, s2)
    c20, s20 = math.cos(math.radians(20)), math.sin(math.radians(20))
    # corner B sits at offset (1, -1, 0) from the centre: (x, y, z) -> (x cos, y, x sin)
    assert np.allclose(v[1], s2.centres[0] + [c20, -1.0, s20])
    assert np.allclose(v[2], s2.centres[0] + [0.0, 2.0, 0.0])  # on the axis line: only moves


def test_velocity_is_kept_between_calls_not_thrown_away() -> None:
    # Figure 23 as printed (V = a dt) would make the second call's speed tiny; the text's
    # Cromer-Euler keeps it: after one call the polygon still moves at nearly its initial speed
    p = ThesisParams()
    s = thesis_step(p, thesis_start(one_triangle(), np.zeros(3), p), 1 / 30)
    s = thesis_step(p, s, 1 / 30)
    assert s.velocities[0, 0] > 0.9 * (1000 / 4 / 30 - 0.01)


def test_motion_stops_after_150_calls() -> None:
    p = ThesisParams()
    s = thesis_start(one_triangle(), np.zeros(3), p)
    for _ in range(150):
        s = thesis_step(p, s, 1 / 30)
    assert s.calls == 150 and s.finished
    after = thesis_step(p, s, 1 / 30)
    assert after is s


def test_parallel_direction_and_normal_use_the_stated_fallback_axis() -> None:
    form = one_triangle()
    p = ThesisParams()
    impact = np.array([3.0, 0.0, -5.0])  # straight below the centre: direction = normal = +z
    s = thesis_step(p, thesis_start(form, impact, p), 0.1)
    # normal (0,0,1) crossed with the least aligned axis x: (0,0,1) x (1,0,0) = (0,1,0)
    assert np.allclose(s.axes, [[0.0, 1.0, 0.0]])
    assert np.isfinite(s.centres).all()


def test_a_polygon_at_the_impact_point_flies_along_its_normal() -> None:
    form = one_triangle()
    p = ThesisParams()
    s = thesis_step(p, thesis_start(form, np.array([3.0, 0.0, 0.0]), p), 0.1)
    assert s.velocities[0, 2] > 0 and abs(s.velocities[0, 0]) < 1e-12
