"""Bundles and bad input: each problem is a typed, counted error; the other PDUs survive."""

from __future__ import annotations

import struct

import pytest

from dynfx.dis import (
    BurstDescriptor,
    CreateModify,
    DeadReckoning,
    Decoded,
    DecodeError,
    DecodeStats,
    Deletion,
    Detonation,
    EntityState,
    FieldError,
    Fire,
    Header,
    Marking,
    ReplyObject,
    RequestId,
    SequenceRecord,
    UnknownPdu,
    VariableParameter,
    decode_datagram,
    encode_bundle,
    encode_pdu,
)

S = SequenceRecord(1, 2, 3)
CM = CreateModify(S, 5, 1, 1, (1.0, 2.0, 3.0))
DEL = Deletion(S, 5, (1.0, 2.0, 3.0))


def test_header_bytes_for_dis_5_6_7() -> None:
    for v in (5, 6):
        data = encode_pdu(DEL, Header(protocol_version=v, exercise_id=9, timestamp=0xA1B2C3D4))
        assert data[:12] == bytes([v, 9, 231, 0, 0xA1, 0xB2, 0xC3, 0xD4, 0, 48, 0, 0])
    data = encode_pdu(DEL, Header(protocol_version=7, exercise_id=9, timestamp=1, pdu_status=0x25))
    assert data[:12] == bytes([7, 9, 231, 0, 0, 0, 0, 1, 0, 48, 0x25, 0])
    es = encode_pdu(EntityState((1, 1, 1)), Header(protocol_version=7))
    assert es[3] == 1 and es[8:10] == b"\x00\x90"  # family filled from the PDU, length 144
    h = Header(protocol_version=7, protocol_family=0)
    assert encode_pdu(EntityState((1, 1, 1)), h)[3] == 0  # an explicit family is kept


def test_header_validates() -> None:
    for bad in (
        {"protocol_version": 3},
        {"protocol_version": 8},
        {"exercise_id": 256},
        {"timestamp": -1},
    ):
        with pytest.raises(FieldError):
            Header(**bad)  # type: ignore[arg-type]


def test_middle_pdu_bad_others_survive() -> None:
    good1, good2 = encode_pdu(CM), encode_pdu(DEL)
    bad = bytearray(encode_pdu(RequestId((S, S))))
    struct.pack_into(">H", bad, 12, 3)
    stats = DecodeStats()
    items = decode_datagram(good1 + bytes(bad) + good2, stats)
    assert [type(i) for i in items] == [Decoded, DecodeError, Decoded]
    err = items[1]
    assert isinstance(err, DecodeError)
    assert (err.pdu_type, err.offset, err.kind, err.field_offset) == (232, 92, "count", 12)
    assert (
        str(err)
        == "PDU type 232 (request_id) at offset 92: Request ID: count field says 3 entries, the length holds 2"
    )
    assert err.data == bytes(bad)
    assert items[2].offset == 92 + len(bad)  # type: ignore[union-attr]
    assert stats.errors == {"count": 1} and stats.pdus == {"create_modify": 1, "deletion": 1}


@pytest.mark.parametrize(
    ("data", "kind", "text"),
    [
        (b"\x06\x01\xe6", "short", "3 bytes left, shorter than the 12-byte header"),
        (b"", None, None),
        (bytes([9]) + encode_pdu(DEL)[1:], "version", "protocol version 9 is not DIS 4-7"),
        (encode_pdu(DEL)[:8] + b"\x00\x05" + encode_pdu(DEL)[10:], "length", "length field 5 is shorter"),
        (encode_pdu(DEL)[:8] + b"\x00\x64" + encode_pdu(DEL)[10:], "truncated", "length field says 100 bytes, only 48 left"),
        (encode_pdu(DEL)[:8] + b"\x00\x2c" + encode_pdu(DEL)[10:44], "length", "Deletion: length field says 44 bytes, the layout needs 48"),
        (encode_pdu(ReplyObject((CM,)))[:-1], "truncated", "length field says 96 bytes, only 95 left"),
    ],
)  # fmt: skip
def test_each_kind_of_damage(data: bytes, kind: str | None, text: str | None) -> None:
    items = decode_datagram(data)
    if kind is None:
        assert items == []
        return
    (err,) = items
    assert isinstance(err, DecodeError) and err.kind == kind and text in err.reason, err


