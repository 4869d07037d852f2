"""Everyone's detonations crater the terrain, and destroyed entities become wrecks in the host
matrix that a late joiner reconciles (issue 12, parts 2 and 3)."""

from __future__ import annotations

import numpy as np

from dynfx.dis import Appearance, Detonation, EntityState, Header, ObjectType, encode_pdu
from dynfx.dis.enums import DetonationResult
from dynfx.dis.records import BurstDescriptor
from dynfx.netsim.simnet import SimNet
from dynfx.sansio import Addr
from dynfx.terrain.heightfield import HeightField
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.matrix import Record
from dynfx.terrain.player import Player, PlayerConfig
from dynfx.terrain.wrecks import reported_destroyed

TM = (1, 1)
TM_ADDR: Addr = ("127.0.0.1", 3000)
VRF = (1, 3001)  # a simulator the terrain manager has never heard of (VR-Forces' site:application)
TANK = (1, 3001, 15)
M1A2 = (1, 1, 225, 1, 1, 3, 0)  # the VR-Forces capture's tank
UNKNOWN_MUNITION = (2, 11, 99, 7, 42, 3, 1)  # no rule names it
DESTROYED_APPEARANCE = 0x8038  # the capture's: damage bits = 3, smoking, flaming


def manager(net: SimNet | None = None) -> TerrainManager:
    ground = HeightField(np.full((51, 51), 10.0, np.float32), 0.0, 0.0, 20.0)  # 1 km square
    tm = TerrainManager(ManagerConfig(*TM), wall=lambda: 0.0, ground=ground)
    if net is not None:
        net.add(TM_ADDR, tm)
    return tm


def detonation(
    tm: TerrainManager,
    xy: tuple[float, float],
    *,
    result: int = DetonationResult.GROUND_IMPACT,
    target: tuple[int, int, int] = (0, 0, 0),
    firing: tuple[int, int] = VRF,
    event: int = 1,
) -> bytes:
    return encode_pdu(
        Detonation(
            firing_entity_id=(*firing, 18),
            target_entity_id=target,
            munition_id=(*firing, 100 + event),
            event_id=(*firing, event),
            location=tm.frame.point_to_ecef((xy[0], xy[1], 10.0)),
            burst_descriptor=BurstDescriptor(munition_type=UNKNOWN_MUNITION, quantity=1),
            detonation_result=result,
        ),
        Header(),
    )


def entity_state(tm: TerrainManager, xy: tuple[float, float], appearance: int) -> bytes:
    pdu = EntityState(
        entity_id=TANK,
        entity_type=M1A2,
        location=tm.frame.point_to_ecef((xy[0], xy[1], 10.0)),
        appearance=appearance,
    )
    return encode_pdu(pdu, Header())


def wrecks(tm: TerrainManager | Player) -> list[Record]:
    return [r for r in tm.matrix.visible() if r.object_type == ObjectType.VEHICLE_HULK]


def test_an_unknown_simulators_unknown_munition_craters_where_it_fell() -> None:
    tm = manager()
    tm.receive_datagram(detonation(tm, (300.0, 420.0)), ("10.0.0.7", 3000), 0.0)
    (crater,) = tm.matrix.visible()
    assert crater.owner == VRF and crater.object_type == ObjectType.CRATER
    assert np.allclose(crater.location[:2], (300.0, 420.0))
    assert crater.location[2] == 10.0  # on the ground there
    assert (crater.length[1], -crater.height[0]) == (2.0, 1.0)  # the stated default: 4 m, 1 m


def test_outside_the_extent_is_counted_and_ignored_and_simulators_are_counted() -> None:
    tm = manager()
    inside = [detonation(tm, (100.0 + i, 100.0), event=i) for i in range(9)]
    outside = detonation(tm, (5000.0, 100.0), event=20, firing=(7, 2))
    tm.receive_datagrams([(d, ("10.0.0.7", 3000)) for d in [*inside, outside]], 0.0)  # in batch
    tm.receive_datagram(detonation(tm, (-3000.0, 0.0), firing=(7, 2)), ("10.0.0.8", 3000), 0.0)
    assert tm.craters == 9 and tm.stats.drops["outside_extent"] == 2
    assert tm.stats.to_json()["detonations_by_simulator"] == {"1:3001": 9, "7:2": 2}


def test_an_entity_impact_makes_one_wreck_that_a_late_joiner_reconciles() -> None:
    net = SimNet()
    tm = manager(net)
    hit = detonation(tm, (500.0, 500.0), result=DetonationResult.ENTITY_IMPACT, target=TANK)
    tm.receive_datagram(hit, ("10.0.0.7", 3000), 0.0)
    tm.receive_datagram(hit, ("10.0.0.7", 3000), 0.0)  # the same entity again: no second wreck
    (wreck,) = wrecks(tm)
    assert wreck.owner == VRF and wreck.appearance == Appearance.DESTROYED
    assert np.allclose(wreck.location, (500.0, 500.0, 10.0)) and tm.wrecks == 1
    late = net.add(("127.0.0.20", 3000), Player(PlayerConfig(1, 20, TM), wall=lambda: 0.0))
    net.run_for(2.0)
    assert late.matrix.digest() == tm.matrix.digest() and len(wrecks(late)) == 1  # type: ignore[arg-type]


def test_a_destroyed_entity_state_makes_a_wreck_once_and_agrees_with_a_detonation() -> None:
    net = SimNet()
    tm = manager(net)
    tm.receive_datagram(entity_state(tm, (250.0, 260.0), 0), ("10.0.0.7", 3000), 0.0)
    assert not wrecks(tm)  # intact
    for t in range(3):  # heartbeats of the destroyed tank
        tm.receive_datagram(entity_state(tm, (250.0, 260.0), DESTROYED_APPEARANCE), ("x", 1), t)
    hit = detonation(tm, (251.0, 259.0), result=DetonationResult.ENTITY_IMPACT, target=TANK)
    tm.receive_datagram(hit, ("10.0.0.7", 3000), 3.0)
    (wreck,) = wrecks(tm)
    assert np.allclose(wreck.location, (250.0, 260.0, 10.0))
    late = net.add(("127.0.0.20", 3000), Player(PlayerConfig(1, 20, TM), wall=lambda: 0.0))
    net.run_for(2.0)
    assert late.matrix.digest() == tm.matrix.digest() and len(wrecks(late)) == 1  # type: ignore[arg-type]


def test_a_restarted_terrain_manager_claims_the_wreck_it_recorded() -> None:
    tm = manager()
    tm.receive_datagram(entity_state(tm, (250.0, 260.0), DESTROYED_APPEARANCE), ("x", 1), 0.0)
    again = manager()  # as loaded from its recorder: the matrix kept, the book empty
    for r in tm.matrix.records():
        again.matrix.add_host(r.owner).apply(r, again.matrix.max_records)  # type: ignore[union-attr]
        again.footprints.update(r)
    again.receive_datagram(entity_state(tm, (250.5, 260.0), DESTROYED_APPEARANCE), ("x", 1), 9.0)
    assert len(wrecks(again)) == 1 and again.wrecks == 0


def test_damage_bits_three_are_destroyed() -> None:
    assert reported_destroyed(DESTROYED_APPEARANCE)
    assert not reported_destroyed(0x10) and not reported_destroyed(0x8)  # moderate, slight
