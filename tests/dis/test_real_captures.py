"""Real third-party traffic (../shared/data/dis/*.pcap): every PDU decodes and re-encodes to the
same bytes, directly and through JSON; the two known-bad spots are typed decode errors."""

from __future__ import annotations

import io
import json
from collections import Counter
from pathlib import Path

import pytest

from dynfx.dis import Decoded, DecodeError, DecodeStats, decode_datagram, encode_pdu
from dynfx.dis.jsonio import from_json, to_json
from dynfx.dis.pcap import read_capture, write_pcap

FILES = {
    "kdis_vrforces310_log1_dis5.pcap": {
        "entity_state": 60, "unknown": 20, "environmental_process": 6, "fire": 1, "detonation": 1,
    },
    "opendisjava_testvectors_dis6_dis7.pcap": {
        "entity_state": 6, "fire": 2, "detonation": 1, "unknown": 26,
    },
    "opendis7_Entity90DegreesTurnPlainText_dis7.pcap": {
        "entity_state": 97, "environmental_process": 30, "unknown": 151,
    },
}  # fmt: skip


def captures(shared_data: Path) -> list[Path]:
    paths = sorted((shared_data / "dis").glob("*.pcap"))
    assert paths, "no captures in shared data"
    return paths


@pytest.mark.parametrize("name", sorted(FILES))
def test_every_pdu_reencodes_byte_identical(shared_data: Path, name: str) -> None:
    data = (shared_data / "dis" / name).read_bytes()
    cap = read_capture(data)
    assert cap.problems == [] and cap.datagrams
    stats = DecodeStats()
    for d in cap.datagrams:
        for item in decode_datagram(d.payload, stats):
            if isinstance(item, DecodeError):
                continue
            wire = d.payload[item.offset : item.offset + item.header.length]
            assert encode_pdu(item.pdu, item.header) == wire, (d.frame, item.name)
            # and through the JSON of `dynfx pdu`
            obj = json.loads(json.dumps(to_json(item.header, item.pdu)))
            header, pdu = from_json(obj)
            assert encode_pdu(pdu, header) == wire, (d.frame, item.name)
    assert dict(stats.pdus) == FILES[name]


def test_known_bad_spots_are_typed_errors(shared_data: Path) -> None:
    errors: dict[str, list[DecodeError]] = {}
    for path in captures(shared_data):
        for d in read_capture(path.read_bytes()).datagrams:
            for item in decode_datagram(d.payload):
                if isinstance(item, DecodeError):
                    errors.setdefault(path.name, []).append(item)
    # open-dis-java: one file carries 12 bytes (a zero "header") beyond its length field
    (e,) = errors["opendisjava_testvectors_dis6_dis7.pcap"]
    assert e.kind == "version" and e.offset == 496 and len(e.data) == 12
    # opendis7: a 14064-byte Data PDU recorded into an 8192-byte buffer
    (e,) = errors["opendis7_Entity90DegreesTurnPlainText_dis7.pcap"]
    assert e.kind == "truncated" and e.pdu_type == 20 and "14064" in e.reason and "8192" in e.reason
    assert "kdis_vrforces310_log1_dis5.pcap" not in errors


def test_bundles_in_opendis7_decode_both_pdus(shared_data: Path) -> None:
    cap = read_capture(
        (shared_data / "dis" / "opendis7_Entity90DegreesTurnPlainText_dis7.pcap").read_bytes()
    )
    pairs = Counter()
    for d in cap.datagrams:
        items = decode_datagram(d.payload)
        if len(items) == 2:
            a, b = items
            assert isinstance(a, Decoded) and isinstance(b, Decoded)
            assert b.offset == a.header.length
            pairs[(a.header.pdu_type, b.header.pdu_type)] += 1
    assert sum(pairs.values()) == 108 and all(t2 == 72 for _, t2 in pairs)


@pytest.mark.parametrize("name", sorted(FILES))
def test_pcap_rewrite_is_byte_identical(shared_data: Path, name: str) -> None:
    data = (shared_data / "dis" / name).read_bytes()
    cap = read_capture(data)
    out = io.BytesIO()
    write_pcap(out, [(d.time, d.payload) for d in cap.datagrams])
    assert out.getvalue() == data


def test_vrforces_fire_detonation_pair(shared_data: Path) -> None:
    cap = read_capture((shared_data / "dis" / "kdis_vrforces310_log1_dis5.pcap").read_bytes())
    items = [
        it for d in cap.datagrams for it in decode_datagram(d.payload) if isinstance(it, Decoded)
    ]
    fire = next(it.pdu for it in items if it.name == "fire")
    det = next(it.pdu for it in items if it.name == "detonation")
    assert all(it.header.protocol_version == 5 for it in items)
    # the Detonation closes the Fire's event, fired by the same entity
    assert det.event_id == fire.event_id and det.firing_entity_id == fire.firing_entity_id
    # world coordinates are geocentric: both points lie near the Earth's surface
    for loc in (fire.location, det.location):
        r = sum(c * c for c in loc) ** 0.5
        assert 6.3e6 < r < 6.4e6
