"""A player's receive rounds in batch (``receive_datagrams``): Reply Object pages decoded in one
step and applied page by page do what the same datagrams do one by one."""

from __future__ import annotations

import random

from dynfx.dis import Header, ReplyObject, encode_pdu
from dynfx.sansio import Addr
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.player import Player, PlayerConfig
from dynfx.terrain.wire import to_create_modify

TM: Addr = ("10.0.0.1", 3000)
ME: Addr = ("10.0.0.99", 3000)


def _manager(n: int) -> TerrainManager:
    tm = TerrainManager(
        ManagerConfig(1, 1, reply_rate=1e12, reply_burst=1e12, total_reply_rate=1e12),
        wall=lambda: 1.7e9,
    )
    rng = random.Random(6)
    for i in range(n):
        tm.create_modify(
            (1, 10 + i % 3), location=(rng.uniform(0, 1e4), rng.uniform(0, 1e4), 0.0),
            orientation=(0.25, 0.0, 0.0), length=(-3.0, 3.0), appearance=1 + i % 6,
        )  # fmt: skip
        if i % 97 == 0:
            tm.delete((1, 10 + i % 3), rng.randint(1, i // 3 + 1))
    tm.datagrams_to_send(0.0)
    return tm


def _catch_up(tm: TerrainManager, batch: bool, lose: int = 0) -> tuple[Player, list[bytes]]:
    """A late joiner catching up with ``tm``; pages numbered ``lose`` (from 1) are lost once."""
    p = Player(PlayerConfig(1, 99, (1, 1), terrain_manager_addr=TM), wall=lambda: 1.7e9)
    now, heard, lost = 0.0, [], False
    odd = encode_pdu(ReplyObject((to_create_modify(next(iter(tm.matrix.records()))),)), Header())
    for _ in range(400):
        p.handle_timer(now)
        for d, _dest in p.datagrams_to_send(now):
            tm.receive_datagram(d, ME, now)
        out = [d for d, dest in tm.datagrams_to_send(now) if dest == ME]
        if len(out) > lose > 0 and not lost:
            del out[lose - 1]
            lost = True
        if out:  # a bundle of two pages, an impostor's page and a stray datagram among them
            out[1:3] = [out[1] + out[2]] if len(out) > 3 else out[1:3]
        heard += out
        rnd = [(d, TM) for d in out] + [(odd, ("10.6.6.6", 3000)), (b"\x06\x01", TM)]
        if batch:
            p.receive_datagrams(rnd, now)
        else:
            for d, a in rnd:
                p.receive_datagram(d, a, now)
        if p.sync and not p.holes():
            break
        now += 0.1
    return p, heard


def test_pages_in_batch_do_what_they_do_one_by_one() -> None:
    tm = _manager(3000)
    for lose in (0, 3):
        one, heard_one = _catch_up(tm, batch=False, lose=lose)
        many, heard_many = _catch_up(tm, batch=True, lose=lose)
        assert heard_many == heard_one
        assert not many.holes() and many.matrix.digest() == tm.matrix.digest()
        assert many.matrix.digest() == one.matrix.digest()
        assert many.stats.to_json() == one.stats.to_json()
        assert list(many.events) == list(one.events)
        assert {k: (s.head, s.resolved.intervals()) for k, s in many.sync.items()} == {
            k: (s.head, s.resolved.intervals()) for k, s in one.sync.items()
        }


def test_a_late_joiner_asks_one_owning_host_at_a_time() -> None:
    tm = _manager(600)
    p, heard = _catch_up(tm, batch=True)
    assert p.stats.pdus_out["request_object"] == 3  # one per owning host, none repeated
    # every page answered the one request outstanding: none was sent twice
    assert len(heard) == len(set(heard))
