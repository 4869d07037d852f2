"""Targets on the ground: at its height under them, tilted to its slope, heading kept."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dynfx.exercise.targets import Target, place_targets, slope_angles, stand_on
from dynfx.explosions.physical import tilt_quaternion
from dynfx.explosions.pose import rotate
from dynfx.terrain.heightfield import HeightField


def incline(gx: float, gy: float) -> HeightField:
    xs = np.arange(3000.0, 7001.0, 50.0)
    z = 100.0 + gx * (xs[None, :] - 5000.0) + gy * (xs[:, None] - 5000.0)
    return HeightField(z, 3000.0, 3000.0, 50.0)


def hills() -> HeightField:
    i, j = np.meshgrid(np.arange(81), np.arange(81))
    z = 200.0 + 60.0 * np.sin(i / 6.0) * np.cos(j / 5.0)
    return HeightField(z, 3000.0, 3000.0, 50.0)


def up_in_world(t: Target) -> np.ndarray:
    """The model's +z in terrain ENU: heading after pitch after roll (Panda3D's setHpr)."""
    u = rotate(tilt_quaternion(t.pitch_deg, t.roll_deg)[None, :], np.array([[0.0, 0.0, 1.0]]))[0]
    h = math.radians(t.heading_deg)
    c, s = math.cos(h), math.sin(h)
    return np.array([c * u[0] - s * u[1], s * u[0] + c * u[1], u[2]])


def test_level_placement_is_unchanged() -> None:
    a = place_targets(4, ["m.egg"], 7, 1, (5000.0, 5000.0), 1000.0)
    assert all(t.position[2] == 0.0 and not t.tilted for t in a)
    flat = HeightField.flat(0.0, 0.0, 10_000.0, 10_000.0)
    assert place_targets(4, ["m.egg"], 7, 1, (5000.0, 5000.0), 1000.0, ground=flat) == a


@pytest.mark.parametrize("heading", [0.0, 30.0, 90.0, 200.0, 315.0])
def test_a_target_on_a_slope_is_tilted_onto_its_normal(heading: float) -> None:
    ground = incline(0.2, -0.35)
    t = stand_on(Target((1, 100, 1), (5000.0, 5000.0, 0.0), heading, "m.egg"), ground)
    assert t.heading_deg == heading and t.position[:2] == (5000.0, 5000.0)
    assert t.position[2] == pytest.approx(100.0, abs=1e-3)
    n = ground.normal([5000.0], [5000.0])[0]
    assert np.allclose(up_in_world(t), n, atol=1e-3)  # angles to a hundredth of a degree
    assert t.tilted


def test_nose_up_on_the_way_up_hill() -> None:
    ground = incline(0.0, 0.3)  # rising north; heading 0 faces north (+y)
    t = stand_on(Target((1, 100, 1), (5000.0, 5000.0, 0.0), 0.0, "m.egg"), ground)
    assert t.pitch_deg == pytest.approx(math.degrees(math.atan(0.3)), abs=0.01)
    assert t.roll_deg == 0.0
    assert slope_angles((0.0, 0.0, 1.0), 123.0) == (0.0, 0.0)


def test_targets_placed_on_hills_stand_on_them_and_round_trip() -> None:
    ground = hills()
    ts = place_targets(6, ["a.egg", "b.egg"], 3, 1, (5000.0, 5000.0), 1500.0, ground=ground)
    level = place_targets(6, ["a.egg", "b.egg"], 3, 1, (5000.0, 5000.0), 1500.0)
    for t, u in zip(ts, level, strict=True):
        x, y, z = t.position
        assert (x, y) == u.position[:2] and t.heading_deg == u.heading_deg and t.model == u.model
        assert z == pytest.approx(float(ground.height([x], [y])[0]), abs=5e-4)
        assert np.allclose(up_in_world(t), ground.normal([x], [y])[0], atol=1e-3)
        assert t.pose == (x, y, z, t.heading_deg, t.pitch_deg, t.roll_deg)
        assert Target.from_json(t.to_json()) == t
    assert any(t.tilted for t in ts)
    old = {"entity": [1, 100, 1], "position": [1.0, 2.0, 0.0], "heading_deg": 5.0, "model": "m"}
    assert Target.from_json(old) == Target((1, 100, 1), (1.0, 2.0, 0.0), 5.0, "m")
