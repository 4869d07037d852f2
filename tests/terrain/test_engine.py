"""What both engines share: DIS timestamps from the wall clock they are given, one per batch."""

from __future__ import annotations

from collections.abc import Sequence

import pytest

from dynfx.dis import Detonation, Header, RequestId, decode_datagram, encode_pdu
from dynfx.dis.timestamp import from_clock
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.player import Player, PlayerConfig

TM = (1, 1)
WALL = 1_700_000_000.123456  # a reading whose timestamp rounds up (truncating would differ)


def _headers(out: Sequence[tuple[bytes, object]]) -> list[Header]:
    return [it.header for d, _ in out for it in decode_datagram(d)]  # type: ignore[union-attr]


def test_the_wall_reading_is_past_the_half_unit_so_the_test_tells_rounding_from_truncation() -> (
    None
):
    units = (WALL % 3600.0) * (1 << 31) / 3600.0
    assert units % 1.0 > 0.5
    assert from_clock(WALL) == (int(units) + 1) << 1


def test_terrain_manager_timestamps_are_dis_timestamps_of_its_wall_clock() -> None:
    clock = {"t": WALL}
    tm = TerrainManager(ManagerConfig(*TM), wall=lambda: clock["t"])
    rec = tm.create_modify((1, 10), location=(1.0, 2.0, 0.0))
    assert rec is not None and rec.time == from_clock(WALL)  # Request Object time bounds use it
    out = tm.datagrams_to_send(0.0)
    assert [h.timestamp for h in _headers(out)] == [from_clock(WALL)]
    # a reply is stamped when it is encoded, from the clock at that moment
    clock["t"] = WALL + 61.25
    tm.receive_datagram(encode_pdu(RequestId(), Header()), ("127.0.0.10", 3000), 1.0)
    assert [h.timestamp for h in _headers(tm.datagrams_to_send(1.0))] == [from_clock(WALL + 61.25)]


def test_player_timestamps_are_dis_timestamps_of_its_wall_clock() -> None:
    p = Player(PlayerConfig(1, 10, TM, auto_fire=True), wall=lambda: WALL + 3600.0 * 5)
    p.handle_timer(0.0)  # joins: Request ID, heartbeat, the first missile
    stamps = {h.timestamp for h in _headers(p.datagrams_to_send(0.0))}
    assert stamps == {from_clock(WALL)}  # the same time past the hour


def test_the_engines_read_the_wall_clock_they_are_given_and_no_other(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def no_system_clock() -> float:
        raise AssertionError("an engine read time.time()")

    monkeypatch.setattr("time.time", no_system_clock)
    reads = []

    def wall() -> float:
        reads.append(1)
        return 100.0

    tm = TerrainManager(ManagerConfig(*TM), wall=wall)
    det = Detonation(firing_entity_id=(1, 10, 1), location=tm.frame.point_to_ecef((5.0, 5.0, 0.0)))
    tm.receive_datagram(encode_pdu(det, Header()), ("127.0.0.10", 3000), 0.0)
    out = tm.datagrams_to_send(0.0)
    assert reads and {h.timestamp for h in _headers(out)} == {from_clock(100.0)}
    player = Player(PlayerConfig(1, 10, TM, auto_fire=True), wall=wall)
    player.handle_timer(0.0)  # joins and fires: every PDU stamped from the given clock
    assert {h.timestamp for h in _headers(player.datagrams_to_send(0.0))} == {from_clock(100.0)}
    with pytest.raises(TypeError):
        TerrainManager(ManagerConfig(*TM))  # type: ignore[call-arg]  # no default clock
    with pytest.raises(TypeError):
        Player(PlayerConfig(1, 10, TM))  # type: ignore[call-arg]
