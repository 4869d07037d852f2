"""`dynfx pdu decode / encode`: formats, exact round trips, bad input."""

from __future__ import annotations

import contextlib
import io
import json
import socket
import struct
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from dynfx.cli import main
from dynfx.dis import (
    CreateModify,
    Deletion,
    EntityState,
    Header,
    Marking,
    ReplyObject,
    RequestId,
    SequenceRecord,
    encode_pdu,
)
from dynfx.dis.pcap import read_capture, write_pcap

H6 = Header(protocol_version=6, exercise_id=1, timestamp=123456)
H7 = Header(protocol_version=7, exercise_id=2, timestamp=7, pdu_status=3)
CM = CreateModify(SequenceRecord(1, 2, 7), 5, 1, 1, (10.0, 20.0, -1.5), height=(-2.0, 0.0))
DEL = Deletion(SequenceRecord(1, 2, 8), 5, (10.0, 20.0, -1.5))
RID = RequestId((SequenceRecord(1, 2, 8), SequenceRecord(1, 3, 65535)))
ES = EntityState(
    (1, 2, 3), force_id=1, location=(-2.7e6, -4.3e6, 3.8e6), marking=Marking(1, "M1A2")
)


def decode(
    capsys: pytest.CaptureFixture[str], *args: str
) -> tuple[int, list[dict[str, object]], str]:
    rc = main(["pdu", "decode", *args])
    cap = capsys.readouterr()
    return rc, [json.loads(line) for line in cap.out.splitlines()], cap.err


def encode(tmp_path: Path, lines: list[dict[str, object]] | str, *args: str) -> tuple[int, bytes]:
    src = tmp_path / "in.jsonl"
    src.write_text(
        lines if isinstance(lines, str) else "".join(json.dumps(o) + "\n" for o in lines)
    )
    out = tmp_path / "out.bin"
    rc = main(["pdu", "encode", str(src), "-o", str(out), *args])
    return rc, out.read_bytes() if out.exists() else b""


