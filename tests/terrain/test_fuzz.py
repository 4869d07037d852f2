"""Malformed and hostile datagrams never stop an engine."""

from __future__ import annotations

import os
import random

from dynfx.dis import (
    CreateModify,
    Deletion,
    Detonation,
    EntityState,
    Fire,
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

N = 200_000 if os.environ.get("DYNFX_FULL") == "1" else 20_000
TM_ADDR = ("127.0.0.1", 3000)


def wall() -> float:
    """A fixed wall clock: the DIS timestamps do not matter here."""
    return 0.0


def _seeds() -> list[bytes]:
    h = Header()
    s = SequenceRecord(1, 10, 3)
    cm = CreateModify(s, 4, 1, 1, (1.0, 2.0, 0.0), appearance=1)
    pdus = [
        cm,
        Deletion(s, 4, (1.0, 2.0, 0.0)),
        RequestId(entries=(s,)),
        ReplyId(entries=(SequenceRecord(1, 1, 0), s)),
        RequestObject(SequenceRecord(1, 10, 1), SequenceRecord(1, 10, 9)),
        ReplyObject(records=(cm, cm)),
        Detonation(firing_entity_id=(1, 10, 1), location=(-2.7e6, -4.3e6, 3.8e6)),
        Fire(firing_entity_id=(1, 10, 1)),
        EntityState(entity_id=(1, 10, 2)),
    ]
    return [encode_pdu(p, h) for p in pdus]


def test_mutated_datagrams_never_raise_and_are_counted() -> None:
    rng = random.Random(9)
    seeds = _seeds()
    tm = TerrainManager(ManagerConfig(1, 1), wall=wall)
    p = Player(PlayerConfig(1, 20, (1, 1), terrain_manager_addr=TM_ADDR), wall=wall)
    for i in range(N):
        data = bytearray(rng.choice(seeds))
        for _ in range(rng.randrange(1, 6)):
            op = rng.random()
            if op < 0.6 and data:
                data[rng.randrange(len(data))] = rng.randrange(256)
            elif op < 0.8 and data:
                del data[rng.randrange(len(data)) :]
            else:
                data += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40)))
        if rng.random() < 0.2:
            data = bytearray(rng.choice(seeds)) + data  # a bundle with a bad tail
        tm.receive_datagram(bytes(data), ("127.0.0.9", 3000), float(i))
        p.receive_datagram(bytes(data), TM_ADDR, float(i))
        if i % 500 == 0:
            tm.datagrams_to_send(float(i))
            p.handle_timer(float(i))
            p.datagrams_to_send(float(i))
    assert tm.stats.drops["decode_error"] > 0 and p.stats.drops["decode_error"] > 0
    assert len(tm.matrix.hosts) <= tm.matrix.max_hosts
