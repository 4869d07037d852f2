"""Byte-level tests of the six Destructible Entity PDUs against offsets computed by hand from the
thesis's Tables 6-11 (each field written with its own struct.pack_into at its table offset, never
with the encoder under test)."""

from __future__ import annotations

import struct

import pytest

from dynfx.dis import (
    Appearance,
    CreateModify,
    Deletion,
    FieldError,
    Header,
    Material,
    ObjectType,
    ReplyId,
    ReplyObject,
    RequestId,
    RequestObject,
    SequenceRecord,
    decode_datagram,
    encode_pdu,
)
from dynfx.dis.bundle import Decoded

H = Header(protocol_version=6, exercise_id=3, timestamp=0x01020304)


def header_bytes(buf: bytearray, pdu_type: int, length: int) -> None:
    # Table 6 header: version u8, exercise u8, PDU type u8, 8 unused, timestamp u32, length u16, 16 unused
    buf[0] = 6
    buf[1] = 3
    buf[2] = pdu_type
    buf[3] = 0
    struct.pack_into(">I", buf, 4, 0x01020304)
    struct.pack_into(">H", buf, 8, length)


def seq_bytes(buf: bytearray, off: int, site: int, host: int, number: int) -> None:
    struct.pack_into(">H", buf, off, site)
    struct.pack_into(">H", buf, off + 2, host)
    struct.pack_into(">H", buf, off + 4, number)
    # off + 6: 16 bits unused


def cm_fields(buf: bytearray, base: int) -> None:
    """The Create/Modify fields from the sequence record to the appearance, starting at ``base``
    (12 in the Create/Modify PDU, 16 + 80 i in a Reply Object)."""
    seq_bytes(buf, base + 0, 1, 2, 7)
    struct.pack_into(">H", buf, base + 8, 5)  # object ID
    struct.pack_into(">H", buf, base + 10, 1)  # object type: crater
    struct.pack_into(">H", buf, base + 12, 1)  # material: soil
    struct.pack_into(">d", buf, base + 16, 1000.5)  # location x
    struct.pack_into(">d", buf, base + 24, 2000.25)
    struct.pack_into(">d", buf, base + 32, -3.0)
    struct.pack_into(">f", buf, base + 40, 0.5)  # psi
    struct.pack_into(">f", buf, base + 44, -0.25)  # theta
    struct.pack_into(">f", buf, base + 48, 0.125)  # phi
    struct.pack_into(">f", buf, base + 52, -2.0)  # z-min
    struct.pack_into(">f", buf, base + 56, 0.5)  # z-max
    struct.pack_into(">f", buf, base + 60, -4.0)  # x-min
    struct.pack_into(">f", buf, base + 64, 4.0)
    struct.pack_into(">f", buf, base + 68, -3.0)  # y-min
    struct.pack_into(">f", buf, base + 72, 3.0)
    struct.pack_into(">I", buf, base + 76, 3)  # appearance: smoking


CM = CreateModify(
    sequence=SequenceRecord(site=1, host=2, number=7),
    object_id=5,
    object_type=ObjectType.CRATER,
    object_material=Material.SOIL,
    location=(1000.5, 2000.25, -3.0),
    orientation=(0.5, -0.25, 0.125),
    height=(-2.0, 0.5),
    length=(-4.0, 4.0),
    width=(-3.0, 3.0),
    appearance=Appearance.SMOKING,
)


def check(pdu: object, expected: bytes) -> None:
    assert encode_pdu(pdu, H) == expected
    items = decode_datagram(expected)
    assert len(items) == 1
    item = items[0]
    assert isinstance(item, Decoded), item
    assert item.pdu == pdu
    assert item.header.pdu_type == expected[2]
    assert item.header.length == len(expected)
    assert item.header.timestamp == 0x01020304
    assert item.header.exercise_id == 3


def test_create_modify_table_6() -> None:
    buf = bytearray(92)
    header_bytes(buf, 230, 92)
    cm_fields(buf, 12)
    # spot checks of the absolute offsets the spec lists
    assert buf[20:22] == b"\x00\x05" and buf[88:92] == b"\x00\x00\x00\x03"
    assert struct.unpack_from(">d", buf, 28)[0] == 1000.5
    assert struct.unpack_from(">f", buf, 52)[0] == 0.5
    check(CM, bytes(buf))


def test_deletion_table_7() -> None:
    buf = bytearray(48)
    header_bytes(buf, 231, 48)
    seq_bytes(buf, 12, 1, 2, 8)
    struct.pack_into(">H", buf, 20, 5)
    struct.pack_into(">d", buf, 24, 1.5)
    struct.pack_into(">d", buf, 32, 2.5)
    struct.pack_into(">d", buf, 40, 3.5)
    check(Deletion(SequenceRecord(1, 2, 8), 5, (1.5, 2.5, 3.5)), bytes(buf))


