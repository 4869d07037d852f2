"""The typed events the engines emit (``next_event()``), one class per kind."""

from __future__ import annotations

import dataclasses

import pytest

from dynfx.dis import (
    Detonation,
    DetonationResult,
    Header,
    PduType,
    ReplyId,
    SequenceRecord,
    encode_pdu,
)
from dynfx.netsim.simnet import SimNet
from dynfx.terrain.engine import EngineBase
from dynfx.terrain.events import (
    Changed,
    CraterMade,
    Detonated,
    Event,
    Launched,
    Reconciled,
    Refused,
    Reset,
    TerrainManagerLearnt,
)
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.matrix import Applied
from dynfx.terrain.player import Player, PlayerConfig

TM = (1, 1)
TM_ADDR = ("127.0.0.1", 3000)


def wall() -> float:
    return 0.0


def drain(engine: EngineBase) -> list[Event]:
    out = []
    while (ev := engine.next_event()) is not None:
        out.append(ev)
    return out


def test_events_are_frozen_and_slotted() -> None:
    ev = Reconciled(hosts=3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        ev.hosts = 4  # type: ignore[misc]
    assert not hasattr(ev, "__dict__")


def test_a_ground_impact_is_a_change_then_a_crater() -> None:
    tm = TerrainManager(ManagerConfig(*TM), wall=wall)
    at = tm.frame.point_to_ecef((100.0, 200.0, 0.0))
    det = Detonation(
        firing_entity_id=(1, 10, 1), location=at, detonation_result=DetonationResult.GROUND_IMPACT
    )
    tm.receive_datagram(encode_pdu(det, Header()), ("127.0.0.10", 3000), 0.0)
    changed, crater = drain(tm)
    assert isinstance(changed, Changed) and isinstance(crater, CraterMade)
    assert changed.pdu is PduType.CREATE_MODIFY and changed.applied is Applied.NEW
    assert crater.record == changed.record and crater.record.owner == (1, 10)
    assert crater.rule == "default crater (the thesis's)"  # no burst descriptor: the fallback
    tm.delete((1, 10), crater.record.object_id)
    (deleted,) = drain(tm)
    assert isinstance(deleted, Changed) and deleted.pdu is PduType.DELETION
    assert deleted.record.deleted and deleted.applied is Applied.NEWER


def test_a_refused_object_is_an_event_and_a_counted_drop() -> None:
    tm = TerrainManager(ManagerConfig(*TM), wall=wall)
    tm.matrix.max_records = 1
    tm.create_modify((1, 10))
    drain(tm)
    assert tm.create_modify((1, 10)) is None
    assert drain(tm) == [Refused((1, 10), "object_ids_exhausted")]
    assert tm.stats.drops["object_ids_exhausted"] == 1


def test_a_player_learns_the_terrain_manager_receives_changes_and_reconciles() -> None:
    net = SimNet()
    tm = net.add(TM_ADDR, TerrainManager(ManagerConfig(*TM), wall=lambda: net.now))
    assert isinstance(tm, TerrainManager)
    tm.create_random_object()
    net.run(0.5)
    p = Player(PlayerConfig(1, 10, TM), wall=lambda: net.now)
    net.add(("127.0.0.10", 3000), p)
    net.run(2.0)
    evs = drain(p)
    assert evs[0] == TerrainManagerLearnt(TM_ADDR)
    assert Reconciled(hosts=1) in evs
    tm.create_random_object()
    net.run_for(0.1)
    (live,) = drain(p)
    assert isinstance(live, Changed) and live.applied is Applied.NEW
    assert live.record.canonical() == tm.matrix.get(TM, 2).canonical()  # type: ignore[union-attr]


def test_a_player_that_falls_far_behind_resets_the_host() -> None:
    p = Player(PlayerConfig(1, 20, TM, terrain_manager_addr=TM_ADDR), wall=wall)
    for number in (1, 3000):
        reply = ReplyId(entries=(SequenceRecord(*TM, 0), SequenceRecord(1, 10, number)))
        p.receive_datagram(encode_pdu(reply, Header()), TM_ADDR, 0.0)
    drain(p)
    stale = ReplyId(entries=(SequenceRecord(*TM, 0), SequenceRecord(1, 10, 1000)))
    p.receive_datagram(encode_pdu(stale, Header()), TM_ADDR, 0.0)
    assert Reset((1, 10)) in drain(p)
    assert p.sync[(1, 10)].head == 1000


def test_launch_and_detonation_events_follow_the_flight() -> None:
    p = Player(PlayerConfig(1, 10, TM, auto_fire=True, max_missiles=1), wall=wall)
    p.handle_timer(0.0)
    (launched,) = drain(p)
    assert isinstance(launched, Launched) and p.flight is not None
    assert launched.number == p.flight.number and launched.target == p.flight.target
    lands = p.flight.lands
    p.handle_timer(lands)
    assert drain(p) == [Detonated(launched.number, launched.target)]