def test_reply_object_count_and_length_disagree() -> None:
    data = bytearray(encode_pdu(ReplyObject((CM, CM))))
    struct.pack_into(">H", data, 14, 1)
    (err,) = decode_datagram(bytes(data))
    assert isinstance(err, DecodeError) and err.kind == "count" and err.field_offset == 14
    data = bytearray(encode_pdu(ReplyObject((CM,))) + bytes(8))
    struct.pack_into(">H", data, 8, len(data))
    (err,) = decode_datagram(bytes(data))
    assert isinstance(err, DecodeError) and err.kind == "length" and "not 16 + 80n" in err.reason


def test_entity_state_variable_parameter_count_must_match_length() -> None:
    vp = VariableParameter(0, bytes(15))
    data = bytearray(encode_pdu(EntityState((1, 1, 1), variable_parameters=(vp, vp))))
    data[19] = 3
    (err,) = decode_datagram(bytes(data))
    assert (
        isinstance(err, DecodeError)
        and err.kind == "count"
        and "3 variable parameters need 192" in err.reason
    )


def _relength(pdu: bytes, count: int, count_at: int, extra: int) -> bytes:
    """``pdu`` with its variable parameter count set to ``count`` and ``extra`` zero bytes added
    (the length field follows)."""
    data = bytearray(pdu)
    data[count_at] = count
    data = (data + bytes(max(extra, 0)))[: len(pdu) + extra]
    struct.pack_into(">H", data, 8, len(data))
    return bytes(data)


@pytest.mark.parametrize(
    ("pdu", "count_at", "fixed"),
    [(EntityState((1, 1, 1)), 19, 144), (Detonation((1, 1, 1)), 101, 104)],
    ids=["entity_state", "detonation"],
)
def test_variable_parameter_count_and_length_disagree_either_way(
    pdu: EntityState | Detonation, count_at: int, fixed: int
) -> None:
    plain = encode_pdu(pdu)
    name = "Entity State" if fixed == 144 else "Detonation"
    cases = {
        (
            0,
            16,
        ): f"{name}: 0 variable parameters need {fixed} bytes, the length field says {fixed + 16}",
        (
            1,
            0,
        ): f"{name}: 1 variable parameters need {fixed + 16} bytes, the length field says {fixed}",
        (
            2,
            16,
        ): f"{name}: 2 variable parameters need {fixed + 32} bytes, the length field says {fixed + 16}",
    }
    for (count, extra), reason in cases.items():
        (err,) = decode_datagram(_relength(plain, count, count_at, extra))
        assert isinstance(err, DecodeError)
        assert (err.kind, err.field_offset, err.reason) == ("count", count_at, reason)
    (err,) = decode_datagram(_relength(plain, 0, count_at, -8))
    assert isinstance(err, DecodeError)
    assert (err.kind, err.field_offset) == ("length", 8)
    assert (
        err.reason == f"{name}: length field says {fixed - 8} bytes, the fixed part needs {fixed}"
    )
    (item,) = decode_datagram(_relength(plain, 1, count_at, 16))
    assert isinstance(item, Decoded) and item.pdu.variable_parameters == (VariableParameter(0),)


def test_fire_length_must_be_96() -> None:
    for extra in (-4, 4):
        data = bytearray(encode_pdu(Fire((1, 1, 1))) + bytes(max(extra, 0)))[: 96 + extra]
        struct.pack_into(">H", data, 8, len(data))
        (err,) = decode_datagram(bytes(data))
        assert isinstance(err, DecodeError) and (err.kind, err.field_offset) == ("length", 8)
        assert err.reason == f"Fire: length field says {96 + extra} bytes, the layout needs 96"


