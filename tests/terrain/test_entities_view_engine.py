"""The stealth view in step with the terrain manager (dynfx.terrain.view_engine): it keeps the
host matrix -- craters, wrecks -- through reconciliation and sends only Request ID / Object."""

from __future__ import annotations

from tests.terrain.test_wrecks import (
    DESTROYED_APPEARANCE,
    TANK,
    TM,
    TM_ADDR,
    detonation,
    entity_state,
    manager,
    wrecks,
)

from dynfx.dis import DetonationResult, EntityState
from dynfx.netsim.simnet import SimNet
from dynfx.sansio import Addr
from dynfx.terrain.player import PlayerConfig
from dynfx.terrain.view_engine import ViewEngine

VIEW: Addr = ("127.0.0.30", 3000)


def test_a_late_view_reconciles_the_wreck_and_sends_only_requests() -> None:
    net = SimNet()
    tm = manager(net)
    tm.receive_datagram(entity_state(tm, (250.0, 260.0), DESTROYED_APPEARANCE), ("x", 1), 0.0)
    hit = detonation(tm, (600.0, 600.0), event=2)  # a crater too
    tm.receive_datagram(hit, ("10.0.0.7", 3000), 0.0)
    view = ViewEngine(PlayerConfig(0, 0, TM), wall=lambda: 0.0)
    net.add(VIEW, view)
    net.run_for(2.0)
    assert view.matrix.digest() == tm.matrix.digest()
    assert len(wrecks(view.follower)) == 1 and len(view.matrix) == len(tm.matrix) == 2
    sent = view.follower.stats.pdus_out  # every PDU it sent, by name
    assert sent["request_id"] >= 1 and sent["request_object"] >= 1
    assert set(sent) == {"request_id", "request_object"}
    assert view.follower.tm_addr == TM_ADDR  # learnt from its Reply ID
    assert view.stats()["holes"] == 0


def test_the_view_hears_entities_and_live_terrain_pdus_alike() -> None:
    net = SimNet()
    tm = manager(net)
    config = PlayerConfig(0, 0, TM, terrain_manager_addr=TM_ADDR)
    view = net.add(VIEW, ViewEngine(config, wall=lambda: 0.0))
    net.run_for(1.0)  # joined, reconciled: nothing yet
    assert len(view.matrix) == 0
    tank = entity_state(tm, (250.0, 260.0), DESTROYED_APPEARANCE)
    view.receive_datagram(tank, ("10.0.0.7", 3000), 1.0)
    tm.receive_datagram(tank, ("10.0.0.7", 3000), 1.0)
    hit = detonation(tm, (251.0, 259.0), result=DetonationResult.ENTITY_IMPACT, target=TANK)
    tm.receive_datagram(hit, ("10.0.0.7", 3000), 1.0)
    net.run_for(1.0)  # the wreck's Create/Modify, live from the terrain manager
    assert TANK in view.table.entities and isinstance(view.table.entities[TANK].pdu, EntityState)
    assert view.matrix.digest() == tm.matrix.digest() and len(wrecks(view.follower)) == 1
