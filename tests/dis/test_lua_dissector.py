"""The shipped Lua dissector, run by tshark on a capture of our six PDUs, shows the same field
values as `dynfx pdu decode`."""

from __future__ import annotations

import io
import json
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest

import dynfx.dis
from dynfx.cli import main
from dynfx.dis import (
    CreateModify,
    Deletion,
    EntityState,
    Header,
    ReplyId,
    ReplyObject,
    RequestId,
    RequestObject,
    SequenceRecord,
    encode_pdu,
)
from dynfx.dis.pcap import write_pcap

TSHARK = shutil.which("tshark")
LUA = Path(dynfx.dis.__file__).parent / "wireshark" / "dynfx_de.lua"
pytestmark = pytest.mark.skipif(
    TSHARK is None, reason="tshark is not installed (apt-get install tshark; make setup does it)"
)

XYZ = ("x", "y", "z")
SEQ = ["dynfx_de.sequence.site", "dynfx_de.sequence.host", "dynfx_de.sequence.number"]
HEADER = ["dynfx_de.protocol_version", "dynfx_de.exercise_id", "dynfx_de.pdu_type", "dynfx_de.protocol_family",
          "dynfx_de.timestamp", "dynfx_de.length", "dynfx_de.pdu_status"]  # fmt: skip
RECORD = (
    ["dynfx_de.object_id", "dynfx_de.object_type", "dynfx_de.object_material"]
    + [f"dynfx_de.location.{a}" for a in XYZ]
    + [f"dynfx_de.orientation.{a}" for a in ("psi", "theta", "phi")]
    + ["dynfx_de.height.min", "dynfx_de.height.max", "dynfx_de.length.min", "dynfx_de.length.max",
       "dynfx_de.width.min", "dynfx_de.width.max", "dynfx_de.appearance"]
)  # fmt: skip
OTHER = ["dynfx_de.count", "dynfx_de.min_time", "dynfx_de.max_time"] + [
    f"dynfx_de.{b}.{a}" for b in ("min_bounds", "max_bounds") for a in XYZ
]
FIELDS = ["frame.number", *HEADER, *SEQ, *RECORD, *OTHER]
SINGLE = {
    n
    for n in RECORD
    if ".orientation." in n or ".height." in n or ".length." in n or ".width." in n
}


def capture(tmp_path: Path) -> Path:
    s, s2 = SequenceRecord(1, 2, 7), SequenceRecord(3, 65535, 65535)
    cm = CreateModify(
        s, 5, 1, 1, (1000.5, 2000.25, -3.0), (0.5, -0.25, 3.1), (-2, 0.5), (-4, 4), (-3, 3.3), 3
    )
    cm2 = CreateModify(
        s2,
        65535,
        4,
        6,
        (-1e6 / 3, 1e-9, 7e5),
        (1e-3, 2.0, -3.0),
        (0, 12.5),
        (-1, 1),
        (-0.1, 0.1),
        0,
    )
    h6 = Header(protocol_version=6, exercise_id=3, timestamp=0x12345678)
    h7 = Header(protocol_version=7, exercise_id=250, timestamp=0xFFFFFFFF, pdu_status=0x11)
    grams = [
        encode_pdu(cm, h6),
        encode_pdu(Deletion(s2, 9, (1.25, -2.5, 3.75)), h7),
        encode_pdu(RequestId((s, s2, SequenceRecord(0, 0, 0))), h6),
        encode_pdu(ReplyId(()), h7),
        encode_pdu(RequestObject(s, s2, 10, 4000, (-5.5, -6.5, -7.5), (1e4, 1e4, 1e3)), h6),
        encode_pdu(ReplyObject((cm, cm2, cm)), h7),
        encode_pdu(cm2, h6)
        + encode_pdu(EntityState((1, 2, 3)), h6)
        + encode_pdu(ReplyObject(()), h6),
    ]
    path = tmp_path / "ours.pcap"
    buf = io.BytesIO()
    write_pcap(buf, [(float(i), g) for i, g in enumerate(grams)])
    path.write_bytes(buf.getvalue())
    return path


