"""A player's launcher and its missiles: ballistic flights and the PDUs that carry them."""

from __future__ import annotations

import math
import random
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dynfx.dis import (
    DeadReckoningAlgorithm,
    DetonationResult,
    Header,
    decode_datagram,
    encode_pdu,
)
from dynfx.dis.enums import EntityKind
from dynfx.terrain.entities import DEACTIVATED
from dynfx.terrain.frame import WORLD_SIZE, Frame
from dynfx.terrain.heightfield import HeightField
from dynfx.terrain.missile import (
    FLIGHT_STEP_S,
    LAUNCHER_TYPE,
    MAX_LOFT_S,
    MISSILE_TYPE,
    TARGET_RADIUS_M,
    WARHEAD_HE,
    G,
    detonation_pdu,
    fire_pdu,
    first_impact,
    launcher_position,
    launcher_state_pdu,
    meet_ground,
    missile_state_pdu,
    plan_flight,
)

FRAME = Frame()
OWNER = (1, 10)


def _close(a: tuple[float, ...], b: tuple[float, ...], tol: float = 1e-6) -> bool:
    return max(abs(x - y) for x, y in zip(a, b, strict=True)) < tol


def test_launchers_are_reproducible_spots_inside_the_world() -> None:
    spots = {launcher_position(1, h) for h in range(10, 40)}
    assert len(spots) == 30 and launcher_position(1, 10) == launcher_position(1, 10)
    assert all(
        1000 <= x <= WORLD_SIZE - 1000 and 1000 <= y <= WORLD_SIZE - 1000 for x, y, _ in spots
    )
    assert all(z == 0.0 for _, _, z in spots)


@given(seed=st.integers(0, 2**32), speed=st.floats(50.0, 5000.0), now=st.floats(0.0, 1e5))
def test_a_flight_lands_exactly_on_its_target(seed: int, speed: float, now: float) -> None:
    rng = random.Random(seed)
    launcher = launcher_position(1, seed % 1000)
    f = plan_flight(rng, launcher, now, 2, 1, speed)
    tx, ty, tz = f.target
    assert math.hypot(tx - launcher[0], ty - launcher[1]) >= 300  # never at its own feet
    assert 200 <= tx <= WORLD_SIZE - 200 and 200 <= ty <= WORLD_SIZE - 200 and tz == 0.0
    assert 2.0 <= f.duration <= 30.0 and f.lands == pytest.approx(now + f.duration)
    assert _close(f.position(f.lands), f.target, 1e-6 * max(1.0, speed))
    assert f.position(now - 5.0) == f.position(now) == f.p0  # clamped to the flight
    assert _close(f.position(f.lands + 10.0), f.position(f.lands))  # stays where it landed
    assert f.p0 == (launcher[0], launcher[1], launcher[2] + 2.0)


def test_a_flight_follows_gravity_between_launch_and_landing() -> None:
    f = plan_flight(
        random.Random(1), (1000.0, 1000.0, 0.0), 10.0, 2, 1, 300.0, (4000.0, 5000.0, 1.0)
    )
    assert f.target == (4000.0, 5000.0, 1.0)
    assert f.duration == pytest.approx(5000.0 / 300.0)  # 3-4-5: 5 km at 300 m/s
    t = 10.0 + f.duration / 3
    s = f.duration / 3
    want = (f.p0[0] + f.v0[0] * s, f.p0[1] + f.v0[1] * s, f.p0[2] + f.v0[2] * s - G * s * s / 2)
    assert _close(f.position(t), want)
    assert f.velocity(t) == pytest.approx((f.v0[0], f.v0[1], f.v0[2] - G * s))
    short = plan_flight(
        random.Random(1), (1000.0, 1000.0, 0.0), 0.0, 2, 1, 1e6, (1400.0, 1000.0, 0.0)
    )
    assert short.duration == 2.0  # at least two seconds in the air


def test_entity_types_name_the_munition_and_the_platform() -> None:
    assert MISSILE_TYPE[0] is EntityKind.MUNITION and LAUNCHER_TYPE[0] is EntityKind.PLATFORM
    assert MISSILE_TYPE == (2, 9, 225, 1, 1, 1, 0) and LAUNCHER_TYPE == (1, 1, 225, 1, 1, 1, 0)


def _wire(pdu: object) -> object:
    (item,) = decode_datagram(encode_pdu(pdu, Header()))
    return item.pdu  # type: ignore[union-attr]


