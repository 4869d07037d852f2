"""Filters: only the terrain manager speaks for the terrain; exercise IDs; bounded tables."""

from __future__ import annotations

import os
import random

from dynfx.dis import (
    CreateModify,
    Deletion,
    Detonation,
    EntityState,
    Header,
    ReplyId,
    ReplyObject,
    RequestId,
    RequestObject,
    SequenceRecord,
    encode_pdu,
)
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.player import Player, PlayerConfig

TM = (1, 1)
TM_ADDR = ("127.0.0.1", 3000)
EVIL = ("127.0.0.66", 3000)
H = Header(exercise_id=1)


def wall() -> float:
    """A fixed wall clock: the DIS timestamps do not matter here."""
    return 0.0


def _forged() -> list[bytes]:
    cm = CreateModify(SequenceRecord(1, 10, 1), 1, 1, 1, (5.0, 5.0, 0.0))
    return [
        encode_pdu(cm, H),
        encode_pdu(Deletion(SequenceRecord(1, 10, 2), 1, (5.0, 5.0, 0.0)), H),
        encode_pdu(ReplyId(entries=(SequenceRecord(1, 10, 9),)), H),
        encode_pdu(ReplyObject(records=(cm,)), H),
    ]


def test_player_drops_and_counts_terrain_pdus_from_anyone_but_the_terrain_manager() -> None:
    p = Player(PlayerConfig(1, 20, TM, terrain_manager_addr=TM_ADDR), wall=wall)
    for d in _forged():
        p.receive_datagram(d, EVIL, 0.0)
    assert p.stats.drops["not_terrain_manager"] == 4
    assert len(p.matrix) == 0 and p.sync == {}
    for d in _forged()[:1]:
        p.receive_datagram(d, TM_ADDR, 0.0)
    assert len(p.matrix) == 1


def test_player_learns_the_terrain_manager_only_from_its_own_reply_id_entry() -> None:
    p = Player(PlayerConfig(1, 20, TM), wall=wall)
    for d in _forged():  # an impostor whose Reply ID does not lead with the terrain manager
        p.receive_datagram(d, EVIL, 0.0)
    assert p.tm_addr is None and p.stats.drops["not_terrain_manager"] == 4
    real = ReplyId(entries=(SequenceRecord(*TM, 0), SequenceRecord(1, 10, 1)))
    p.receive_datagram(encode_pdu(real, H), TM_ADDR, 0.0)
    assert p.tm_addr == TM_ADDR
    for d in _forged():
        p.receive_datagram(d, EVIL, 0.0)
    assert p.stats.drops["not_terrain_manager"] == 8


def test_terrain_manager_drops_terrain_pdus_it_did_not_send() -> None:
    tm = TerrainManager(ManagerConfig(*TM), wall=wall)
    for d in _forged():
        tm.receive_datagram(d, EVIL, 0.0)
    assert tm.stats.drops["not_terrain_manager"] == 4
    assert len(tm.matrix) == 0


def test_other_exercise_ids_are_ignored() -> None:
    tm = TerrainManager(ManagerConfig(*TM, exercise_id=3), wall=wall)
    det = Detonation(
        firing_entity_id=(1, 10, 1), location=tm.frame.point_to_ecef((10.0, 10.0, 0.0))
    )
    tm.receive_datagram(encode_pdu(det, Header(exercise_id=4)), EVIL, 0.0)
    tm.receive_datagram(encode_pdu(RequestId(), Header(exercise_id=1)), EVIL, 0.0)
    assert tm.stats.drops["other_exercise"] == 2
    assert tm.craters == 0 and tm.datagrams_to_send(0.0) == []
    tm.receive_datagram(encode_pdu(det, Header(exercise_id=3)), EVIL, 0.0)
    assert tm.craters == 1


def test_a_flood_of_invented_hosts_and_requests_leaves_memory_bounded() -> None:
    n = 20_000 if os.environ.get("DYNFX_FULL") == "1" else 4_000
    cfg = ManagerConfig(*TM, max_hosts=64, max_requesters=32, max_jobs=16)
    tm = TerrainManager(cfg, wall=wall)
    rng = random.Random(1)
    for i in range(n):
        src = (f"127.0.{(i >> 8) & 255}.{i & 255}", 3000 + i % 7)
        det = Detonation(
            firing_entity_id=(rng.randrange(65536), rng.randrange(65536), 1),
            location=tm.frame.point_to_ecef((rng.random() * 1e4, rng.random() * 1e4, 0.0)),
        )
        tm.receive_datagram(encode_pdu(det, H), src, 0.0)
        tm.receive_datagram(
            encode_pdu(RequestId(entries=(SequenceRecord(i % 65536, 1, 1),)), H), src, 0.0
        )
        ro = RequestObject(SequenceRecord(1, rng.randrange(65536), 1), SequenceRecord(1, 1, 5))
        tm.receive_datagram(encode_pdu(ro, H), src, 0.0)
        es = EntityState(entity_id=(rng.randrange(65536), 2, i % 65536))
        tm.receive_datagram(encode_pdu(es, H), src, 0.0)
        tm.receive_datagram(os.urandom(rng.randrange(1, 200)), src, 0.0)  # garbage never raises
    assert len(tm.matrix.hosts) <= 64
    assert tm.replies.requesters <= 32 and tm.replies.jobs <= 16
    assert len(tm.entities) <= tm.entities.limit
    assert tm.stats.drops["host_table_full"] > 0
    assert tm.stats.drops["request_queue_full"] + tm.stats.drops["requester_table_full"] > 0
    assert tm.stats.drops["decode_error"] > 0
    # replies are paced: one datagrams_to_send call releases at most the burst allowance
    out = tm.datagrams_to_send(0.0)
    assert sum(len(d) for d, _ in out) <= cfg.reply_burst * 4 + 1472


def test_replies_to_one_requester_are_rate_limited() -> None:
    cfg = ManagerConfig(*TM, reply_rate=50_000.0, reply_burst=10_000.0)
    tm = TerrainManager(cfg, wall=wall)
    for _ in range(2000):
        tm.create_modify((1, 10))
    tm.datagrams_to_send(0.0)
    ro = RequestObject(SequenceRecord(1, 10, 1), SequenceRecord(1, 10, 2000))
    tm.receive_datagram(encode_pdu(ro, H), EVIL, 0.0)
    sent = 0
    t = 0.0
    while t < 1.0:
        sent += sum(len(d) for d, _ in tm.datagrams_to_send(t))
        nt = tm.next_timer()
        assert nt is not None and nt > t  # a deadline, not a busy loop
        t = nt
    assert sent <= cfg.reply_burst + cfg.reply_rate * 1.0 + 1472
    assert tm.pending_replies > 0


def test_player_survives_garbage_and_bounds_its_entity_table() -> None:
    p = Player(PlayerConfig(1, 20, TM), wall=wall)
    p.entities.limit = 100
    rng = random.Random(2)
    for i in range(3000):
        p.receive_datagram(
            encode_pdu(EntityState(entity_id=(rng.randrange(65536), 1, i)), H), EVIL, 0.0
        )
        p.receive_datagram(os.urandom(rng.randrange(1, 100)), EVIL, 0.0)
        p.receive_datagram(
            encode_pdu(ReplyId(entries=tuple(SequenceRecord(i, j, 1) for j in range(5))), H),
            EVIL,
            0.0,
        )
    assert len(p.entities) == 100 and p.entities.evicted == 2900
    assert p.sync == {}
