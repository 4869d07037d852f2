"""decode . encode = identity for every PDU type (hypothesis), including empty and maximal lists."""

from __future__ import annotations

import itertools
import json
import math
import os
from typing import Any

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dynfx.dis import (
    BurstDescriptor,
    CreateModify,
    DeadReckoning,
    Decoded,
    Deletion,
    Detonation,
    EntityState,
    Fire,
    Header,
    Marking,
    PointObjectState,
    ReplyId,
    ReplyObject,
    RequestId,
    RequestObject,
    SequenceRecord,
    UnknownPdu,
    VariableParameter,
    decode_datagram,
    encode_pdu,
)
from dynfx.dis.destructible import MAX_REPLY_RECORDS, MAX_SEQUENCE_ENTRIES
from dynfx.dis.jsonio import from_json, to_json

EXAMPLES = 1000 if os.environ.get("DYNFX_FULL") == "1" else 60
SETTINGS = settings(
    max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)

u8 = st.integers(0, 0xFF)
u16 = st.integers(0, 0xFFFF)
u32 = st.integers(0, 0xFFFFFFFF)


def f32(nan: bool = False) -> st.SearchStrategy[float]:
    return st.floats(width=32, allow_nan=nan)


def f64(nan: bool = False) -> st.SearchStrategy[float]:
    return st.floats(allow_nan=nan)


def vec(s: st.SearchStrategy[float], n: int = 3) -> st.SearchStrategy[tuple[float, ...]]:
    return st.tuples(*([s] * n))


def sized(elem: st.SearchStrategy[Any], maximum: int) -> st.SearchStrategy[tuple[Any, ...]]:
    """Tuples of 0, a few, or exactly ``maximum`` items (a maximal list is built by cycling)."""
    n = st.one_of(st.just(0), st.just(maximum), st.integers(1, 12))
    return st.tuples(n, st.lists(elem, min_size=1, max_size=4)).map(
        lambda t: tuple(itertools.islice(itertools.cycle(t[1]), t[0]))
    )


seq = st.builds(SequenceRecord, u16, u16, u16)
eid = st.tuples(u16, u16, u16)
etype = st.tuples(u8, u8, u16, u8, u8, u8, u8)
vp = st.builds(VariableParameter, u8, st.binary(min_size=15, max_size=15))
burst = st.builds(BurstDescriptor, etype, u16, u16, u16, u16)


def pdus(nan: bool = False) -> st.SearchStrategy[Any]:
    F, D = f32(nan), f64(nan)
    cm = st.builds(
        CreateModify, seq, u16, u16, u16, vec(D), vec(F), vec(F, 2), vec(F, 2), vec(F, 2), u32
    )
    return st.one_of(
        cm,
        st.builds(Deletion, seq, u16, vec(D)),
        st.builds(RequestId, sized(seq, MAX_SEQUENCE_ENTRIES)),
        st.builds(ReplyId, sized(seq, MAX_SEQUENCE_ENTRIES)),
        st.builds(RequestObject, seq, seq, u32, u32, vec(D), vec(D)),
        st.builds(ReplyObject, sized(cm, MAX_REPLY_RECORDS)),
        st.builds(
            EntityState,
            eid,
            u8,
            etype,
            etype,
            vec(F),
            vec(D),
            vec(F),
            u32,
            st.builds(DeadReckoning, u8, st.binary(min_size=15, max_size=15), vec(F), vec(F)),
            st.builds(Marking, u8, st.binary(max_size=11)),
            u32,
            sized(vp, 255),
        ),  # fmt: skip
        st.builds(Fire, eid, eid, eid, eid, u32, vec(D), burst, vec(F), F),
        st.builds(
            Detonation, eid, eid, eid, eid, vec(F), vec(D), burst, vec(F), u8, sized(vp, 255), u16
        ),
        st.builds(
            PointObjectState,
            eid,
            eid,
            u16,
            u8,
            u8,
            st.tuples(u8, u8, u8, u8),
            vec(D),
            vec(F),
            u32,
            u16,
            st.tuples(u16, u16),
            st.tuples(u16, u16),
        ),  # fmt: skip
        st.builds(
            UnknownPdu,
            st.integers(0, 255).filter(lambda t: t not in {1, 2, 3, 43, *range(230, 236)}),
            st.binary(max_size=200),
        ),
    )


headers = st.builds(
    Header,
    protocol_version=st.integers(4, 7),
    exercise_id=u8,
    protocol_family=st.none() | u8,
    timestamp=u32,
    pdu_status=u8,
    padding=u8,
)


@SETTINGS
@given(pdus(), headers)
def test_decode_encode_identity(pdu: Any, header: Header) -> None:
    data = encode_pdu(pdu, header)
    (item,) = decode_datagram(data)
    assert isinstance(item, Decoded), item
    assert item.pdu == pdu and item.offset == 0
    assert item.header.length == len(data) and item.header.timestamp == header.timestamp
    assert item.header.pdu_status == header.pdu_status and item.header.padding == header.padding
    assert encode_pdu(item.pdu, item.header) == data


@SETTINGS
@given(pdus(nan=True), headers)
def test_bytes_survive_even_with_nans(pdu: Any, header: Header) -> None:
    data = encode_pdu(pdu, header)
    (item,) = decode_datagram(data)
    assert isinstance(item, Decoded)
    assert encode_pdu(item.pdu, item.header) == data


@SETTINGS
@given(pdus(), headers)
def test_json_round_trip_is_exact(pdu: Any, header: Header) -> None:
    data = encode_pdu(pdu, header)
    (item,) = decode_datagram(data)
    assert isinstance(item, Decoded)
    text = json.dumps(to_json(item.header, item.pdu))
    h2, p2 = from_json(json.loads(text))
    assert encode_pdu(p2, h2) == data


@SETTINGS
@given(st.lists(st.tuples(pdus(), headers), min_size=1, max_size=5))
def test_bundles_decode_each_pdu(parts: list[tuple[Any, Header]]) -> None:
    blobs = [encode_pdu(p, h) for p, h in parts]
    items = decode_datagram(b"".join(blobs))
    assert len(items) == len(parts)
    off = 0
    for item, (pdu, _), blob in zip(items, parts, blobs, strict=True):
        assert isinstance(item, Decoded) and item.pdu == pdu and item.offset == off
        off += len(blob)


def test_maximal_lists_hit_the_16_bit_length_exactly() -> None:
    r = RequestId((SequenceRecord(1, 2, 3),) * MAX_SEQUENCE_ENTRIES)
    assert len(encode_pdu(r)) == 16 + 8 * 8189 == 65528
    cm = CreateModify(SequenceRecord(1, 2, 3), 1, 1, 1, (0.0, 0.0, 0.0))
    ro = ReplyObject((cm,) * MAX_REPLY_RECORDS)
    data = encode_pdu(ro)
    assert len(data) == 16 + 80 * 818 == 65456
    (item,) = decode_datagram(data)
    assert isinstance(item, Decoded) and item.pdu.count == 818
    assert not math.isnan(item.pdu.records[-1].location[0])