def test_decoded_standard_pdus_are_real_frozen_instances() -> None:
    import dataclasses

    es = EntityState(
        (1, 2, 3),
        dead_reckoning=DeadReckoning(4, bytes(15), (0.5, 0.0, 0.0)),
        marking=Marking(1, "TANK"),
        variable_parameters=(VariableParameter(1, bytes(range(15))),),
    )
    fire = Fire((1, 2, 3), burst_descriptor=BurstDescriptor((2, 2, 222, 1, 8, 0, 0), 1000))
    det = Detonation((1, 2, 3), burst_descriptor=BurstDescriptor(quantity=3))
    for pdu in (es, fire, det):
        (item,) = decode_datagram(encode_pdu(pdu))
        assert isinstance(item, Decoded)
        got = item.pdu
        assert type(got) is type(pdu) and got == pdu and hash(got) == hash(pdu)
        nested = [getattr(got, f.name) for f in dataclasses.fields(got)]
        for obj in [got, *(o for o in nested if dataclasses.is_dataclass(o))]:
            assert type(obj).__name__ in {"EntityState", "Fire", "Detonation", "DeadReckoning",
                                          "Marking", "BurstDescriptor"}  # fmt: skip
            with pytest.raises(dataclasses.FrozenInstanceError):
                setattr(obj, dataclasses.fields(obj)[0].name, 1)


def test_unknown_types_are_kept_whole() -> None:
    raw = bytes([7, 1, 72, 1, 0, 0, 0, 5, 0, 20, 0, 0]) + b"attribut"
    items = decode_datagram(raw + encode_pdu(DEL))
    first = items[0]
    assert isinstance(first, Decoded) and first.pdu == UnknownPdu(72, b"attribut")
    assert encode_pdu(first.pdu, first.header) == raw
    assert isinstance(items[1], Decoded) and items[1].pdu == DEL


def test_encode_bundle_and_local_misuse() -> None:
    data = encode_bundle([(CM, None), (DEL, Header(protocol_version=7))])
    assert [i.pdu for i in decode_datagram(data)] == [CM, DEL]  # type: ignore[union-attr]
    with pytest.raises(FieldError):
        encode_pdu(object())
    with pytest.raises(FieldError):
        encode_pdu(UnknownPdu(200, bytes(70000)))


def test_memoryview_and_bytearray_input() -> None:
    data = encode_pdu(CM)
    for form in (bytearray(data), memoryview(data)):
        (item,) = decode_datagram(form)
        assert isinstance(item, Decoded) and item.pdu == CM


def test_decoded_models_are_real_frozen_instances() -> None:
    import dataclasses

    (item,) = decode_datagram(encode_pdu(ReplyObject((CM, CM))))
    assert isinstance(item, Decoded)
    for obj in (item, item.header, item.pdu, item.pdu.records[0], item.pdu.records[0].sequence):
        assert dataclasses.is_dataclass(obj)
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, dataclasses.fields(obj)[0].name, 1)
    rec = item.pdu.records[0]
    assert type(rec) is CreateModify and rec == CM and hash(rec) == hash(CM)
    assert {rec, CM} == {CM}


def test_point_object_state_crater() -> None:
    from dynfx.dis import PointObjectState
    from dynfx.dis.point_object import CRATER_OBJECT_TYPE, crater_appearance

    app = crater_appearance(diameter_m=12.4, depth_m=1.5)
    assert app == 12 | (150 << 8)
    assert crater_appearance(999, 9) == 255 | (255 << 8)  # saturates at the 8-bit fields
    pos = PointObjectState(
        (1, 2, 3), update_number=4, location=(6e6, 1.0, 2.0), specific_appearance=app
    )
    data = encode_pdu(pos, Header(protocol_version=7))
    assert len(data) == 88 and data[2] == 43 and data[3] == 9
    assert data[28:32] == bytes(CRATER_OBJECT_TYPE)
    assert struct.unpack_from(">I", data, 68)[0] == app
    (item,) = decode_datagram(data)
    assert isinstance(item, Decoded) and item.pdu == pos
