"""Replay engine on a fake clock: recorded spacing scaled by speed, bounded loops, exercise IDs
rewritten in every PDU of a bundle and nowhere else."""

from __future__ import annotations

from pathlib import Path

import pytest

from dynfx.dis import EntityState, Header, encode_bundle, encode_pdu
from dynfx.dis.pcap import read_capture
from dynfx.dis.replay import Replay, rewrite_exercise, schedule, split_pdus

ES = encode_pdu(EntityState((1, 2, 3)), Header(exercise_id=1))


def drain(r: Replay) -> list[tuple[float, bytes]]:
    """(due time, payload) of everything the replay sends, stepping the fake clock to each timer."""
    out = []
    while (t := r.next_timer()) is not None:
        out += [(t, p) for p in r.datagrams_to_send(t)]
    return out


def test_real_capture_spacing_is_scaled_by_speed(shared_data: Path) -> None:
    cap = read_capture((shared_data / "dis" / "kdis_vrforces310_log1_dis5.pcap").read_bytes())
    times = [d.time for d in cap.datagrams]
    payloads = [d.payload for d in cap.datagrams]
    sent = drain(Replay(schedule(times, payloads, speed=4.0), start=100.0))
    assert [p for _, p in sent] == payloads
    for (t, _), recorded in zip(sent, times, strict=True):
        assert t - 100.0 == pytest.approx((recorded - times[0]) / 4.0, abs=1e-9)


def test_loops_and_duration_bound_the_replay() -> None:
    plan = schedule([0.0, 1.0, 2.0], [b"a", b"b", b"c"])
    assert [t for t, _ in drain(Replay(plan, 0.0, loops=2))] == [0, 1, 2, 3, 4, 5]
    cut = drain(Replay(plan, 0.0, loops=None, duration=4.5))
    assert [p for _, p in cut] == [b"a", b"b", b"c", b"a", b"b"]
    assert drain(Replay((), 0.0)) == []


def test_times_going_backwards_never_give_negative_spacing() -> None:
    plan = schedule([5.0, 4.0, 6.0], [b"a", b"b", b"c"], speed=2.0)
    assert [t for t, _ in plan] == [0.0, 0.0, 0.5]


def test_exercise_rewrite_touches_every_header_of_a_bundle_only() -> None:
    bundle = encode_bundle([(EntityState((1, 2, 3)), Header(exercise_id=1))] * 2) + b"\x00junk"
    out = rewrite_exercise(bundle, 9)
    assert out[1] == 9 and out[len(ES) + 1] == 9
    assert out[:1] + out[2 : len(ES) + 1] + out[len(ES) + 2 :] == (
        bundle[:1] + bundle[2 : len(ES) + 1] + bundle[len(ES) + 2 :]
    )
    with pytest.raises(ValueError, match="256"):
        rewrite_exercise(bundle, 256)


def test_raw_stream_splits_on_length_fields_and_keeps_a_bad_tail() -> None:
    assert split_pdus(ES + ES + b"\x01\x02") == [ES, ES, b"\x01\x02"]
