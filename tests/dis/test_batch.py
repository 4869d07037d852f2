from __future__ import annotations

import struct

import numpy as np

from dynfx.dis import (
    CreateModify,
    Decoded,
    DecodeError,
    EntityState,
    Header,
    ReplyObject,
    SequenceRecord,
    decode_datagram,
    encode_pdu,
)
from dynfx.dis.batch import decode_reply_objects, encode_reply_objects
from dynfx.dis.paging import page_reply_object


def records(n: int) -> list[CreateModify]:
    rng = np.random.default_rng(3)
    return [
        CreateModify(
            SequenceRecord(1, 2, i % 65536),
            i % 65536,
            int(rng.integers(0, 11)),
            int(rng.integers(0, 12)),
            tuple(rng.normal(0, 5000, 3)),
            tuple(rng.normal(0, 1, 3)),
            tuple(sorted(rng.normal(0, 3, 2))),
            tuple(sorted(rng.normal(0, 3, 2))),
            tuple(sorted(rng.normal(0, 3, 2))),
            int(rng.integers(0, 7)),
        )  # fmt: skip
        for i in range(n)
    ]


def test_batch_agrees_with_the_object_decoder() -> None:
    recs = records(100)
    grams = [encode_pdu(p) for p in page_reply_object(recs)]
    grams.append(
        encode_pdu(EntityState((1, 1, 1))) + encode_pdu(ReplyObject(tuple(recs[:3])))
    )  # a bundle
    arrays = decode_reply_objects(grams)
    objs = [
        r
        for g in grams
        for it in decode_datagram(g)
        if isinstance(it, Decoded) and isinstance(it.pdu, ReplyObject)
        for r in it.pdu.records
    ]
    assert len(arrays) == len(objs) == 103 and arrays.errors == []
    for i in (0, 17, 18, 99, 102):
        r = objs[i]
        assert (arrays.site[i], arrays.host[i], arrays.number[i]) == (
            r.sequence.site,
            r.sequence.host,
            r.sequence.number,
        )
        assert (arrays.object_id[i], arrays.object_type[i], arrays.object_material[i], arrays.appearance[i]) == (
            r.object_id, r.object_type, r.object_material, r.appearance)  # fmt: skip
        assert arrays.location[i].tolist() == list(r.location)
        assert arrays.orientation[i].tolist() == list(r.orientation)
        assert arrays.height[i].tolist() == list(r.height) and arrays.width[i].tolist() == list(
            r.width
        )
    assert arrays.location.dtype == np.float64 and arrays.location.dtype.byteorder in "=|<"
    # the arrays are views of one native copy: editing them changes what is encoded
    arrays.appearance[:] = 0
    again = decode_reply_objects(encode_reply_objects(arrays))
    assert (
        again.appearance.tolist() == [0] * 103
        and again.location.tolist() == arrays.location.tolist()
    )


def test_batch_skips_bad_pdus_and_counts_them() -> None:
    good = encode_pdu(ReplyObject(tuple(records(2))))
    bad = bytearray(good)
    struct.pack_into(">H", bad, 14, 7)
    arrays = decode_reply_objects([good, bytes(bad), good[:50], b"\x01"])
    # the same errors, worded the same, as the object decoder gives
    assert len(arrays) == 2 and sorted(e.kind for e in arrays.errors) == [
        "count",
        "short",
        "truncated",
    ]
    expected = [
        e
        for g in (good, bytes(bad), good[:50], b"\x01")
        for e in decode_datagram(g)
        if isinstance(e, DecodeError)
    ]
    assert sorted(map(str, arrays.errors)) == sorted(map(str, expected))


def test_batch_encode_round_trip_and_paging() -> None:
    recs = records(40)
    arrays = decode_reply_objects([encode_pdu(p) for p in page_reply_object(recs)])
    pdus = encode_reply_objects(arrays, max_bytes=1472)
    assert [len(p) for p in pdus] == [16 + 80 * 18, 16 + 80 * 18, 16 + 80 * 4]
    assert pdus == [encode_pdu(p) for p in page_reply_object(recs)]
    assert len(decode_reply_objects([]).location) == 0


def test_equal_pages_fast_path_agrees_with_the_general_path() -> None:
    recs = records(18 * 5)
    grams = [encode_pdu(p) for p in page_reply_object(recs)]  # five full pages back to back
    fast = decode_reply_objects(grams)
    es = encode_pdu(EntityState((1, 1, 1)))
    shifted = decode_reply_objects([es, *grams])  # still equal pages at one stride: a view
    general = decode_reply_objects([*grams[:2], es, *grams[2:]])  # the stride is broken
    assert len(fast) == len(general) == len(shifted) == 90
    assert fast.records.tobytes() == general.records.tobytes() == shifted.records.tobytes()
    assert fast.location[:, 0].tolist() == [r.location[0] for r in recs]
    assert fast.number.tolist() == list(range(90))


def test_batch_create_modify_encoder_writes_what_the_object_encoder_writes() -> None:
    from dynfx.dis.batch import CREATE_MODIFY_SIZE, RecordArrays, encode_create_modifies

    cms = [
        CreateModify(
            SequenceRecord(1, 10 + i, 65535 - i),
            i + 1,
            1 + i % 5,
            2,
            (1.5 * i, -2.25, 1e6 + i),
            (0.5, 0.25, -0.125),
            (-1.5, 0.0),
            (-3.0, 3.0),
            (-2.0, 2.5),
            i % 7,
        )  # fmt: skip
        for i in range(40)
    ]
    stamps = np.arange(40, dtype=np.uint32) * 1000 + 7
    arrays = decode_reply_objects([encode_pdu(ReplyObject(tuple(cms)), Header())])
    got = encode_create_modifies(RecordArrays(arrays.records), stamps, 7, 3)
    want = b"".join(
        encode_pdu(cm, Header(protocol_version=7, exercise_id=3, timestamp=int(t)))
        for cm, t in zip(cms, stamps, strict=True)
    )
    assert len(got) == 40 * CREATE_MODIFY_SIZE
    assert got == want
