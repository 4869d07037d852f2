"""Batch (structure-of-arrays) decoding agrees with the object decoder, PDU for PDU."""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np
import pytest

from dynfx.dis import (
    Decoded,
    DecodeError,
    Deletion,
    Detonation,
    EntityState,
    FieldError,
    Fire,
    Header,
    SequenceRecord,
    VariableParameter,
    decode_datagram,
    encode_pdu,
)
from dynfx.dis.batch_state import (
    decode_detonations,
    decode_entity_states,
    decode_fires,
    encode_batch,
)
from dynfx.dis.pcap import read_capture


def compare_entity_states(grams: list[bytes]) -> int:
    batch = decode_entity_states(grams)
    objs = [
        (d, it)
        for d, g in enumerate(grams)
        for it in decode_datagram(g)
        if isinstance(it, Decoded) and isinstance(it.pdu, EntityState)
    ]
    assert len(batch) == len(objs)
    for i, (d, it) in enumerate(objs):
        p = it.pdu
        assert batch.datagram[i] == d and batch.offset[i] == it.offset
        assert (
            batch["timestamp"][i] == it.header.timestamp
            and batch["protocol_version"][i] == it.header.protocol_version
        )
        assert tuple(batch["entity_id"][i]) == p.entity_id
        assert tuple(batch["entity_type"][i]) == p.entity_type
        assert tuple(batch["alternative_entity_type"][i]) == p.alternative_entity_type
        assert batch["location"][i].tolist() == list(p.location)
        assert batch["linear_velocity"][i].tolist() == list(p.linear_velocity)
        assert batch["orientation"][i].tolist() == list(p.orientation)
        assert batch["appearance"][i] == p.appearance and batch["capabilities"][i] == p.capabilities
        assert batch["dead_reckoning_algorithm"][i] == p.dead_reckoning.algorithm
        assert (
            batch["dead_reckoning_other_parameters"][i].tobytes()
            == p.dead_reckoning.other_parameters
        )
        assert batch["angular_velocity"][i].tolist() == list(p.dead_reckoning.angular_velocity)
        assert batch["marking"][i] == p.marking.text.rstrip(b"\0")
        assert batch["variable_parameter_count"][i] == len(p.variable_parameters)
    assert batch["location"].dtype == np.float64 and batch["location"].dtype.isnative
    return len(batch)


def test_real_captures_agree(shared_data: Path) -> None:
    total = 0
    for path in sorted((shared_data / "dis").glob("*.pcap")):
        grams = [d.payload for d in read_capture(path.read_bytes()).datagrams]
        total += compare_entity_states(grams)
        fires = decode_fires(grams)
        dets = decode_detonations(grams)
        for batch, cls in ((fires, Fire), (dets, Detonation)):
            objs = [
                it.pdu
                for g in grams
                for it in decode_datagram(g)
                if isinstance(it, Decoded) and isinstance(it.pdu, cls)
            ]
            assert len(batch) == len(objs)
            for i, p in enumerate(objs):
                assert batch["location"][i].tolist() == list(p.location)
                assert tuple(batch["event_id"][i]) == p.event_id
                assert tuple(batch["munition_type"][i]) == p.burst_descriptor.munition_type
                assert batch["quantity"][i] == p.burst_descriptor.quantity
        # the known-bad datagrams surface as the same errors the object decoder gives
        errs = [e for g in grams for e in decode_datagram(g) if isinstance(e, DecodeError)]
        assert [(e.kind, e.offset) for e in decode_entity_states(grams).errors] == [
            (e.kind, e.offset) for e in errs
        ]
    assert total == 163


def test_bundles_errors_and_other_types() -> None:
    vp = VariableParameter(1, bytes(15))
    a = encode_pdu(EntityState((1, 2, 3), location=(1.0, 2.0, 3.0)))
    b = encode_pdu(EntityState((1, 2, 4), variable_parameters=(vp,)), Header(protocol_version=7))
    bad = bytearray(encode_pdu(EntityState((9, 9, 9))))
    bad[19] = 2  # count says 2 records, there are none
    grams = [
        a,
        encode_pdu(Deletion(SequenceRecord(1, 1, 1), 1, (0, 0, 0))) + b,
        bytes(bad) + a,
        a[:20],
        b"\x01" * 12,
    ]
    batch = decode_entity_states(grams)
    assert [tuple(e) for e in batch["entity_id"]] == [(1, 2, 3), (1, 2, 4), (1, 2, 3)]
    assert batch.datagram.tolist() == [0, 1, 2] and batch.offset.tolist() == [0, 48, 144]
    assert sorted(e.kind for e in batch.errors) == ["count", "truncated", "version"]
    assert compare_entity_states(grams) == 3


def test_encode_batch_round_trip() -> None:
    grams = [
        encode_pdu(
            EntityState((1, 2, i), location=(i, 2.0, 3.0), marking="T" + str(i)),
            Header(protocol_version=7, timestamp=i),
        )
        for i in range(50)
    ]
    batch = decode_entity_states(grams)
    assert encode_batch(batch) == grams
    fires = [encode_pdu(Fire((1, 2, 3), event_id=(1, 2, i), range=float(i))) for i in range(10)]
    assert encode_batch(decode_fires(fires)) == fires
    dets = [encode_pdu(Detonation((1, 2, 3), location=(float(i), 0, 0))) for i in range(10)]
    assert encode_batch(decode_detonations(dets)) == dets
    # the arrays are views: editing one changes what is encoded
    batch["location"][:, 2] += 100.0
    again = decode_entity_states(encode_batch(batch))
    assert again["location"][:, 2].tolist() == [103.0] * 50
    assert again["entity_id"][:, 2].tolist() == list(range(50))
    with_vp = decode_entity_states(
        [encode_pdu(EntityState((1, 1, 1), variable_parameters=(VariableParameter(0),)))]
    )
    with pytest.raises(FieldError):
        encode_batch(with_vp)


def test_split_pdus_across_chunk_boundaries() -> None:
    from dynfx.dis.batch_state import split_pdus

    for n in (0, 1, 511, 512, 513, 1100):
        blob = bytes(i % 251 for i in range(96 * n))
        parts = split_pdus(blob, 96)
        assert len(parts) == n and b"".join(parts) == blob and all(len(p) == 96 for p in parts)
        assert split_pdus(np.frombuffer(blob, dtype=np.uint8), 96) == parts  # any contiguous buffer


def test_empty_input() -> None:
    assert len(decode_entity_states([])) == 0
    assert len(decode_fires([b""])) == 0
    d = struct.pack(">BBBBIHH", 6, 1, 1, 1, 0, 12, 0)
    (err,) = decode_entity_states([d]).errors
    assert err.kind == "length"