def test_the_pdus_of_a_flight_at_an_entity() -> None:
    f = plan_flight(
        random.Random(3), (1000.0, 1000.0, 0.0), 0.0, 2, 7, 300.0, (4000.0, 5000.0, 1.0)
    )
    f = replace(f, target_entity=(1, 99, 4))
    fire = fire_pdu(f, OWNER, FRAME)
    assert _wire(fire) == fire
    assert fire.firing_entity_id == (1, 10, 1) and fire.munition_id == (1, 10, 2)
    assert fire.event_id == (1, 10, 7) and fire.target_entity_id == (1, 99, 4)
    assert _close(FRAME.point_from_ecef(fire.location), f.p0)
    assert fire.range == pytest.approx(5000.0, rel=1e-6)
    assert fire.burst_descriptor.munition_type == MISSILE_TYPE
    assert fire.burst_descriptor.warhead == WARHEAD_HE
    det = detonation_pdu(f, OWNER, FRAME)
    assert _wire(det) == det
    assert det.detonation_result == DetonationResult.ENTITY_IMPACT
    assert det.event_id == fire.event_id and det.munition_id == fire.munition_id
    assert _close(FRAME.point_from_ecef(det.location), f.target)


def test_the_pdus_of_a_flight_at_open_ground() -> None:
    f = plan_flight(random.Random(4), (1000.0, 1000.0, 0.0), 0.0, 3, 8, 300.0)
    det = detonation_pdu(f, OWNER, FRAME)
    assert det.detonation_result == DetonationResult.GROUND_IMPACT
    assert det.target_entity_id == (0, 0, 0)
    es = missile_state_pdu(f, 1.0, OWNER, FRAME)
    assert _wire(es) == es and es.entity_id == (1, 10, 3) and es.entity_type == MISSILE_TYPE
    assert es.dead_reckoning.algorithm == DeadReckoningAlgorithm.FVW
    gravity = FRAME.vec_from_ecef(es.dead_reckoning.linear_acceleration)
    assert _close(tuple(gravity), (0.0, 0.0, -G), 1e-5)
    assert _close(FRAME.point_from_ecef(es.location), f.position(1.0))
    assert not es.appearance & DEACTIVATED and es.marking.string == "MISSILE"
    last = missile_state_pdu(f, f.lands, OWNER, FRAME, deactivated=True)
    assert last.appearance & DEACTIVATED


def test_the_launcher_heartbeat() -> None:
    at = launcher_position(*OWNER)
    es = launcher_state_pdu(at, OWNER, FRAME)
    assert _wire(es) == es
    assert es.entity_id == (1, 10, 1) and es.entity_type == LAUNCHER_TYPE
    assert es.dead_reckoning.algorithm == DeadReckoningAlgorithm.STATIC
    assert es.marking.string == "LNCH10" and _close(FRAME.point_from_ecef(es.location), at, 1e-6)


# -- over a height field --------------------------------------------------------------------------
def hills(x0: float = 20_000.0, y0: float = -3_000.0, cell: float = 50.0) -> HeightField:
    """6 km x 4 km of rolling hills (100 m to 300 m) placed away from the origin."""
    i, j = np.meshgrid(np.arange(121), np.arange(81))
    z = 200.0 + 80.0 * np.sin(i / 9.0) * np.cos(j / 7.0) + 20.0 * np.cos(i / 3.0 + j / 5.0)
    return HeightField(z, x0, y0, cell)


def _h(ground: HeightField, x: float, y: float) -> float:
    return float(ground.height([x], [y])[0])


def test_launchers_stand_on_the_ground_inside_its_box() -> None:
    ground = hills()
    x0, y0, x1, y1 = ground.bounds
    spots = [launcher_position(1, h, ground=ground) for h in range(10, 40)]
    assert len(set(spots)) == 30 and launcher_position(1, 10, ground=ground) == spots[0]
    for x, y, z in spots:
        assert x0 + 1000 <= x <= x1 - 1000 and y0 + 1000 <= y <= y1 - 1000
        assert z == _h(ground, x, y)
    # the flat world's box is today's terrain database: the same spots
    flat = HeightField.flat(0.0, 0.0, WORLD_SIZE, WORLD_SIZE)
    assert all(launcher_position(1, h, ground=flat) == launcher_position(1, h) for h in range(50))
    small = HeightField.flat(0.0, 0.0, 1000.0, 800.0)  # margins shrink to a quarter of the box
    x, y, _ = launcher_position(1, 10, ground=small)
    assert 250 <= x <= 750 and 200 <= y <= 600


def test_random_targets_lie_on_the_ground_inside_its_box() -> None:
    ground = hills()
    x0, y0, x1, y1 = ground.bounds
    launcher = launcher_position(1, 10, ground=ground)
    flat = HeightField.flat(0.0, 0.0, WORLD_SIZE, WORLD_SIZE)
    for seed in range(40):
        f = plan_flight(random.Random(seed), launcher, 0.0, 2, 1, ground=ground)
        tx, ty, tz = f.target
        assert x0 + 200 <= tx <= x1 - 200 and y0 + 200 <= ty <= y1 - 200
        assert tz == _h(ground, tx, ty) and math.hypot(tx - launcher[0], ty - launcher[1]) >= 300
        assert _close(f.position(f.lands), f.target, 1e-6)
        # flat ground: today's targets and arcs
        a = plan_flight(random.Random(seed), (1000.0, 2000.0, 0.0), 0.0, 2, 1, ground=flat)
        b = plan_flight(random.Random(seed), (1000.0, 2000.0, 0.0), 0.0, 2, 1)
        assert a == b


