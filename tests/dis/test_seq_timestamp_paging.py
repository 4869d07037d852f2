from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from dynfx.dis import (
    CreateModify,
    FieldError,
    ReplyId,
    RequestId,
    SequenceRecord,
    decode_datagram,
    encode_pdu,
)
from dynfx.dis.paging import (
    entries_per_pdu,
    page_reply_object,
    page_sequence_records,
    records_per_pdu,
)
from dynfx.dis.seq import AHEAD, MODULUS, WINDOW, back_from, unwrap, wire
from dynfx.dis.timestamp import SECONDS_PER_UNIT, elapsed, from_clock, from_dis, to_dis


def test_unwrap_across_65535_to_0() -> None:
    assert unwrap(0, 65535) == 65536
    assert unwrap(3, 65534) == 65539
    assert unwrap(65535, 65536) == 65535  # a reordered older one
    assert unwrap(65530, 65540) == 65530
    assert wire(65536) == 0 and wire(65537) == 1 and wire(65535) == 65535


def test_unwrap_keeps_the_whole_window_behind_the_head() -> None:
    head = 70000
    for back in (0, 1, 32767, 32768, 50000, 61439):
        assert unwrap(wire(head - back), head) == head - back
    assert unwrap(wire(head + 100), head) == head + 100
    assert unwrap(wire(head + 4095), head) == head + 4095
    assert unwrap(wire(head + 4096), head) == head + 4096 - 65536  # too far ahead: behind


@given(head=st.integers(0, 10 * MODULUS), offset=st.integers(-WINDOW, AHEAD - 1))
def test_unwrap_inverts_wire_over_the_window_and_what_may_lie_ahead(head: int, offset: int) -> None:
    assert WINDOW + AHEAD == MODULUS - 1  # the window and the lookahead share the 16 bits
    assert unwrap(wire(head + offset), head) == head + offset


def test_back_from_is_the_serial_interval_start() -> None:
    assert back_from(2, 65530, 65538) == 65530
    assert back_from(10, 1, 10) == 1
    assert back_from(5, 5, 70000) == 70000


def test_timestamps_relative_and_absolute() -> None:
    assert to_dis(0.0) == 0 and to_dis(0.0, absolute=True) == 1
    ts = to_dis(1800.0, absolute=True)
    assert ts == (1 << 31) | 1
    assert from_dis(ts) == (1800.0, True)
    for s in (0.001, 12.5, 1234.567891, 3599.999):
        for absolute in (False, True):
            back, flag = from_dis(to_dis(s, absolute))
            assert flag is absolute and abs(back - s) <= SECONDS_PER_UNIT / 2 + 1e-12
    assert to_dis(3599.9999999) == ((1 << 31) - 1) << 1  # never rolls over into bit 32
    assert from_clock(7200.0 + 60.0) == to_dis(60.0)
    assert elapsed(to_dis(3590.0), to_dis(10.0)) == pytest.approx(20.0, abs=1e-5)
    for bad in (-0.1, 3600.0, float("nan")):
        with pytest.raises(FieldError):
            to_dis(bad)


def _cm(i: int) -> CreateModify:
    return CreateModify(SequenceRecord(1, 2, i % 65536), i % 65536, 1, 1, (float(i), 0.0, 0.0))


@pytest.mark.parametrize("max_bytes", [96, 1472, 8192])
@pytest.mark.parametrize("n", [0, 1, 18, 19, 100])
def test_reply_object_pages_fit_and_keep_order(max_bytes: int, n: int) -> None:
    records = [_cm(i) for i in range(n)]
    pages = page_reply_object(records, max_bytes=max_bytes)
    assert [r for p in pages for r in p.records] == records
    for p in pages:
        data = encode_pdu(p)
        assert len(data) <= max_bytes
        assert decode_datagram(data)[0].pdu == p  # type: ignore[union-attr]
    per = records_per_pdu(max_bytes)
    assert len(pages) == max(1, -(-n // per))
    assert all(len(p.records) == per for p in pages[:-1])  # every page but the last is full


def test_page_sizes_for_the_default_datagram() -> None:
    assert records_per_pdu() == 18 and 16 + 80 * 18 <= 1472 < 16 + 80 * 19
    assert entries_per_pdu() == 182 and 16 + 8 * 182 <= 1472 < 16 + 8 * 183


@pytest.mark.parametrize("kind", [RequestId, ReplyId])
def test_sequence_record_pages(kind: type) -> None:
    entries = [SequenceRecord(1, h, h) for h in range(500)]
    pages = page_sequence_records(entries, kind=kind)
    assert all(type(p) is kind for p in pages) and len(pages) == 3
    assert [e for p in pages for e in p.entries] == entries
    assert all(len(encode_pdu(p)) <= 1472 for p in pages)
    assert page_sequence_records([], kind=kind) == [kind(())]


def test_max_bytes_too_small_is_local_misuse() -> None:
    with pytest.raises(FieldError):
        page_reply_object([_cm(1)], max_bytes=95)
    with pytest.raises(FieldError):
        page_sequence_records([], max_bytes=23)
