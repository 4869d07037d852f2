"""The terrain manager killed with SIGKILL at random moments under load, then restarted from its
recorder: no change it sent is lost, no sequence number is reused, the players converge."""

from __future__ import annotations

import json
import os
import random
import socket
import subprocess
import time
from pathlib import Path
from typing import Any

from dynfx.dis import (
    CreateModify,
    Deletion,
    Detonation,
    Header,
    ReplyId,
    RequestId,
    decode_datagram,
    encode_pdu,
)
from dynfx.terrain.frame import Frame
from dynfx.terrain.recorder import read_matrix

KILLS = 30 if os.environ.get("DYNFX_FULL") == "1" else 20


def fmt(a: tuple[str, int]) -> str:
    return f"{a[0]}:{a[1]}"


def test_sigkill_under_load_loses_nothing_sent_and_reuses_no_sequence_number(
    tmp_path: Path, addrs: Any, procs: Any
) -> None:
    tm_a, obs_a = addrs.new(), addrs.new()
    ps_a = [addrs.new() for _ in range(2)]
    db = tmp_path / "tm.db"
    obs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    obs.bind(obs_a)
    obs.setblocking(False)
    frame = Frame()
    rng = random.Random(11)
    h = Header()
    seen: dict[tuple[int, int, int], tuple[Any, ...]] = {}  # (site, host, seq) -> content
    sent_changes: list[tuple[tuple[int, int], int, int]] = []  # (owner, object ID, seq)
    reused: list[Any] = []

    def receive() -> bool:
        got_reply = False
        while True:
            try:
                data, src = obs.recvfrom(65535)
            except BlockingIOError:
                return got_reply
            if src != tm_a:
                continue
            for it in decode_datagram(data):
                pdu = getattr(it, "pdu", None)
                if isinstance(pdu, ReplyId):
                    got_reply = True
                if isinstance(pdu, CreateModify | Deletion):
                    s = pdu.sequence
                    key = (s.site, s.host, s.number)
                    content = (
                        type(pdu).__name__,
                        pdu.object_id,
                        tuple(pdu.location),
                        getattr(pdu, "appearance", 0),
                    )
                    if key in seen and seen[key] != content:
                        reused.append((key, seen[key], content))
                    seen[key] = content
                    sent_changes.append(((s.site, s.host), pdu.object_id, s.number))

    def start_tm() -> subprocess.Popen[bytes]:
        peers = [x for a in (obs_a, *ps_a) for x in ("--peer", fmt(a))]
        return procs.dynfx("tm", "terrain-manager", "--site", "1", "--host", "1", "--bind", fmt(tm_a),
                           "--db", str(db), "--headless", "--dump-matrix", str(tmp_path / "tm.json"), *peers)  # fmt: skip

    def wait_ready(p: subprocess.Popen[bytes]) -> None:
        end = time.monotonic() + 20
        while time.monotonic() < end:
            assert p.poll() is None, (tmp_path / "tm.out").read_text()[-2000:]
            obs.sendto(encode_pdu(RequestId(), h), tm_a)
            time.sleep(0.03)
            if receive():
                return
        raise AssertionError("terrain manager did not answer Request ID")

    players = [
        procs.dynfx(
            f"p{i}",
            "player",
            "--site",
            "1",
            "--host",
            str(20 + i),
            "--terrain-manager",
            "1:1",
            "--terrain-manager-addr",
            fmt(tm_a),
            "--bind",
            fmt(a),
            "--peer",
            fmt(tm_a),
            "--headless",
            "--reconcile-interval",
            "0.5",
            "--dump-matrix",
            str(tmp_path / f"p{i}.json"),
        )  # fmt: skip
        for i, a in enumerate(ps_a)
    ]
    n_det = 0
    for _cycle in range(KILLS):
        tm = start_tm()
        wait_ready(tm)
        kill_at = time.monotonic() + rng.uniform(0.05, 0.5)
        while time.monotonic() < kill_at:
            for _ in range(8):
                n_det += 1
                p = (rng.uniform(0, 1e4), rng.uniform(0, 1e4), 0.0)
                det = Detonation(firing_entity_id=(1, 30 + n_det % 3, 1), event_id=(1, 30, n_det % 65536),
                                 location=frame.point_to_ecef(p))  # fmt: skip
                obs.sendto(encode_pdu(det, h), tm_a)
            receive()
            time.sleep(0.004)
        tm.kill()
        tm.wait(10)
        time.sleep(0.02)
        receive()
    tm = start_tm()
    wait_ready(tm)
    time.sleep(3.0)  # players reconcile every 0.5 s
    for p in players:
        assert procs.stop(p) == 0
    assert procs.stop(tm) == 0
    receive()
    obs.close()

    assert reused == [], f"sequence numbers reused: {reused[:3]}"
    assert len(sent_changes) > KILLS * 5
    final = read_matrix(db)
    for owner, oid, seq in sent_changes:
        rec = final.get(owner, oid)
        assert rec is not None and rec.seq >= seq, f"change {owner} #{oid} seq {seq} was lost"
    ref = json.loads((tmp_path / "tm.json").read_text())
    assert ref == final.to_json()
    for i in range(2):
        assert json.loads((tmp_path / f"p{i}.json").read_text()) == ref, (
            f"player {i} did not converge"
        )
