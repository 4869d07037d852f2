"""Benchmark: dynfx.dis decode/encode throughput against the `opendis` package (PyPI opendis 1.0),
measured in the same run.

Workloads: Entity State, Fire and Detonation PDUs and Reply Object records, each decoded and
encoded two ways: per object (frozen dataclasses, `decode_datagram` / `encode_pdu`) and in batch
(numpy structure-of-arrays, `dynfx.dis.batch_state` / `dynfx.dis.batch`, 4096 datagrams a call).
Per-object decoding keeps every result in a list (the targets' figure); `*_decode_drop` decodes the
same PDUs the way a receiver loop does, dropping each result before the next, which shows how much
of the kept figure is CPython's allocator and garbage collector rather than the decoder. Both
sides run the same number of per-object operations.

opendis runs in its own virtual environment (bench/.opendis-venv, made on demand; it pins
numpy < 2, so it stays out of the product's environment) in a subprocess; dynfx runs in this
process. opendis has no Reply Object, so its baseline for records is a parser written the opendis
way (its DataInputStream / DataOutputStream and its Vector3Double / EulerAngles classes), which is
how an opendis user would add the PDU.

    python bench/bench_dis.py            # small (CI) size
    python bench/bench_dis.py --full     # full size
    python bench/bench_dis.py --opendis-python /path/to/python   # an existing opendis environment

Prints one JSON object: the machine (CPU model, cores, load), ops/s of each side (per second of
CPU time of the measuring process, on both sides), ratios (dynfx / opendis) and the targets.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from common import machine
from dynfx.dis import (
    BurstDescriptor,
    CreateModify,
    DeadReckoning,
    Decoded,
    Detonation,
    EntityState,
    Fire,
    Header,
    Marking,
    SequenceRecord,
    decode_datagram,
    encode_pdu,
)
from dynfx.dis.batch import decode_reply_objects, encode_reply_objects
from dynfx.dis.batch_state import DETONATION, ENTITY_STATE, FIRE, decode_batch, encode_batch
from dynfx.dis.paging import page_reply_object

HERE = Path(__file__).resolve().parent
BATCH = 4096  # datagrams per batch call: a busy receiver's frame, small enough to stay in cache
VENV = HERE / ".opendis-venv"
# issue 14: per-object decode (results kept) over opendis, at least
PER_OBJECT_DECODE_TARGETS = {"entity_state": 10.0, "fire": 5.0, "detonation": 5.0}

PEER = r'''
import json, sys, time
from io import BytesIO
from opendis.DataInputStream import DataInputStream
from opendis.DataOutputStream import DataOutputStream
from opendis.PduFactory import createPdu
from opendis.dis7 import EulerAngles, Vector3Double

spec = json.load(open(sys.argv[1]))
reps = spec["reps"]

class ReplyObjectRecord:
    """An 80-byte Reply Object record, written in opendis's style."""
    def __init__(self):
        self.site = self.host = self.number = 0
        self.objectID = self.objectType = self.objectMaterial = 0
        self.location = Vector3Double(); self.orientation = EulerAngles()
        self.height = [0.0, 0.0]; self.length = [0.0, 0.0]; self.width = [0.0, 0.0]
        self.appearance = 0
    def parse(self, s):
        self.site = s.read_unsigned_short(); self.host = s.read_unsigned_short()
        self.number = s.read_unsigned_short(); s.read_unsigned_short()
        self.objectID = s.read_unsigned_short(); self.objectType = s.read_unsigned_short()
        self.objectMaterial = s.read_unsigned_short(); s.read_unsigned_short()
        self.location.parse(s); self.orientation.parse(s)
        self.height = [s.read_float(), s.read_float()]
        self.length = [s.read_float(), s.read_float()]
        self.width = [s.read_float(), s.read_float()]
        self.appearance = s.read_unsigned_int()
    def serialize(self, o):
        for v in (self.site, self.host, self.number, 0, self.objectID, self.objectType, self.objectMaterial, 0):
            o.write_unsigned_short(v)
        self.location.serialize(o); self.orientation.serialize(o)
        for v in self.height + self.length + self.width:
            o.write_float(v)
        o.write_unsigned_int(self.appearance)

def parse_reply_object(data):
    s = DataInputStream(BytesIO(data))
    s.stream.seek(14)
    count = s.read_unsigned_short()
    records = []
    for _ in range(count):
        r = ReplyObjectRecord(); r.parse(s); records.append(r)
    return records

