"""Environmental Process PDU (type 41): VR-Forces' real PDUs in DIS 5 and DIS 7 decode into typed
records and re-encode byte for byte; malformed ones are counted and dropped, never raised."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from dynfx.dis import (
    Decoded,
    DecodeError,
    DecodeStats,
    EntityState,
    EnvironmentalProcess,
    EnvironmentRecord,
    FieldError,
    Header,
    decode_datagram,
    encode_pdu,
)
from dynfx.dis.environmental import record_length
from dynfx.dis.jsonio import from_json, to_json
from dynfx.dis.pcap import read_capture

CAPTURES = {
    "kdis_vrforces310_log1_dis5.pcap": 6,
    "opendis7_Entity90DegreesTurnPlainText_dis7.pcap": 30,
}
POINT_RECORD_1, BOUNDING_SPHERE, RECTANGULAR_VOLUME_1 = 655360, 65536, 5242880


def type41(shared_data: Path, name: str) -> list[tuple[Decoded, bytes]]:
    out = []
    for d in read_capture((shared_data / "dis" / name).read_bytes()).datagrams:
        for item in decode_datagram(d.payload):
            if isinstance(item, Decoded) and item.header.pdu_type == 41:
                out.append((item, d.payload[item.offset : item.offset + item.header.length]))
    return out


@pytest.mark.parametrize("name", sorted(CAPTURES))
def test_real_pdus_round_trip_bytes_and_json(shared_data: Path, name: str) -> None:
    found = type41(shared_data, name)
    assert len(found) == CAPTURES[name]
    for item, wire in found:
        assert isinstance(item.pdu, EnvironmentalProcess)
        assert encode_pdu(item.pdu, item.header) == wire
        header, pdu = from_json(json.loads(json.dumps(to_json(item.header, item.pdu))))
        assert pdu == item.pdu and encode_pdu(pdu, header) == wire


def test_vrforces_dis5_fields(shared_data: Path) -> None:
    item, _ = type41(shared_data, "kdis_vrforces310_log1_dis5.pcap")[0]
    p = item.pdu
    assert p.environmental_process_id == (1, 3001, 17)
    assert p.environment_type == (16, 0, 0, 1, 0, 0, 0)
    assert (p.model_type, p.environment_status, p.sequence_number) == (0, 0, 0)
    assert [r.record_type for r in p.records] == [
        POINT_RECORD_1, 7, 208, BOUNDING_SPHERE, RECTANGULAR_VOLUME_1,
    ]  # fmt: skip
    assert [r.index for r in p.records] == [0, 1, 2, 3, 4]
    # before DIS 7 the length counts the data only: a point record is one ECEF location
    point = p.records[0]
    assert point.length == 192 and len(point.data) == 24
    x, y, z = struct.unpack(">3d", point.data)
    assert 6.3e6 < (x * x + y * y + z * z) ** 0.5 < 6.4e6


def test_vrforces_dis7_lengths_count_the_record_header(shared_data: Path) -> None:
    item, _ = type41(shared_data, "opendis7_Entity90DegreesTurnPlainText_dis7.pcap")[1]
    p = item.pdu
    assert p.environmental_process_id == (1, 3001, 53) and p.environment_status == 2
    assert len(p.records) == 9
    for r in p.records:
        assert r.length == 8 * (8 + len(r.data))
    assert [r.record_type for r in p.records[:4]] == [POINT_RECORD_1] * 4


def pdu_bytes(version: int, records: tuple[EnvironmentRecord, ...] = ()) -> bytes:
    p = EnvironmentalProcess((1, 2, 3), (4, 0, 0, 1, 0, 0, 0), 0, 2, 9, records)
    return encode_pdu(p, Header(protocol_version=version))


SPHERE = bytes(32)


@pytest.mark.parametrize(
    ("version", "edit", "kind"),
    [
        (7, lambda b: b[:29] + b"\x02" + b[30:], "count"),  # 2 records announced, 1 there
        (7, lambda b: b[:29] + b"\x00" + b[30:], "count"),  # 0 announced, bytes follow
        (7, lambda b: b[:36] + b"\x00\x20" + b[38:], "length"),  # 32 bits: under the header
        (7, lambda b: b[:36] + b"\x01\x43" + b[38:], "length"),  # not a whole byte
        (6, lambda b: b[:36] + b"\x01\x40" + b[38:], "length"),  # runs past the PDU
        (6, lambda b: b[:8] + struct.pack(">H", 31) + b[10:31], "length"),  # under the fixed part
    ],
)
def test_malformed_is_counted_and_dropped(version: int, edit: object, kind: str) -> None:
    good = pdu_bytes(
        version, (EnvironmentRecord(BOUNDING_SPHERE, record_length(32, version), SPHERE),)
    )
    assert callable(edit)
    bad = edit(good)
    after = encode_pdu(EntityState((1, 2, 3)))
    stats = DecodeStats()
    items = decode_datagram(bad + after, stats)
    assert isinstance(items[0], DecodeError) and items[0].kind == kind and items[0].pdu_type == 41
    assert isinstance(items[1], Decoded) and items[1].name == "entity_state"
    assert stats.errors[kind] == 1 and dict(stats.pdus) == {"entity_state": 1}


def test_record_length_must_fit_its_data() -> None:
    assert EnvironmentRecord(7, 64, bytes(8)).length == 64  # DIS 5/6: the data only
    assert EnvironmentRecord(7, 128, bytes(8)).length == 128  # DIS 7: header included
    with pytest.raises(FieldError, match="length"):
        EnvironmentRecord(7, 72, bytes(8))


def test_json_record_length_defaults_to_the_header_version() -> None:
    obj = {"header": {"protocol_version": 7}, "pdu_name": "environmental_process",
           "environmental_process_id": [1, 2, 3], "records": [{"record_type": 7, "data_hex": "00" * 8}]}  # fmt: skip
    _, p = from_json(obj)
    assert p.records[0].length == 128
    obj["header"] = {"protocol_version": 6}
    assert from_json(obj)[1].records[0].length == 64


records = st.lists(
    st.tuples(st.integers(0, 2**32 - 1), st.binary(max_size=40), st.integers(0, 255)), max_size=5
)


@given(version=st.sampled_from([5, 6, 7]), recs=records, seq=st.integers(0, 0xFFFF))
def test_decode_of_encode_is_identity(
    version: int, recs: list[tuple[int, bytes, int]], seq: int
) -> None:
    p = EnvironmentalProcess(
        (1, 2, 3),
        sequence_number=seq,
        records=tuple(
            EnvironmentRecord(t, record_length(len(d), version), d, i) for t, d, i in recs
        ),
    )
    wire = encode_pdu(p, Header(protocol_version=version))
    (item,) = decode_datagram(wire)
    assert isinstance(item, Decoded) and item.pdu == p
