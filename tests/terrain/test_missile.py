"""A player's launcher and its missiles: ballistic flights and the PDUs that carry them."""

from __future__ import annotations

import math
import random
from dataclasses import replace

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
from dynfx.terrain.missile import (
    LAUNCHER_TYPE,
    MISSILE_TYPE,
    WARHEAD_HE,
    G,
    detonation_pdu,
    fire_pdu,
    launcher_position,
    launcher_state_pdu,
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
