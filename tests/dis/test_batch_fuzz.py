"""The batch decoders face remote data too: mutated datagrams never raise, and every PDU the
object decoder accepts (or rejects) the batch decoders accept (or reject) the same way."""

from __future__ import annotations

import os
import random
import struct

from dynfx.dis import (
    CreateModify,
    Decoded,
    DecodeError,
    Detonation,
    EntityState,
    Fire,
    Header,
    ReplyObject,
    SequenceRecord,
    VariableParameter,
    decode_datagram,
    encode_pdu,
)
from dynfx.dis.batch import decode_reply_objects
from dynfx.dis.batch_state import decode_detonations, decode_entity_states, decode_fires

ROUNDS = 2000 if os.environ.get("DYNFX_FULL") == "1" else 200


def corpus() -> list[bytes]:
    vp = VariableParameter(0, bytes(range(15)))
    cm = CreateModify(SequenceRecord(1, 2, 3), 5, 1, 1, (1.0, 2.0, 3.0))
    pdus = [
        EntityState((1, 2, 3), location=(1.0, 2.0, 3.0)),
        EntityState((1, 2, 4), variable_parameters=(vp, vp)),
        Fire((1, 2, 3), range=5.0),
        Detonation((1, 2, 3), variable_parameters=(vp,)),
        ReplyObject((cm,) * 3),
        ReplyObject(()),
    ]
    one = [encode_pdu(p, Header(protocol_version=v)) for p in pdus for v in (5, 7)]
    return one + [one[0] + one[4], one[2] + one[3] + one[6]]


def mutate(rng: random.Random, data: bytes) -> bytes:
    b = bytearray(data)
    op = rng.randrange(6)
    if op == 0 and b:
        return bytes(b[: rng.randrange(len(b))])
    if op == 1 and len(b) >= 10:
        struct.pack_into(">H", b, 8, rng.randrange(65536))
    elif op == 2 and len(b) > 19:
        b[rng.choice([14, 15, 19])] = rng.randrange(256)
    elif op == 3 and b:
        b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
    elif op == 4 and len(b) > 2:
        b[2] = rng.choice([1, 2, 3, 235])
    return bytes(b)


def object_view(grams: list[bytes], cls: type) -> tuple[int, int]:
    ok = errs = 0
    for g in grams:
        for it in decode_datagram(g):
            if isinstance(it, Decoded) and isinstance(it.pdu, cls):
                ok += len(it.pdu.records) if cls is ReplyObject else 1
            elif isinstance(it, DecodeError) and (
                it.pdu_type == cls.PDU_TYPE
                or it.kind in ("short", "version", "truncated")
                or (
                    it.kind == "length"
                    and it.field_offset == 8
                    and "shorter than the 12-byte" in it.reason
                )
            ):
                errs += 1
    return ok, errs


def test_batch_decoders_match_the_object_decoder_on_damaged_input() -> None:
    rng = random.Random(1278)
    base = corpus()
    for _ in range(ROUNDS):
        grams = [
            mutate(rng, rng.choice(base)) if rng.random() < 0.5 else rng.choice(base)
            for _ in range(rng.randint(0, 12))
        ]
        for decode, cls in (
            (decode_entity_states, EntityState),
            (decode_fires, Fire),
            (decode_detonations, Detonation),
        ):
            batch = decode(grams)
            ok, errs = object_view(grams, cls)
            assert (len(batch), len(batch.errors)) == (ok, errs)
        arrays = decode_reply_objects(grams)
        ok, errs = object_view(grams, ReplyObject)
        assert (len(arrays), len(arrays.errors)) == (ok, errs)
