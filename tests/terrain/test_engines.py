"""Terrain manager and players on a fake clock over the in-memory network."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from dynfx.dis import CreateModify, Deletion, Detonation, Header, decode_datagram, encode_pdu
from dynfx.netsim.faults import FaultSpec
from dynfx.netsim.simnet import SimNet
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.player import Player, PlayerConfig

TM_ADDR = ("127.0.0.1", 3000)
TM = (1, 1)


def wall() -> float:
    """A fixed wall clock: the DIS timestamps do not matter here."""
    return 0.0


def make(net: SimNet, **tm_kw: object) -> TerrainManager:
    return net.add(TM_ADDR, TerrainManager(ManagerConfig(*TM, **tm_kw), wall=lambda: net.now))  # type: ignore[arg-type,return-value]


def player(net: SimNet, host: int, **kw: object) -> Player:
    cfg = PlayerConfig(1, host, TM, reconcile_interval=5.0, fire_interval=2.0, seed=host, **kw)  # type: ignore[arg-type]
    return net.add((f"127.0.0.{host}", 3000), Player(cfg, wall=lambda: net.now))  # type: ignore[return-value]


def converged(tm: TerrainManager, *players: Player) -> bool:
    return all(p.matrix.to_json() == tm.matrix.to_json() for p in players)


def test_players_fire_and_everyone_holds_the_same_craters() -> None:
    net = SimNet()
    tm = make(net)
    ps = [player(net, h, auto_fire=True, max_missiles=4) for h in (10, 11)]
    net.run(200)
    assert tm.craters == 8
    assert converged(tm, *ps)
    assert all(p.matrix.digest() == tm.matrix.digest() for p in ps)
    assert {r.owner for r in tm.matrix.visible()} == {(1, 10), (1, 11)}  # craters owned by shooters


def test_late_joiner_catches_up_through_request_id_and_request_object() -> None:
    net = SimNet()
    tm = make(net)
    early = player(net, 10, auto_fire=True, max_missiles=6)
    for i in range(40):  # and terrain the terrain manager made itself (key a)
        tm.create_random_object()
        if i % 3 == 0:
            tm.delete_newest_object()
    net.run(250)
    assert tm.craters == 6 and len(tm.matrix) == 46
    late = player(net, 20)
    net.run_for(2.0)  # well under one reconcile interval: joining sends Request ID at once
    assert converged(tm, early, late)
    assert late.stats.pdus_out["request_object"] >= 1
    assert late.last_reconciled is not None


def test_a_lost_create_modify_followed_by_a_received_one_is_a_hole_and_is_repaired() -> None:
    net = SimNet()
    tm = make(net)
    p = player(net, 10)
    net.run(1.0)
    # drop exactly the second Create/Modify on its way to the player
    inj = net.links
    tm.create_modify((1, 10), location=(1.0, 1.0, 0.0))
    net.run_for(0.01)
    net.set_link(TM_ADDR, ("127.0.0.10", 3000), FaultSpec(loss=1.0))
    tm.create_modify((1, 10), location=(2.0, 2.0, 0.0))
    net.run_for(0.01)
    del inj[(TM_ADDR, ("127.0.0.10", 3000))]
    tm.create_modify((1, 10), location=(3.0, 3.0, 0.0))
    net.run_for(0.005)
    # seen at once, before any Reply ID (and: nothing is known yet below the first number seen)
    assert p.holes()[(1, 10)][-1] == (2, 2)
    assert len(p.matrix) == 2
    net.run_for(1.0)  # repair_delay 0.25 s: one Request Object, one Reply Object
    assert p.holes() == {}
    assert converged(tm, p)
    assert p.stats.pdus_out["request_object"] == 1


def test_a_hole_of_a_superseded_number_is_proven_by_the_reply_chain() -> None:
    net = SimNet()
    tm = make(net)
    p = player(net, 10)
    net.run(1.0)
    link = (TM_ADDR, ("127.0.0.10", 3000))
    a = tm.create_modify((1, 10), location=(1.0, 1.0, 0.0))  # seq 1
    net.run_for(0.01)
    net.set_link(*link, FaultSpec(loss=1.0))
    assert a is not None
    tm.create_modify((1, 10), object_id=a.object_id, location=(5.0, 5.0, 0.0))  # seq 2: lost
    tm.create_modify((1, 10), object_id=a.object_id, location=(6.0, 6.0, 0.0))  # seq 3: lost
    net.run_for(0.01)
    del net.links[link]
    tm.create_modify((1, 10), location=(9.0, 9.0, 0.0))  # seq 4
    net.run_for(2.0)
    # seq 2 is gone everywhere (superseded by 3); the chain 3 -> 4 proves it
    assert p.holes() == {}
    assert converged(tm, p)


def test_holes_repaired_and_players_converge_under_loss_duplication_and_reordering() -> None:
    net = SimNet(faults=FaultSpec(loss=0.3, duplicate=0.1, reorder=0.3, jitter=0.01, seed=7))
    tm = make(net)
    ps = [player(net, h, auto_fire=True, max_missiles=8) for h in (10, 11, 12)]
    for _ in range(30):
        tm.create_random_object()
    net.run(300)
    assert tm.craters >= 10  # some detonations were lost on the way, by design
    assert converged(tm, *ps)


def test_sequence_numbers_wrap_from_65535_to_0_live_and_for_a_late_joiner() -> None:
    net = SimNet()
    tm = make(net)
    live = player(net, 10)
    net.run(1.0)
    owner = (1, 10)
    tm.matrix.add_host(owner).head = 65530  # type: ignore[union-attr]  # as if 65530 changes came before
    for i in range(12):
        tm.create_modify(owner, location=(float(i), 0.0, 0.0))
        net.run_for(0.01)
    numbers = [r["sequence"]["number"] for r in tm.matrix.to_json()["hosts"][0]["records"]]
    assert numbers == [6, 5, 4, 3, 2, 1, 0, 65535, 65534, 65533, 65532, 65531]  # newest first
    late = player(net, 20)
    net.run_for(2.0)
    assert converged(tm, live, late)
    assert live.sync[owner].head == 65542 and live.holes() == {}


def test_window_policy_refreshes_a_record_about_to_leave_the_16_bit_window() -> None:
    net = SimNet()
    tm = make(net)
    p = player(net, 10)
    net.run(1.0)
    owner = (1, 10)
    old = tm.create_modify(owner, location=(1.0, 1.0, 0.0))
    assert old is not None and old.seq == 1
    tm.matrix.hosts[owner].head = 61439  # as if 61438 changes of other objects came in between
    tm.create_modify(owner, location=(2.0, 2.0, 0.0))  # seq 61440: object 1 would fall out
    refreshed = tm.matrix.get(owner, old.object_id)
    assert refreshed is not None and refreshed.seq == 61441 and refreshed.location == old.location
    assert tm.stats.pdus_out["refresh"] == 1
    # the jump of 61439 is more than a receiver can take as "newer" (4095): the next Reply ID tells
    # the player it lost track, and it starts the host afresh
    net.run_for(12.0)
    got = p.matrix.get(owner, old.object_id)
    assert converged(tm, p) and got is not None and got.canonical() == refreshed.canonical()


def test_object_ids_reuse_the_oldest_tombstone_then_refuse_when_full() -> None:
    tm = TerrainManager(ManagerConfig(*TM), wall=wall)
    owner = (1, 10)
    tm.matrix.max_records = 3
    ids = [tm.create_modify(owner).object_id for _ in range(3)]  # type: ignore[union-attr]
    assert ids == [1, 2, 3]
    assert tm.create_modify(owner) is None
    assert tm.stats.drops["object_ids_exhausted"] == 1
    tm.delete(owner, 2)
    tm.delete(owner, 1)
    reused = tm.create_modify(owner)
    assert reused is not None and reused.object_id == 2  # deleted first, so the oldest tombstone
    assert not reused.deleted


def _tm_changes(seed: int, n: int) -> tuple[TerrainManager, list[bytes]]:
    tm = TerrainManager(ManagerConfig(*TM, bundle=False), wall=lambda: 0.0)
    rng = random.Random(seed)
    for _ in range(n):
        owner = (1, rng.choice([10, 11]))
        live = [r for r in tm.matrix.visible() if r.owner == owner]
        if live and rng.random() < 0.3:
            tm.delete(owner, rng.choice(live).object_id)
        elif live and rng.random() < 0.4:
            tm.create_modify(
                owner, object_id=rng.choice(live).object_id, appearance=rng.choice([2, 4, 6])
            )
        else:
            tm.create_modify(owner, location=(rng.random() * 1e4, rng.random() * 1e4, 0.0))
    return tm, [d for d, _ in tm.datagrams_to_send(0.0)]


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 40), data=st.data())
def test_any_permutation_and_duplication_of_the_same_pdus_gives_the_same_matrix(
    seed: int, n: int, data: st.DataObject
) -> None:
    tm, datagrams = _tm_changes(seed, n)
    order = data.draw(st.permutations(datagrams))
    dups = data.draw(st.lists(st.sampled_from(datagrams), max_size=len(datagrams)))
    p = Player(PlayerConfig(1, 20, TM, terrain_manager_addr=TM_ADDR), wall=wall)
    for d in list(order) + dups:
        p.receive_datagram(d, TM_ADDR, 0.0)
    assert p.matrix.to_json() == tm.matrix.to_json()


def test_reply_object_pages_fit_the_mtu_and_a_lost_page_is_asked_for_again() -> None:
    net = SimNet()
    tm = make(net)
    for _ in range(200):
        tm.create_modify((1, 30), location=(1.0, 2.0, 0.0))
    net.run(0.1)
    p = player(net, 10)
    sizes: list[int] = []
    dropped = {"n": 0}

    def tap(now: float, src: tuple[str, int], dst: tuple[str, int], data: bytes) -> None:
        sizes.append(len(data))

    net.tap = tap
    # lose the 3rd datagram the terrain manager sends to the player (a Reply Object page)
    seen = {"n": 0}

    def drop(now: float, src: tuple[str, int], dst: tuple[str, int], data: bytes) -> bool:
        if src == TM_ADDR and dst[0] == "127.0.0.10":
            seen["n"] += 1
            if seen["n"] == 3:
                dropped["n"] += 1
                return True
        return False

    net.drop = drop
    net.run_for(5.0)
    assert dropped["n"] == 1 and net.dropped == 1
    assert max(sizes) <= 1472
    assert converged(tm, p)
    assert p.stats.pdus_out["request_object"] >= 2  # the first reply, then the lost page again


def test_the_thesis_out_of_order_example_through_a_player() -> None:
    p = Player(PlayerConfig(1, 20, TM, terrain_manager_addr=TM_ADDR), wall=wall)
    from dynfx.dis import SequenceRecord

    h = Header(exercise_id=1)
    cm = CreateModify(SequenceRecord(1, 10, 4), 7, 1, 1, (5.0, 5.0, 0.0))
    dl = Deletion(SequenceRecord(1, 10, 5), 7, (5.0, 5.0, 0.0))
    p.receive_datagram(encode_pdu(dl, h), TM_ADDR, 0.0)
    p.receive_datagram(encode_pdu(cm, h), TM_ADDR, 0.0)
    rec = p.matrix.get((1, 10), 7)
    assert rec is not None and rec.deleted
    assert list(p.matrix.visible()) == []


def test_detonation_results_decide_craters_and_impacts() -> None:
    tm = TerrainManager(ManagerConfig(*TM), wall=wall)
    building = tm.create_random_object()
    assert building is not None
    at = tm.frame.point_to_ecef((building.location[0] + 1, building.location[1], 0.0))
    for result, n_craters in [(3, 1), (4, 2), (6, 2), (25, 2)]:
        det = Detonation(firing_entity_id=(1, 10, 1), location=at, detonation_result=result)
        tm.receive_datagram(encode_pdu(det, Header()), ("127.0.0.10", 3000), 0.0)
        assert tm.craters == n_craters
    det = Detonation(firing_entity_id=(1, 10, 1), location=at, detonation_result=1)
    tm.receive_datagram(encode_pdu(det, Header()), ("127.0.0.10", 3000), 0.0)
    hit = tm.matrix.get(building.owner, building.object_id)
    assert hit is not None and hit.appearance == 2  # intact -> damaged
    crater = next(r for r in tm.matrix.visible() if r.object_type == 1)
    assert crater.owner == (1, 10) and crater.height[0] < 0
    out = [it for d, _ in tm.datagrams_to_send(0.0) for it in decode_datagram(d)]
    assert sum(type(it.pdu) is CreateModify for it in out) == 4  # type: ignore[union-attr]  # building, 2 craters, hit


def test_missiles_fly_one_at_a_time_fire_es_detonation_and_others_see_them() -> None:
    net = SimNet()
    tm = make(net)
    shots: list[int] = []

    def aim(
        rng: random.Random, launcher: tuple[float, float, float], shot: int
    ) -> tuple[object, object]:
        shots.append(shot)
        return ((4000.0, 6000.0, 1.0), (1, 99, 7)) if shot == 0 else (None, None)

    shooter = player(net, 10, auto_fire=True, max_missiles=2, aim=aim)
    watcher = player(net, 11)
    seen: list[object] = []

    def tap(now: float, src: tuple[str, int], dst: tuple[str, int], data: bytes) -> None:
        if dst[0] == "127.0.0.11":
            seen.extend(getattr(it, "pdu", None) for it in decode_datagram(data))

    net.tap = tap
    net.run(1.5)
    assert shooter.flight is not None and shooter.fire(net.now) is None  # one at a time
    in_flight = [
        eid for eid, _, kind in watcher.entities.positions(net.now, watcher.frame) if kind == 2
    ]
    assert in_flight == [(1, 10, 2)]  # the watcher dead-reckons the missile between PDUs
    net.run(120)
    dets = [p for p in seen if type(p) is Detonation]
    assert shots == [0, 1] and len(dets) == 2
    first = dets[0]
    assert first.target_entity_id == (1, 99, 7) and first.detonation_result == 1  # entity impact
    landed = tm.frame.point_from_ecef(first.location)
    assert abs(landed[0] - 4000.0) < 1e-6 and abs(landed[1] - 6000.0) < 1e-6
    assert dets[1].detonation_result == 3 and tm.craters == 1  # only the ground impact craters
    assert [
        eid for eid, _, kind in watcher.entities.positions(net.now, watcher.frame) if kind == 2
    ] == []


def test_point_object_state_announces_craters_to_standard_dis_simulators() -> None:
    from dynfx.dis import PointObjectState

    tm = TerrainManager(ManagerConfig(*TM, point_objects=True), wall=wall)
    at = tm.frame.point_to_ecef((100.0, 200.0, 0.0))
    tm.receive_datagram(
        encode_pdu(Detonation(firing_entity_id=(1, 10, 1), location=at), Header()),
        ("127.0.0.10", 3000),
        0.0,
    )
    pdus = [it.pdu for d, _ in tm.datagrams_to_send(0.0) for it in decode_datagram(d)]  # type: ignore[union-attr]
    pos = [p for p in pdus if type(p) is PointObjectState]
    assert len(pos) == 1 and pos[0].object_id == (1, 10, 1) and pos[0].location == at
    crater = tm.matrix.get((1, 10), 1)
    assert crater is not None
    diameter = round(crater.length[1] * 2)
    assert pos[0].specific_appearance & 0xFF == diameter and pos[
        0
    ].specific_appearance >> 8 == round(-crater.height[0] * 100)
    p = Player(PlayerConfig(1, 20, TM, terrain_manager_addr=TM_ADDR), wall=wall)
    p.receive_datagram(encode_pdu(pos[0], Header()), TM_ADDR, 0.0)  # ignored, not dropped
    assert len(p.matrix) == 0 and not p.stats.drops


@settings(
    max_examples=12 if __import__("os").environ.get("DYNFX_FULL") != "1" else 100, deadline=None
)
@given(
    seed=st.integers(0, 2**31),
    loss=st.floats(0.0, 0.45),
    duplicate=st.floats(0.0, 0.3),
    reorder=st.floats(0.0, 0.5),
)
def test_players_converge_for_any_faults(
    seed: int, loss: float, duplicate: float, reorder: float
) -> None:
    faults = FaultSpec(loss=loss, duplicate=duplicate, reorder=reorder, jitter=0.02, seed=seed)
    net = SimNet(faults=faults)
    tm = make(net)
    ps = [player(net, h, auto_fire=True, max_missiles=3) for h in (10, 11)]
    rng = random.Random(seed)
    for _ in range(20):
        net.run_for(rng.uniform(0.0, 2.0))
        if rng.random() < 0.5:
            tm.create_random_object()
        else:
            tm.delete_newest_object()
    late = player(net, 12)
    net.run_for(150.0)
    assert converged(tm, *ps, late)


def test_receivers_dead_reckon_a_missile_onto_its_true_flight() -> None:
    from dynfx.dis import EntityState
    from dynfx.terrain.entities import extrapolate

    shooter = Player(PlayerConfig(1, 10, TM, seed=3, auto_fire=True), wall=wall)
    shooter.handle_timer(0.0)  # joins, fires at once
    flight = shooter.flight
    assert flight is not None
    es = [
        it.pdu  # type: ignore[union-attr]
        for d, _ in shooter.datagrams_to_send(0.0)
        for it in decode_datagram(d)
        if type(getattr(it, "pdu", None)) is EntityState and it.pdu.entity_id[2] == flight.number  # type: ignore[union-attr]
    ]
    assert len(es) == 1 and es[0].dead_reckoning.algorithm == 5  # FVW: gravity as acceleration
    for dt in (0.5, 1.0, flight.duration * 0.9):
        got = shooter.frame.point_from_ecef(extrapolate(es[0], dt))
        want = flight.position(dt)
        assert max(abs(a - b) for a, b in zip(got, want, strict=True)) < 0.01  # metres


def test_reply_id_pages_each_lead_with_the_terrain_manager_and_fit_the_mtu() -> None:
    from dynfx.dis import ReplyId, RequestId

    tm = TerrainManager(ManagerConfig(*TM, max_datagram=200), wall=wall)
    for h in range(60):
        tm.create_modify((2, h))
    tm.datagrams_to_send(0.0)
    tm.receive_datagram(encode_pdu(RequestId(), Header()), ("127.0.0.10", 3000), 0.0)
    out = tm.datagrams_to_send(0.0)
    pages = [it.pdu for d, _ in out for it in decode_datagram(d)]  # type: ignore[union-attr]
    assert all(type(p) is ReplyId for p in pages) and len(pages) > 1
    assert all(len(d) <= 200 for d, _ in out)
    assert all(p.entries[0].owner == TM for p in pages)
    listed = {e.owner for p in pages for e in p.entries[1:]}
    assert listed == {(2, h) for h in range(60)}


def test_through_a_relay_hub_dropping_30_duplicating_10_reordering_30_percent() -> None:
    from dynfx.netsim.simnet import Hub, via

    for seed in range(25 if __import__("os").environ.get("DYNFX_FULL") != "1" else 200):
        net = SimNet()
        hub_a = ("127.0.0.100", 4000)
        members = [TM_ADDR] + [(f"127.0.0.{h}", 3000) for h in (10, 11, 12)]
        net.add(hub_a, Hub(members, FaultSpec(loss=0.3, duplicate=0.1, reorder=0.3, seed=seed)))
        tm = TerrainManager(ManagerConfig(*TM), wall=lambda: net.now)  # noqa: B023
        net.add(TM_ADDR, via(tm, hub_a))
        ps = []
        for h in (10, 11, 12):
            cfg = PlayerConfig(1, h, TM, auto_fire=h < 12, fire_interval=0.2, max_missiles=4,
                               reconcile_interval=0.5, speed=5000.0, seed=h)  # fmt: skip
            ps.append(Player(cfg, wall=lambda: net.now))  # noqa: B023
        for p in ps[:2]:
            net.add((f"127.0.0.{p.host}", 3000), via(p, hub_a))
        net.run(4.0)
        net.add(("127.0.0.12", 3000), via(ps[2], hub_a))  # late
        net.run(15.0)
        assert all(p.tm_addr == hub_a for p in ps)
        assert converged(tm, *ps), f"seed {seed}: {[p.holes() for p in ps]}"