def expected_fields(objs: list[dict[str, Any]]) -> dict[str, list[float]]:
    """What the dissector should show, field by field in its order, from `dynfx pdu decode`."""
    out: dict[str, list[float]] = {f: [] for f in FIELDS[1:]}

    def seq(o: dict[str, int]) -> None:
        for f, k in zip(SEQ, ("site", "host", "number"), strict=True):
            out[f].append(o[k])

    def record(r: dict[str, Any]) -> None:
        seq(r["sequence"])
        values = [r["object_id"], r["object_type"], r["object_material"], *r["location"], *r["orientation"],
                  *r["height"], *r["length"], *r["width"], r["appearance"]]  # fmt: skip
        for f, v in zip(RECORD, values, strict=True):
            out[f].append(v)

    for o in objs:
        if o["header"]["pdu_type"] not in range(230, 236):
            continue
        h = o["header"]
        for f, k in zip(
            HEADER,
            (
                "protocol_version",
                "exercise_id",
                "pdu_type",
                "protocol_family",
                "timestamp",
                "length",
                "pdu_status",
            ),
            strict=True,
        ):
            if k in h:
                out[f].append(h[k])
        name = o["pdu_name"]
        if name == "create_modify":
            record(o)
        elif name == "deletion":
            seq(o["sequence"])
            out["dynfx_de.object_id"].append(o["object_id"])
            for a, v in zip(XYZ, o["location"], strict=True):
                out[f"dynfx_de.location.{a}"].append(v)
        elif name in ("request_id", "reply_id"):
            out["dynfx_de.count"].append(o["count"])
            for e in o["entries"]:
                seq(e)
        elif name == "request_object":
            seq(o["min_sequence"])
            seq(o["max_sequence"])
            out["dynfx_de.min_time"].append(o["min_time"])
            out["dynfx_de.max_time"].append(o["max_time"])
            for b in ("min_bounds", "max_bounds"):
                for a, v in zip(XYZ, o[b], strict=True):
                    out[f"dynfx_de.{b}.{a}"].append(v)
        elif name == "reply_object":
            out["dynfx_de.count"].append(o["count"])
            for r in o["records"]:
                record(r)
    return out


def same(field: str, ours: float, shown: str) -> bool:
    if isinstance(ours, int):
        return int(shown, 0) == ours
    # tshark prints float32 with 6 significant digits (%g), doubles with 15
    return float(format(ours, ".6g" if field in SINGLE else ".15g")) == float(shown)


def test_lua_dissector_agrees_with_dynfx_pdu_decode(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = capture(tmp_path)
    assert main(["pdu", "decode", str(path)]) == 0
    objs = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert TSHARK is not None
    cmd = [TSHARK, "-X", f"lua_script:{LUA}", "-r", str(path), "-T", "fields", "-E", "separator=\t",
           "-E", "occurrence=a", "-E", "aggregator=|"]  # fmt: skip
    for f in [*FIELDS, "_ws.col.Info"]:
        cmd += ["-e", f]
    run = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0 and "Lua: Error" not in run.stderr, run.stderr
    rows = [line.split("\t") for line in run.stdout.splitlines()]
    assert len(rows) == 7
    names = [r[-1] for r in rows]
    assert names == ["Create/Modify", "Deletion", "Request ID", "Reply ID", "Request Object", "Reply Object",
                     "Create/Modify, Entity State, Reply Object"]  # fmt: skip
    compared = 0
    for row in rows:
        frame = int(row[0])
        want = expected_fields([o for o in objs if o["frame"] == frame])
        for f, cell in zip(FIELDS[1:], row[1:-1], strict=True):
            shown = cell.split("|") if cell else []
            assert len(shown) == len(want[f]), (frame, f, shown, want[f])
            for ours, theirs in zip(want[f], shown, strict=True):
                assert same(f, ours, theirs), (frame, f, ours, theirs)
                compared += 1
    assert compared > 150


def test_lua_dissector_flags_a_lying_count(tmp_path: Path) -> None:
    data = bytearray(encode_pdu(RequestId((SequenceRecord(1, 1, 1),) * 2)))
    data[13] = 5
    buf = io.BytesIO()
    write_pcap(buf, [(0.0, bytes(data))])
    path = tmp_path / "bad.pcap"
    path.write_bytes(buf.getvalue())
    assert TSHARK is not None
    run = subprocess.run(
        [TSHARK, "-X", f"lua_script:{LUA}", "-r", str(path), "-V"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert "count 5, the length holds 2" in run.stdout
