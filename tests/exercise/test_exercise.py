"""End to end: `dynfx exercise` as a user runs it — processes over loopback UDP, offscreen view."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest


def _base(k: int) -> str:
    # a distinct 127.x.y.10 per test and per process, so parallel runs never share an address
    return f"127.{100 + (os.getpid() % 100)}.{k}.10"


def run_exercise(
    out: Path, *extra: str, timeout: float = 240
) -> tuple[subprocess.CompletedProcess[str], dict]:
    r = subprocess.run(
        [sys.executable, "-m", "dynfx", "exercise", "--out", str(out), *extra],
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    report = out / "report.json"
    assert report.is_file(), r.stderr[-3000:]
    return r, json.loads(report.read_text())


def not_blank(path: Path) -> bool:
    from PIL import Image, ImageStat

    img = Image.open(path).convert("L")
    return max(ImageStat.Stat(img).stddev) > 3.0


def test_short_exercise_offscreen_converges_and_shows_every_effect(tmp_path: Path) -> None:
    out = tmp_path / "ex"
    r, doc = run_exercise(
        out,
        "--offscreen",
        "--duration",
        "10",
        "--settle",
        "6",
        "--late-join",
        "4",
        # every player's even shots go at targets, its odd ones make craters: at the default 3 s a
        # player that starts 4 s late on a loaded machine fires only its target shot in 10 s
        "--fire-interval",
        "2",
        "--size",
        "320x180",
        "--address-base",
        _base(1),
    )
    assert r.returncode == 0, r.stderr[-3000:]
    verdict = doc["verdict"]
    assert all(verdict.values()), verdict
    # every host's terrain equals the terrain manager's, and there is at least one crater
    tm = doc["terrain"]["manager_digest"]
    assert tm and set(doc["terrain"]["digests"].values()) == {tm}
    assert doc["terrain"]["craters"] >= 1
    late = doc["late_joiner"]
    assert late["converged"] and late["reconciliation_time_s"] is not None
    assert doc["explosions"], "at least one target exploded"
    assert all(len(v) == 1 for v in doc["explosions"].values())
    shots = doc["screenshots"]
    for caption in ("clouds", "crater", "explosion"):
        assert caption in shots, shots
        assert not_blank(out / shots[caption]), caption
    assert doc["frames"]["summary"]["mean_fps"] > 0
    assert (out / "frame_time.png").is_file() and (out / "pdu_rate.png").is_file()
    assert (out / "terrain.sqlite").stat().st_size > 0
    page = (out / "report.html").read_text()
    assert "Verdict" in page and "screenshots/explosion.png" in page
    # the capture holds Fire, Detonation, Entity State and the terrain PDUs
    kinds = set(doc["traffic"]["pdus_by_type"])
    assert {"Fire", "Detonation", "EntityState", "CreateModify", "RequestId", "ReplyId"} <= kinds
    assert "reports" not in r.stderr and "Traceback" not in r.stderr
    if shutil.which("tshark") is None:
        pytest.skip("tshark not installed: the pcap was not checked with it")
    t = subprocess.run(
        ["tshark", "-r", str(out / "traffic.pcap"), "-T", "fields", "-e", "dis.pdu_type"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert t.returncode == 0, t.stderr
    types = {line.split(",")[0] for line in t.stdout.split()}
    assert {"1", "2", "3"} <= types, "tshark dissects Entity State, Fire and Detonation"


def test_exercise_with_30_percent_loss_still_converges(tmp_path: Path) -> None:
    out = tmp_path / "lossy"
    r, doc = run_exercise(
        out,
        "--no-view",
        "--loss",
        "0.3",
        "--duration",
        "10",
        "--settle",
        "10",
        "--late-join",
        "4",
        "--fire-interval",
        "2",
        "--address-base",
        _base(2),
    )
    assert r.returncode == 0, (doc["verdict"], doc.get("explosions_missed"), r.stderr[-2000:])
    lost = sum(h.get("faults", {}).get("lost", 0) for h in doc["hosts"])
    assert lost > 0, "the receivers really dropped datagrams"
    assert doc["verdict"]["terrain identical on every host"], doc["terrain"]
    assert doc["verdict"]["late joiner converged"], doc["late_joiner"]