def test_a_given_target_below_the_ground_is_raised_onto_it() -> None:
    ground = hills()
    launcher = launcher_position(1, 10, ground=ground)
    f = plan_flight(
        random.Random(1), launcher, 0.0, 2, 1, target=(22_000.0, -1_000.0, 1.0), ground=ground
    )
    assert f.target == (22_000.0, -1_000.0, _h(ground, 22_000.0, -1_000.0))
    above = _h(ground, 22_000.0, -1_000.0) + 1.0
    g = plan_flight(
        random.Random(1), launcher, 0.0, 2, 1, target=(22_000.0, -1_000.0, above), ground=ground
    )
    assert g.target[2] == above  # a target above the ground (a hull) stays where it is


def ridge(height: float) -> HeightField:
    """A north-south ridge at x = 5 km on a plain at 0 m."""
    xs = np.arange(0.0, 10_050.0, 50.0)
    z = height * np.exp(-(((xs - 5000.0) / 150.0) ** 2))
    z[z < 1e-3] = 0.0
    return HeightField(np.broadcast_to(z, (len(xs), len(xs))), 0.0, 0.0, 50.0)


def test_arcs_are_lofted_over_the_ground_under_their_line() -> None:
    ground = ridge(300.0)
    launcher, target = (3500.0, 5000.0, 0.0), (6500.0, 5000.0, 0.0)
    plain = plan_flight(
        random.Random(1), launcher, 0.0, 2, 1, target=target, ground=ground, clearance=None
    )
    assert plain == plan_flight(random.Random(1), launcher, 0.0, 2, 1, target=target)
    lofted = plan_flight(random.Random(1), launcher, 0.0, 2, 1, target=target, ground=ground)
    assert lofted.duration > plain.duration and lofted.target == target
    over_ridge = lofted.position(lofted.duration / 2)  # x = 5 km
    assert over_ridge[2] >= 300.0 + 30.0 - 1e-6  # the ridge's top and the clearance
    assert over_ridge[2] < 300.0 + 30.0 + 60.0  # but no higher than needed, about
    assert meet_ground(lofted, ground) == lofted or meet_ground(lofted, ground).hits_target
    blocked = meet_ground(plain, ground)
    assert blocked.impact is not None and not blocked.hits_target
    assert 3500.0 < blocked.impact[0] < 5000.0 and blocked.duration < plain.duration
    assert abs(blocked.impact[2] - _h(ground, *blocked.impact[:2])) < 0.01
    assert _close(blocked.position(blocked.lands), blocked.impact, 0.01)  # a chord's sag
    # a wall no loft gets over: the longest loft, and the wall still stops it
    wall = ridge(1e5)
    capped = plan_flight(random.Random(1), launcher, 0.0, 2, 1, target=target, ground=wall)
    assert capped.duration == MAX_LOFT_S and meet_ground(capped, wall).impact is not None


def test_the_path_is_checked_chord_by_chord_in_any_windows() -> None:
    ground = ridge(300.0)
    f = plan_flight(
        random.Random(1),
        (3500.0, 5000.0, 0.0),
        7.0,
        2,
        1,
        target=(6500.0, 5000.0, 0.0),
        ground=ground,
        clearance=None,
    )
    whole = first_impact(f, ground)
    assert whole is not None
    t, p = whole
    assert 0 < t < f.duration and _close(f.position(f.launched + t), p, 0.01)
    steps = [k * FLIGHT_STEP_S for k in range(int(t / FLIGHT_STEP_S) + 2)]
    windows = [first_impact(f, ground, a, b) for a, b in zip(steps, steps[1:], strict=False)]
    hits = [w for w in windows if w is not None]
    assert hits and hits[0] == whole  # the same chords, whatever the windows
    assert first_impact(f, ground, 0.0, t - 0.1) is None
    assert first_impact(f, ground, 2.0, 1.0) is None


def test_the_detonation_of_a_flight_stopped_short_and_at_its_target() -> None:
    ground = ridge(300.0)
    f = plan_flight(
        random.Random(1),
        (3500.0, 5000.0, 0.0),
        0.0,
        2,
        1,
        target=(6500.0, 5000.0, 0.0),
        ground=ground,
        clearance=None,
    )
    f = replace(meet_ground(f, ground), target_entity=(1, 99, 4))
    assert f.impact is not None
    det = detonation_pdu(f, OWNER, FRAME)
    assert det.detonation_result == DetonationResult.GROUND_IMPACT
    assert det.target_entity_id == (0, 0, 0)
    assert _close(FRAME.point_from_ecef(det.location), f.impact, 1e-6)
    near = replace(f, impact=(6500.0 - TARGET_RADIUS_M / 2, 5000.0, 0.0))
    hit = detonation_pdu(near, OWNER, FRAME)
    assert hit.detonation_result == DetonationResult.ENTITY_IMPACT
    assert hit.target_entity_id == (1, 99, 4) and near.point == near.impact