@pytest.mark.parametrize(("cls", "ptype"), [(RequestId, 232), (ReplyId, 233)])
@pytest.mark.parametrize("n", [0, 1, 3])
def test_request_and_reply_id_tables_8_9(cls: type, ptype: int, n: int) -> None:
    buf = bytearray(16 + 8 * n)
    header_bytes(buf, ptype, len(buf))
    struct.pack_into(">H", buf, 12, n)  # count first, then padding (Tables 8, 9)
    entries = []
    for i in range(n):
        seq_bytes(buf, 16 + 8 * i, 10 + i, 20 + i, 65535 - i)
        entries.append(SequenceRecord(10 + i, 20 + i, 65535 - i))
    check(cls(entries=tuple(entries)), bytes(buf))


def test_request_object_table_10() -> None:
    buf = bytearray(84)
    header_bytes(buf, 234, 84)
    seq_bytes(buf, 12, 1, 2, 3)
    seq_bytes(buf, 20, 1, 2, 9)
    struct.pack_into(">I", buf, 28, 100)
    struct.pack_into(">I", buf, 32, 200)
    for i, v in enumerate((0.0, -10.0, -1e3, 1e4, 1e4, 1e3)):
        struct.pack_into(">d", buf, 36 + 8 * i, v)
    pdu = RequestObject(
        SequenceRecord(1, 2, 3),
        SequenceRecord(1, 2, 9),
        100,
        200,
        (0.0, -10.0, -1e3),
        (1e4, 1e4, 1e3),
    )
    check(pdu, bytes(buf))


@pytest.mark.parametrize("n", [0, 1, 2])
def test_reply_object_table_11(n: int) -> None:
    buf = bytearray(16 + 80 * n)
    header_bytes(buf, 235, len(buf))
    struct.pack_into(">H", buf, 14, n)  # padding first, then count (Table 11's order)
    for i in range(n):
        cm_fields(buf, 16 + 80 * i)
    check(ReplyObject(records=(CM,) * n), bytes(buf))


def test_reply_object_count_after_padding_not_before() -> None:
    data = encode_pdu(ReplyObject(records=(CM, CM)), H)
    assert data[12:14] == b"\x00\x00" and data[14:16] == b"\x00\x02"
    data = encode_pdu(RequestId(entries=(SequenceRecord(1, 1, 1),) * 2), H)
    assert data[12:14] == b"\x00\x02" and data[14:16] == b"\x00\x00"


def test_protocol_family_written_as_zero_and_any_accepted() -> None:
    data = bytearray(encode_pdu(CM, H))
    assert data[3] == 0
    data[3] = 77
    item = decode_datagram(bytes(data))[0]
    assert isinstance(item, Decoded) and item.pdu == CM and item.header.protocol_family == 77


def test_padding_is_written_zero_and_ignored_on_decode() -> None:
    data = bytearray(encode_pdu(CM, H))
    assert data[18:20] == b"\0\0" and data[26:28] == b"\0\0"
    data[18:20] = b"\xff\xff"
    data[26:28] = b"\xab\xcd"
    item = decode_datagram(bytes(data))[0]
    assert isinstance(item, Decoded) and item.pdu == CM


@pytest.mark.parametrize(
    "make",
    [
        lambda: SequenceRecord(65536, 0, 0),
        lambda: SequenceRecord(-1, 0, 0),
        lambda: SequenceRecord(1.5, 0, 0),  # type: ignore[arg-type]
        lambda: CreateModify(SequenceRecord(1, 1, 1), 70000, 1, 1, (0, 0, 0)),
        lambda: CreateModify(SequenceRecord(1, 1, 1), 1, 1, 1, (0, 0)),  # type: ignore[arg-type]
        lambda: CreateModify(SequenceRecord(1, 1, 1), 1, 1, 1, (0, 0, 0), height=(0, 1e39)),
        lambda: CreateModify(SequenceRecord(1, 1, 1), 1, 1, 1, (0, 0, 0), appearance=2**32),
        lambda: CreateModify((1, 1, 1), 1, 1, 1, (0, 0, 0)),  # type: ignore[arg-type]
        lambda: RequestId(entries=(SequenceRecord(1, 1, 1), (1, 1, 1))),  # type: ignore[arg-type]
        lambda: ReplyObject(records=(CM,) * 819),
        lambda: RequestObject(SequenceRecord(1, 1, 1), SequenceRecord(1, 1, 2), min_time=-1),
    ],
)
def test_models_validate_themselves(make: object) -> None:
    with pytest.raises(FieldError):
        make()  # type: ignore[operator]
    with pytest.raises(ValueError):  # FieldError is a ValueError too
        make()  # type: ignore[operator]


def test_lists_become_tuples_and_count_is_derived() -> None:
    r = RequestId(entries=[SequenceRecord(1, 1, 1), SequenceRecord(1, 2, 1)])  # type: ignore[arg-type]
    assert r.entries == (SequenceRecord(1, 1, 1), SequenceRecord(1, 2, 1)) and r.count == 2
    cm = CreateModify(SequenceRecord(1, 1, 1), 1, 1, 1, [1, 2, 3])  # type: ignore[arg-type]
    assert cm.location == (1.0, 2.0, 3.0) and all(type(v) is float for v in cm.location)
