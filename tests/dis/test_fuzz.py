"""Mutated and truncated datagrams: no exception escapes, every byte is accounted for.

CI size is the full 100,000 datagrams (a few seconds); DYNFX_FULL=1 runs 1,000,000.
"""

from __future__ import annotations

import os
import random
import struct
import time
from pathlib import Path

from dynfx.dis import (
    CreateModify,
    Decoded,
    DecodeError,
    DecodeStats,
    Deletion,
    Detonation,
    EntityState,
    Fire,
    Header,
    PointObjectState,
    ReplyId,
    ReplyObject,
    RequestId,
    RequestObject,
    SequenceRecord,
    VariableParameter,
    decode_datagram,
    encode_pdu,
)
from dynfx.dis.pcap import read_capture

COUNT = 1_000_000 if os.environ.get("DYNFX_FULL") == "1" else 100_000
SHARED = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "dis"


def corpus() -> list[bytes]:
    s = SequenceRecord(1, 2, 3)
    cm = CreateModify(s, 5, 1, 1, (1.0, 2.0, 3.0), (0.1, 0.2, 0.3), (-1, 1), (-2, 2), (-3, 3), 4)
    vp = VariableParameter(0, bytes(range(15)))
    pdus = [
        cm,
        Deletion(s, 5, (1.0, 2.0, 3.0)),
        RequestId((s,) * 3),
        ReplyId(()),
        RequestObject(s, SequenceRecord(1, 2, 9), 1, 2, (0, 0, 0), (1, 1, 1)),
        ReplyObject((cm,) * 4),
        EntityState((1, 2, 3), variable_parameters=(vp, vp)),
        Fire((1, 2, 3), location=(6e6, 1e5, 1e5)),
        Detonation((1, 2, 3), variable_parameters=(vp,)),
        PointObjectState((1, 2, 3)),
    ]
    h6, h7 = Header(protocol_version=6), Header(protocol_version=7, pdu_status=1)
    out = [encode_pdu(p, h) for p in pdus for h in (h6, h7)]
    out.append(b"".join(out[:6]))  # a bundle
    if SHARED.is_dir():  # real traffic, when ../shared is present
        for path in sorted(SHARED.glob("*.pcap")):
            out += [d.payload for d in read_capture(path.read_bytes()).datagrams[:40]]
    return out


def mutate(rng: random.Random, data: bytes) -> bytes:
    b = bytearray(data)
    op = rng.randrange(8)
    if op == 0 and b:  # truncate anywhere
        return bytes(b[: rng.randrange(len(b))])
    if op == 1 and b:  # flip bits
        for _ in range(rng.randint(1, 4)):
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
    elif op == 2 and len(b) >= 10:  # a length field that lies
        struct.pack_into(
            ">H",
            b,
            8,
            rng.choice([0, 1, 11, 12, 13, len(b) - 1, len(b) + 1, 0xFFFF, rng.randrange(65536)]),
        )
    elif (
        op == 3 and len(b) >= 16
    ):  # a count that lies (Request/Reply ID at 12, Reply Object at 14, ES/Det counts)
        off = rng.choice([12, 14, 19, 101])
        if off < len(b):
            b[off] = rng.randrange(256)
    elif op == 4 and len(b) >= 3:  # another PDU type under the same body
        b[2] = rng.choice([1, 2, 3, 43, 230, 231, 232, 233, 234, 235, rng.randrange(256)])
    elif op == 5:  # trailing garbage
        b += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40)))
    elif op == 6 and b:  # random bytes in a random window
        i = rng.randrange(len(b))
        for j in range(i, min(len(b), i + rng.randint(1, 16))):
            b[j] = rng.randrange(256)
    elif op == 7:  # random short datagram
        return bytes(rng.randrange(256) for _ in range(rng.randrange(0, 30)))
    return bytes(b)


def test_fuzz_never_raises_and_accounts_for_every_byte() -> None:
    rng = random.Random(1278)
    base = corpus()
    stats = DecodeStats()
    start = time.perf_counter()
    for _ in range(COUNT):
        data = mutate(rng, rng.choice(base))
        items = decode_datagram(data, stats)
        pieces = []
        for it in items:
            if isinstance(it, DecodeError):
                assert it.kind != "internal", it
                assert it.offset < len(data) and str(it)
                pieces.append(it.data)
            else:
                assert isinstance(it, Decoded)
                pieces.append(data[it.offset : it.offset + it.header.length])
        assert b"".join(pieces) == data
    elapsed = time.perf_counter() - start
    assert stats.datagrams == COUNT
    # every kind of damage was exercised, and plenty of PDUs still decoded
    for kind in ("short", "version", "length", "truncated", "count"):
        assert stats.errors[kind] > 0, kind
    assert sum(stats.pdus.values()) > COUNT // 3
    print(f"fuzz: {COUNT} datagrams in {elapsed:.1f} s; errors {dict(stats.errors)}")