def test_decode_uses_the_spec_names(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    raw = tmp_path / "one.bin"
    raw.write_bytes(encode_pdu(CM, H6))
    rc, objs, err = decode(capsys, str(raw))
    assert rc == 0 and err == ""
    (o,) = objs
    assert o["header"] == {
        "protocol_version": 6, "exercise_id": 1, "pdu_type": 230, "protocol_family": 0,
        "timestamp": 123456, "length": 92,
    }  # fmt: skip
    assert o["pdu_name"] == "create_modify"
    assert o["sequence"] == {"site": 1, "host": 2, "number": 7}
    assert (o["object_id"], o["object_type"], o["object_material"], o["appearance"]) == (5, 1, 1, 1)
    assert o["location"] == [10.0, 20.0, -1.5] and o["height"] == [-2.0, 0.0]
    assert o["length"] == [0.0, 0.0] and o["width"] == [0.0, 0.0]


def test_dis7_header_has_pdu_status(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    raw = tmp_path / "one.bin"
    raw.write_bytes(encode_pdu(ES, H7))
    _, (o,), _ = decode(capsys, str(raw))
    assert o["header"]["pdu_status"] == 3 and o["pdu_name"] == "entity_state"  # type: ignore[index]
    assert o["marking"] == {"character_set": 1, "text": "M1A2"}
    assert o["entity_id"] == [1, 2, 3] and o["dead_reckoning"]["algorithm"] == 4  # type: ignore[index]


def test_raw_stream_round_trip(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = b"".join(encode_pdu(p, h) for p, h in [(CM, H6), (DEL, H6), (RID, H7), (ES, H7)])
    raw = tmp_path / "stream.bin"
    raw.write_bytes(data)
    rc, objs, _ = decode(capsys, str(raw))
    assert rc == 0
    assert [o["pdu_name"] for o in objs] == [
        "create_modify",
        "deletion",
        "request_id",
        "entity_state",
    ]
    rc, out = encode(tmp_path, objs)
    assert rc == 0 and out == data


def test_hex_lines_round_trip_keeps_bundles(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bundle = encode_pdu(CM, H6) + encode_pdu(DEL, H6)
    text = f"# two datagrams\n{bundle.hex()}\n\n{encode_pdu(RID, H6).hex()}\n"
    src = tmp_path / "in.hex"
    src.write_text(text)
    rc, objs, _ = decode(capsys, str(src))
    assert rc == 0 and [o["datagram"] for o in objs] == [0, 0, 1]
    rc, out = encode(tmp_path, objs, "--format", "hex")
    assert rc == 0 and out.decode() == f"{bundle.hex()}\n{encode_pdu(RID, H6).hex()}\n"


def test_pcap_round_trip_of_our_own_capture(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    grams = [
        (1.5, encode_pdu(CM, H6) + encode_pdu(DEL, H6)),
        (2.25, encode_pdu(ReplyObject((CM,) * 3), H6)),
    ]
    buf = io.BytesIO()
    write_pcap(buf, grams)
    src = tmp_path / "ours.pcap"
    src.write_bytes(buf.getvalue())
    rc, objs, _ = decode(capsys, str(src))
    assert rc == 0 and [o["time"] for o in objs] == [1.5, 1.5, 2.25]
    assert objs[2]["count"] == 3 and len(objs[2]["records"]) == 3  # type: ignore[arg-type]
    rc, out = encode(tmp_path, objs, "--format", "pcap")
    assert rc == 0 and out == buf.getvalue()
    assert [d.payload for d in read_capture(out).datagrams] == [g for _, g in grams]


@pytest.mark.parametrize(
    "name",
    [
        "kdis_vrforces310_log1_dis5.pcap",
        "opendisjava_testvectors_dis6_dis7.pcap",
        "opendis7_Entity90DegreesTurnPlainText_dis7.pcap",
    ],
)
def test_real_captures_decode_encode_identical(
    shared_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], name: str
) -> None:
    path = shared_data / "dis" / name
    rc, objs, err = decode(capsys, "--keep-malformed", str(path))
    assert rc == 0
    rc, out = encode(tmp_path, objs, "--format", "pcap")
    assert rc == 0 and out == path.read_bytes()
    malformed = [o for o in objs if o["pdu_name"] == "malformed"]
    assert len(malformed) == err.count("at offset")  # each error also went to stderr


def test_vrforces_capture_needs_no_keep_malformed(
    shared_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = shared_data / "dis" / "kdis_vrforces310_log1_dis5.pcap"
    rc, objs, err = decode(capsys, str(path))
    assert rc == 0 and err == "" and len(objs) == 88
    rc, out = encode(tmp_path, objs, "--format", "pcap")
    assert out == path.read_bytes()


def test_pipeline_through_stdin_and_stdout(tmp_path: Path) -> None:
    data = encode_pdu(CM, H6) + encode_pdu(ES, H7)
    exe = [sys.executable, "-m", "dynfx", "pdu"]
    dec = subprocess.run([*exe, "decode", "-"], input=data, capture_output=True, check=True)
    enc = subprocess.run([*exe, "encode"], input=dec.stdout, capture_output=True, check=True)
    assert enc.stdout == data


# ---- bad input -----------------------------------------------------------------------------


def test_missing_file_is_one_line_exit_2(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    rc = main(["pdu", "decode", str(tmp_path / "nope.pcap")])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "nope.pcap: no such file" in err


def test_unreadable_kind_of_file_exit_2(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    for content in (b'{"not": "dis"}\n', b"\x00\x01\x02garbage"):
        p = tmp_path / "x.dat"
        p.write_bytes(content)
        assert main(["pdu", "decode", str(p)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "not a pcap, pcapng, raw DIS or hex file" in err
    assert main(["pdu", "decode", str(tmp_path)]) == 2
    assert "is a directory" in capsys.readouterr().err


def test_truncated_pcap_reports_and_keeps_earlier_frames(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    buf = io.BytesIO()
    write_pcap(buf, [(1.0, encode_pdu(CM, H6)), (2.0, encode_pdu(DEL, H6))])
    p = tmp_path / "cut.pcap"
    p.write_bytes(buf.getvalue()[:-10])
    rc, objs, err = decode(capsys, str(p))
    assert rc == 0 and [o["pdu_name"] for o in objs] == ["create_modify"]
    assert "truncated pcap: frame 2" in err
    assert main(["pdu", "decode", "--strict", str(p)]) == 1


def test_bad_pdus_are_reported_and_decoding_goes_on(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad_count = bytearray(encode_pdu(RID, H6))
    struct.pack_into(">H", bad_count, 12, 5)  # count says 5, the list holds 2
    lying = bytearray(encode_pdu(CM, H6))
    struct.pack_into(">H", lying, 8, 500)  # length field runs past the datagram
    unknown = bytes(encode_pdu(CM, H6))[:2] + b"\xc8" + bytes(encode_pdu(CM, H6))[3:]
    lines = [
        (bytes(bad_count) + encode_pdu(DEL, H6)).hex(),  # a bad PDU, then a good one in the bundle
        encode_pdu(CM, H6)[:7].hex(),  # shorter than a header
        bytes(lying).hex(),
        unknown.hex(),  # PDU type 200: kept raw
        encode_pdu(ES, H6).hex(),
    ]
    p = tmp_path / "bad.hex"
    p.write_text("\n".join(lines) + "\n")
    rc, objs, err = decode(capsys, str(p))
    assert rc == 0
    assert [o["pdu_name"] for o in objs] == ["deletion", "unknown", "entity_state"]
    assert objs[1]["header"]["pdu_type"] == 200  # type: ignore[index]
    assert "PDU type 232 (request_id) at offset 0: Request ID: count field says 5 entries" in err
    assert "7 bytes left, shorter than the 12-byte header" in err
    assert "length field says 500 bytes, only 92 left" in err
    assert "3 decode errors (count 1, short 1, truncated 1)" in err


def test_encode_bad_json_exit_2_and_leaves_output_alone(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out.bin"
    out.write_bytes(b"precious")
    cases = [
        ("{not json\n", "in.jsonl:1: not JSON"),
        ('{"pdu_name": "create_modify"}\n', "in.jsonl:1: missing field 'sequence'"),
        ('{"pdu_name": "warp_drive"}\n', "unknown PDU name 'warp_drive'"),
        ('{"pdu_name": "deletion", "sequence": {"site": 1, "host": 1, "number": 70000}, "object_id": 1, "location": [0,0,0]}\n',
         "SequenceRecord.number: 70000 is out of range"),
        ('{"pdu_name": "request_id", "count": 3, "entries": []}\n', "count: says 3 but the list has 0"),
    ]  # fmt: skip
    for text, expected in cases:
        src = tmp_path / "in.jsonl"
        src.write_text(text)
        rc = main(["pdu", "encode", str(src), "-o", str(out)])
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1 and expected in err, err
        assert out.read_bytes() == b"precious"


def test_dissector_prints_the_lua_path(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["pdu", "dissector"]) == 0
    path = Path(capsys.readouterr().out.strip())
    assert path.name == "dynfx_de.lua" and 'Proto("dynfx_de"' in path.read_text()


def test_decode_port_filter(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import dpkt

    def frame(payload: bytes, port: int) -> bytes:
        udp = dpkt.udp.UDP(sport=port, dport=port, data=payload)
        udp.ulen = len(udp)
        ip = dpkt.ip.IP(src=b"\x7f\0\0\1", dst=b"\x7f\0\0\1", p=17, data=udp)
        ip.len = len(ip)
        return bytes(dpkt.ethernet.Ethernet(type=0x0800, data=ip))

    buf = io.BytesIO()
    w = dpkt.pcap.Writer(buf)
    w.writepkt(frame(b"\x00mdns-ish noise", 5353), ts=1.0)
    w.writepkt(frame(encode_pdu(CM, H6), 3001), ts=2.0)
    p = tmp_path / "mixed.pcap"
    p.write_bytes(buf.getvalue())
    rc, objs, err = decode(capsys, "--port", "3001", str(p))
    assert rc == 0 and err == "" and [o["pdu_name"] for o in objs] == ["create_modify"]
    rc, objs, err = decode(capsys, str(p))  # every UDP payload: the noise is a decode error
    assert len(objs) == 1 and "protocol version 0 is not DIS 4-7" in err
    assert main(["pdu", "decode", "--port", "70000", str(p)]) == 2


def test_help_lists_the_actions(capsys: pytest.CaptureFixture[str]) -> None:
    for argv, needles in (
        (["pdu"], ("decode", "encode", "dissector")),
        (["pdu", "decode"], ("--input {auto,pcap,raw,hex}", "--keep-malformed", "--strict")),
        (["pdu", "encode"], ("--format {raw,hex,pcap}", "-o PATH")),
    ):
        with pytest.raises(SystemExit) as exc:
            main([*argv, "--help"])
        assert exc.value.code == 0
        out = capsys.readouterr().out
        assert out.startswith(f"usage: dynfx {' '.join(argv)}")
        for n in needles:
            assert n in out, (argv, n)


def test_pdu_needs_an_action_and_a_known_input_kind(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    for argv, needle in (
        (["pdu"], "ACTION"),
        (["pdu", "decode", "--input", "bogus", str(tmp_path / "x")], "--input"),
    ):
        with pytest.raises(SystemExit) as exc:
            main(argv)
        assert exc.value.code == 2
        err = capsys.readouterr().err
        assert needle in err.strip().splitlines()[-1] and "Traceback" not in err


# ---- replay ---------------------------------------------------------------------------------

KDIS = "kdis_vrforces310_log1_dis5.pcap"


def receive_all(sock: socket.socket) -> list[bytes]:
    got = []
    sock.settimeout(0.5)
    with contextlib.suppress(TimeoutError):
        while True:
            got.append(sock.recv(65536))
    return got


@pytest.fixture
def receiver() -> Iterator[tuple[socket.socket, str]]:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
    sock.bind(("127.0.0.1", 0))
    yield sock, f"127.0.0.1:{sock.getsockname()[1]}"
    sock.close()


def replay(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, dict[str, Any], str]:
    capsys.readouterr()
    rc = main(["pdu", "replay", *args])
    cap = capsys.readouterr()
    return rc, (json.loads(cap.out) if rc == 0 else {}), cap.err


def test_replay_sends_the_capture_bytes_unchanged(
    shared_data: Path, receiver: tuple[socket.socket, str], capsys: pytest.CaptureFixture[str]
) -> None:
    sock, to = receiver
    path = shared_data / "dis" / KDIS
    sent = [d.payload for d in read_capture(path.read_bytes()).datagrams]
    rc, summary, _ = replay(capsys, str(path), "--to", to, "--speed", "1000", "--bind", "127.0.0.1")
    assert rc == 0
    assert receive_all(sock) == sent
    assert summary["datagrams"] == len(sent) == 88 and summary["loops"] == 1
    assert summary["pdus"] == {"detonation": 1, "entity_state": 60, "environmental_process": 6,
                               "fire": 1, "unknown": 20}  # fmt: skip


def test_replay_rewrites_only_the_exercise_id_and_loops_are_bounded(
    shared_data: Path, receiver: tuple[socket.socket, str], capsys: pytest.CaptureFixture[str]
) -> None:
    sock, to = receiver
    path = shared_data / "dis" / KDIS
    sent = [d.payload for d in read_capture(path.read_bytes()).datagrams]
    rc, summary, _ = replay(capsys, str(path), "--to", to, "--speed", "2000", "--exercise", "7",
                            "--loop", "--loops", "2")  # fmt: skip
    assert rc == 0 and summary["loops"] == 2 and summary["datagrams"] == 2 * len(sent)
    got = receive_all(sock)
    assert len(got) == 2 * len(sent)
    for a, b in zip(got, sent + sent, strict=True):
        assert len(a) == len(b) and a[1] == 7  # every capture datagram here is a single PDU
        assert a[:1] + a[2:] == b[:1] + b[2:]


def test_replay_of_a_non_capture_is_one_line_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    for text in ("just some notes\n", "deadbeef\n", ""):
        bad = tmp_path / "notes.txt"
        bad.write_text(text)
        rc, _, err = replay(capsys, str(bad), "--to", "127.0.0.1:9")
        assert rc == 2 and len(err.strip().splitlines()) == 1 and str(bad) in err


@pytest.mark.parametrize(
    "flags",
    [["--speed", "0"], ["--exercise", "256"], ["--loops", "0"], ["--duration", "-1"],
     ["--to", "nowhere"]],
)  # fmt: skip
def test_replay_bad_flags_exit_2(
    shared_data: Path, capsys: pytest.CaptureFixture[str], flags: list[str]
) -> None:
    rc, _, err = replay(capsys, str(shared_data / "dis" / KDIS), "--to", "127.0.0.1:9", *flags)
    assert rc == 2 and flags[0] in err and "Traceback" not in err