def serialize_reply_object(header, records):
    buf = BytesIO(); o = DataOutputStream(buf)
    buf.write(header)
    o.write_unsigned_short(0); o.write_unsigned_short(len(records))
    for r in records:
        r.serialize(o)
    return buf.getvalue()

def best(fn, n):
    t = float("inf")
    for _ in range(reps):
        s = time.process_time(); fn(); t = min(t, time.process_time() - s)
    return n / t

out = {}
for name, hexes in spec["pdus"].items():
    grams = [bytes.fromhex(h) for h in hexes]
    n = spec["n"]
    loop = (grams * (n // len(grams) + 1))[:n]
    out[name + "_decode"] = best(lambda: [createPdu(g) for g in loop], n)
    def drain():
        for g in loop:
            createPdu(g)
    out[name + "_decode_drop"] = best(drain, n)
    pdus = [createPdu(g) for g in grams]
    loop_p = (pdus * (n // len(pdus) + 1))[:n]
    def enc():
        for p in loop_p:
            o = DataOutputStream(BytesIO()); p.serialize(o)
    out[name + "_encode"] = best(enc, n)
    first = pdus[0]
    loc = getattr(first, "entityLocation", None) or getattr(first, "location", None) or getattr(first, "locationInWorldCoordinates", None)
    out[name + "_check"] = [loc.x, loc.y, loc.z] if loc is not None else None
ro = [bytes.fromhex(h) for h in spec["reply_object"]]
nrec = sum((len(g) - 16) // 80 for g in ro)
out["reply_object_records_decode"] = best(lambda: [parse_reply_object(g) for g in ro], nrec)
parsed = [parse_reply_object(g) for g in ro]
out["reply_object_records_encode"] = best(lambda: [serialize_reply_object(g[:12], r) for g, r in zip(ro, parsed)], nrec)
out["reply_object_check"] = [parsed[0][0].location.x, parsed[0][0].appearance]
out["reply_object_bytes_equal"] = all(serialize_reply_object(g[:12], r) == g for g, r in zip(ro, parsed))
print(json.dumps(out))
'''


def drain(grams: list[bytes]) -> None:
    """Decode each datagram and drop the result, as a receiver loop does."""
    for g in grams:
        decode_datagram(g)


def best(fn: Callable[[], object], n: int, reps: int) -> float:
    """Operations per second of ``fn`` (``n`` operations), best of ``reps``, in CPU time of this
    process: on a shared machine other jobs then slow a figure less than they would wall time."""
    t = float("inf")
    for _ in range(reps):
        s = time.process_time()
        fn()
        t = min(t, time.process_time() - s)
    return n / t


def workloads() -> dict[str, list[tuple[Any, Header]]]:
    h = Header(protocol_version=7, exercise_id=1, timestamp=123457)
    es = [
        EntityState(
            (1, 3001, i),
            1,
            (1, 1, 225, 1, 1, 3, 0),
            (1, 1, 225, 1, 1, 3, 0),
            (12.5, -3.25, 0.5),
            (-2707034.5 + i, -4353674.25, 3781497.125),
            (0.5, -0.1, 0.02),
            0x00010000,
            DeadReckoning(4, bytes(15), (0.1, 0.2, 0.3), (0.0, 0.0, 0.01)),
            Marking(1, f"M1A2 {i}"),
            0,
        )  # fmt: skip
        for i in range(8)
    ]
    fire = [
        Fire(
            (1, 3001, 18),
            (1, 3001, 15),
            (1, 3001, 21 + i),
            (1, 3001, i),
            0,
            (-2812707.78, -4332528.08, 3730121.26),
            BurstDescriptor((2, 2, 222, 1, 8, 0, 0), 1000, 100, 1, 0),
            (26.9, -29.7, -47.8),
            1823.3,
        )  # fmt: skip
        for i in range(8)
    ]
    det = [
        Detonation(
            (1, 3001, 18),
            (1, 3001, 15),
            (1, 3001, 21 + i),
            (1, 3001, i),
            (-191.1, 16.5, -407.1),
            (-2813024.16, -4332771.89, 3728425.38),
            BurstDescriptor((2, 2, 222, 1, 8, 0, 0), 1000, 100, 1, 0),
            (3.99, 0.06, -0.87),
            1,
        )  # fmt: skip
        for i in range(8)
    ]
    return {
        "entity_state": [(p, h) for p in es],
        "fire": [(p, h) for p in fire],
        "detonation": [(p, h) for p in det],
    }


def reply_objects(n_records: int) -> list[bytes]:
    recs = [
        CreateModify(
            SequenceRecord(1, 2, i % 65536),
            i % 65536,
            1,
            1,
            (1000.0 + i, 2000.0, -1.5),
            (0.1, 0.0, 0.0),
            (-2.0, 0.0),
            (-4.0, 4.0),
            (-4.0, 4.0),
            3,
        )  # fmt: skip
        for i in range(n_records)
    ]
    h = Header(protocol_version=7, exercise_id=1, timestamp=99)
    return [encode_pdu(p, h) for p in page_reply_object(recs)]


def ensure_opendis(python: str | None) -> tuple[str | None, str]:
    if python:
        return python, "given"
    exe = VENV / "bin" / "python"
    if exe.exists():
        return str(exe), "existing"
    try:
        subprocess.run(
            ["python3.11", "-m", "venv", str(VENV)], check=True, capture_output=True, timeout=300
        )
        subprocess.run([str(exe), "-m", "pip", "install", "-q", "opendis", "numpy<2"], check=True,
                       capture_output=True, timeout=600)  # fmt: skip
    except (OSError, subprocess.SubprocessError) as exc:
        return None, f"could not create the opendis environment: {exc}"
    return str(exe), "created"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="full size (more operations, more repeats)")
    ap.add_argument("--opendis-python", help="python of an environment with opendis installed")
    ap.add_argument("--no-opendis", action="store_true", help="skip the opendis peer")
    args = ap.parse_args()
    before = machine()
    n = 200_000 if args.full else 20_000
    n_records = 200_000 if args.full else 20_000
    reps = 5 if args.full else 3
    rounds = 3 if args.full else 2

    loads = workloads()
    grams = {k: [encode_pdu(p, h) for p, h in v] for k, v in loads.items()}
    ro = reply_objects(n_records)
    nrec = sum((len(g) - 16) // 80 for g in ro)
    # Per-object workloads run the same operations on both sides (opendis is slow, so a tenth of
    # the batch size). Same count matters: the kept results cost garbage-collector time that grows
    # with how many are alive, so a side keeping ten times as many would pay more per operation.
    n_obj = max(2000, n // 10)
    ro_obj = ro[: max(1, len(ro) // 10)]
    nrec_obj = sum((len(g) - 16) // 80 for g in ro_obj)
    kinds = {"entity_state": ENTITY_STATE, "fire": FIRE, "detonation": DETONATION}

    # the workloads, each checked before it is timed (what we time must be right)
    timed: dict[str, tuple[Callable[[], object], int]] = {}
    for name, gs in grams.items():
        loop = (gs * (n // len(gs) + 1))[:n]
        items = [decode_datagram(g)[0] for g in gs]
        pairs = [(i.pdu, i.header) for i in items if isinstance(i, Decoded)]
        assert len(pairs) == len(gs) and [encode_pdu(p, h) for p, h in pairs] == gs
        lo = loop[:n_obj]
        lp = (pairs * (n_obj // len(pairs) + 1))[:n_obj]
        chunks = [loop[i : i + BATCH] for i in range(0, n, BATCH)]
        kind = kinds[name]
        batches = [decode_batch(c, kind) for c in chunks]
        assert sum(map(len, batches)) == n and [g for b in batches for g in encode_batch(b)] == loop
        timed[name + "_decode"] = (lambda lo=lo: [decode_datagram(g) for g in lo], n_obj)  # type: ignore[misc]
        timed[name + "_decode_drop"] = (lambda lo=lo: drain(lo), n_obj)  # type: ignore[misc]
        timed[name + "_encode"] = (lambda lp=lp: [encode_pdu(p, h) for p, h in lp], n_obj)  # type: ignore[misc]
        timed[name + "_batch_decode"] = (
            lambda c=chunks, k=kind: [decode_batch(x, k) for x in c],
            n,
        )  # type: ignore[misc]
        timed[name + "_batch_encode"] = (lambda b=batches: [encode_batch(x) for x in b], n)  # type: ignore[misc]
    decoded = [decode_datagram(g)[0] for g in ro_obj]
    pairs_ro = [(d.pdu, d.header) for d in decoded if isinstance(d, Decoded)]
    assert [encode_pdu(p, h) for p, h in pairs_ro] == ro_obj
    ro_chunks = [ro[i : i + BATCH] for i in range(0, len(ro), BATCH)]
    ro_batches = [decode_reply_objects(c) for c in ro_chunks]
    assert sum(map(len, ro_batches)) == nrec
    assert [
        g for b in ro_batches for g in encode_reply_objects(b, protocol_version=7, timestamp=99)
    ] == ro
    timed["reply_object_records_decode"] = (lambda: [decode_datagram(g) for g in ro_obj], nrec_obj)
    timed["reply_object_records_encode"] = (
        lambda: [encode_pdu(p, h) for p, h in pairs_ro],
        nrec_obj,
    )
    timed["reply_object_records_batch_decode"] = (
        lambda: [decode_reply_objects(c) for c in ro_chunks],
        nrec,
    )
    timed["reply_object_records_batch_encode"] = (
        lambda: [encode_reply_objects(b, protocol_version=7, timestamp=99) for b in ro_batches],
        nrec,
    )

    peer: dict[str, Any] = {"available": False}
    python: str | None = None
    how = "skipped (--no-opendis)"
    if not args.no_opendis:
        python, how = ensure_opendis(args.opendis_python)
        if python is None:
            peer["reason"] = how
    spec_doc = {
        "n": n_obj,
        "reps": reps,
        "pdus": {k: [g.hex() for g in v] for k, v in grams.items()},
        "reply_object": [g.hex() for g in ro_obj],
    }

    # interleave the two sides, round by round, and keep each side's best: a busy machine slows
    # whichever side runs during a burst, and the best of interleaved rounds evens that out
    ours: dict[str, float] = {}
    got: dict[str, Any] = {}
    failure = ""
    with tempfile.TemporaryDirectory() as tmp:
        spec = Path(tmp) / "spec.json"
        spec.write_text(json.dumps(spec_doc))
        script = Path(tmp) / "peer.py"
        script.write_text(PEER)
        for _ in range(rounds):
            for key, (fn, count) in timed.items():
                ours[key] = max(ours.get(key, 0.0), best(fn, count, reps))
            if python is not None and not failure:
                try:
                    run = subprocess.run(
                        [python, str(script), str(spec)],
                        capture_output=True,
                        text=True,
                        timeout=3600,
                    )
                except (OSError, subprocess.SubprocessError) as exc:
                    failure = f"opendis peer could not run: {exc}"
                    continue
                if run.returncode != 0:
                    failure = f"opendis peer failed: {run.stderr.strip().splitlines()[-1:]}"
                    continue
                for k, v in json.loads(run.stdout).items():
                    got[k] = max(got.get(k, 0.0), v) if isinstance(v, float) else v

    result: dict[str, Any] = {
        "benchmark": "dis codec",
        "size": "full" if args.full else "small",
        "ops_per_workload": n,
        "reply_object_records": nrec,
        "ops_per_object_workload": n_obj,
        "reply_object_records_per_object": nrec_obj,
        "repeats_best_of": reps,
        "interleaved_rounds": rounds,
        "batch_datagrams_per_call": BATCH,
        "python": sys.version.split()[0],
        "machine": before,
        "dynfx_ops_per_s": {k: round(v) for k, v in ours.items()},
    }
    if failure:
        peer["reason"] = failure
    elif python is not None:
        peer = {"available": True, "environment": how, "ops_per_s": {}}
        for k, v in got.items():
            if not (k.endswith("_check") or k.endswith("_equal")):
                peer["ops_per_s"][k] = round(v)
        # sanity: opendis read the same values from the same bytes
        agree = {}
        for name, gs in grams.items():
            d = decode_datagram(gs[0])[0]
            assert isinstance(d, Decoded)
            agree[name] = got[name + "_check"] == list(d.pdu.location)
        first = decoded[0]
        assert isinstance(first, Decoded)
        r0 = first.pdu.records[0]
        agree["reply_object"] = got["reply_object_check"] == [r0.location[0], r0.appearance]
        agree["reply_object_bytes_equal"] = got["reply_object_bytes_equal"]
        peer["agrees_with_dynfx"] = agree
        ratios = {}
        for k, v in ours.items():
            base = k.replace("_batch", "")
            if base in got:
                ratios[k] = round(v / got[base], 1)
        result["ratios_vs_opendis"] = ratios
        result["target_per_object_decode_met"] = {
            f"{k}_decode >= {t:g}x": ratios[f"{k}_decode"] >= t
            for k, t in PER_OBJECT_DECODE_TARGETS.items()
        }
        result["target_30x_met"] = {
            "per_object": {k: r >= 30 for k, r in ratios.items() if "batch" not in k},
            "batch": {k: r >= 30 for k, r in ratios.items() if "batch" in k},
        }
    result["opendis"] = peer
    result["target_batch_5M_records_per_s_met"] = ours["reply_object_records_batch_decode"] >= 5e6
    result["load_average_after"] = [round(v, 2) for v in os.getloadavg()]
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
