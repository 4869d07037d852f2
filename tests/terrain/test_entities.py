"""Other hosts' entities: a bounded table of Entity State PDUs, dead-reckoned between them."""

from __future__ import annotations

import math

import pytest

from dynfx.dis import DeadReckoning, DeadReckoningAlgorithm, EntityState
from dynfx.dis.enums import EntityKind
from dynfx.terrain.entities import DEACTIVATED, TIMEOUT_S, EntityTable, extrapolate
from dynfx.terrain.frame import Frame

FRAME = Frame()


def es(
    n: int,
    *,
    at: tuple[float, float, float] = (100.0, 200.0, 50.0),
    v: tuple[float, float, float] = (0.0, 0.0, 0.0),
    alg: int = DeadReckoningAlgorithm.FVW,
    kind: int = EntityKind.MUNITION,
    appearance: int = 0,
) -> EntityState:
    return EntityState(
        entity_id=(1, 10, n),
        entity_type=(kind, 9, 225, 1, 1, 1, 0),
        location=FRAME.point_to_ecef(at),
        linear_velocity=tuple(float(x) for x in FRAME.vec_to_ecef(v)),  # type: ignore[arg-type]
        appearance=appearance,
        dead_reckoning=DeadReckoning(algorithm=alg),
    )


def test_dead_reckoning_moves_an_entity_along_its_velocity() -> None:
    pdu = es(1, v=(100.0, -50.0, 0.0))
    got = FRAME.point_from_ecef(extrapolate(pdu, 2.0))
    assert got == pytest.approx((300.0, 100.0, 50.0), abs=1e-3)
    # a model built in-process holds the enum member itself; dis.deadreckon wants a plain int
    assert type(pdu.dead_reckoning.algorithm) is DeadReckoningAlgorithm


@pytest.mark.parametrize("alg", [0, 1, 10, 255])
def test_static_or_unknown_algorithms_stay_where_they_were(alg: int) -> None:
    pdu = es(1, v=(100.0, 0.0, 0.0), alg=alg)
    assert extrapolate(pdu, 5.0) == pdu.location


def test_no_time_or_a_non_finite_extrapolation_gives_the_last_location() -> None:
    pdu = es(1, v=(100.0, 0.0, 0.0))
    assert extrapolate(pdu, 0.0) == extrapolate(pdu, -1.0) == pdu.location
    huge = EntityState(
        entity_id=(1, 10, 2),
        location=(1e308, 1e308, 1e308),
        linear_velocity=(3e38, 3e38, 3e38),
        dead_reckoning=DeadReckoning(algorithm=DeadReckoningAlgorithm.FPW),
    )
    out = extrapolate(huge, 1e30)
    assert all(math.isfinite(x) for x in out) and out == huge.location


def test_the_table_is_bounded_and_evicts_the_least_recently_heard() -> None:
    t = EntityTable(limit=3)
    for n in (1, 2, 3):
        t.update(es(n), now=float(n))
    t.update(es(1), now=4.0)  # heard again: now the most recent
    t.update(es(4), now=5.0)
    assert len(t) == 3 and t.evicted == 1
    assert [eid[2] for eid, _, _ in t.positions(5.0, FRAME)] == [3, 1, 4]  # 2 went


def test_entities_expire_when_not_heard_for_the_timeout() -> None:
    t = EntityTable()
    t.update(es(1), now=0.0)
    t.update(es(2), now=5.0)
    t.expire(TIMEOUT_S - 0.01)
    assert len(t) == 2
    t.expire(TIMEOUT_S)
    assert len(t) == 1
    t.update(es(2), now=10.0)  # a heartbeat keeps it
    t.expire(5.0 + TIMEOUT_S + 1)
    assert len(t) == 1
    t.remove((1, 10, 2))
    t.remove((9, 9, 9))  # unknown: nothing happens
    assert len(t) == 0


def test_positions_are_local_dead_reckoned_and_leave_deactivated_ones_out() -> None:
    t = EntityTable()
    t.update(es(1, at=(1000.0, 2000.0, 10.0), v=(10.0, 0.0, 0.0)), now=100.0)
    t.update(es(2, kind=EntityKind.PLATFORM, alg=DeadReckoningAlgorithm.STATIC), now=100.0)
    t.update(es(3, appearance=DEACTIVATED), now=100.0)
    got = {eid[2]: (p, kind) for eid, p, kind in t.positions(103.0, FRAME)}
    assert set(got) == {1, 2}
    assert got[1][0] == pytest.approx((1030.0, 2000.0, 10.0), abs=1e-3)
    assert got[1][1] == EntityKind.MUNITION and got[2][1] == EntityKind.PLATFORM
    assert got[2][0] == pytest.approx((100.0, 200.0, 50.0), abs=1e-6)
