"""``dynfx terrain-manager``: a short headless run and its summary, and bad input as one line."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from dynfx.terrain.recorder import Recorder

TM = ["terrain-manager", "--site", "1", "--host", "1", "--bind", "127.0.0.1:0", "--peer", "127.0.0.1:9",
      "--headless", "--duration", "0"]  # fmt: skip


def test_help(help_of: Callable[..., str]) -> None:
    text = help_of("terrain-manager")
    for flag in ("--site", "--host", "--hosts FILE", "--db PATH", "--damage FILE",
                 "--point-objects", "--transport", "--peer", "--headless", "--dump-matrix"):  # fmt: skip
        assert flag in text, flag


def test_headless_run_prints_its_summary_and_writes_its_files(
    tmp_path: Path, dynfx: Callable[..., Any]
) -> None:
    dump, db = tmp_path / "tm.json", tmp_path / "tm.sqlite"
    r = dynfx(*TM, "--dump-matrix", str(dump), "--db", str(db))
    assert r.returncode == 0, r.stderr[-2000:]
    summary = json.loads(r.stdout.strip().splitlines()[-1])
    assert summary["role"] == "terrain-manager" and summary["host"] == [1, 1]
    assert summary["records"] == 0 and summary["craters"] == 0
    assert summary["address"][0] == "127.0.0.1" and summary["address"][1] > 0
    assert json.loads(dump.read_text())["digest"] == summary["digest"]
    assert db.stat().st_size > 0


def test_a_corrupt_database_is_one_line_exit_2_and_untouched(
    tmp_path: Path, dynfx: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    db = tmp_path / "bad.db"
    db.write_bytes(b"garbage" * 500)
    one_line_error(dynfx(*TM, "--db", str(db)), "--db", "bad.db")
    assert db.read_bytes() == b"garbage" * 500


def test_a_locked_database_is_one_line_exit_2(
    tmp_path: Path, dynfx: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    db = tmp_path / "t.db"
    holder = Recorder(db)
    try:
        one_line_error(dynfx(*TM, "--db", str(db)), "--db", "locked")
    finally:
        holder.close()


def test_an_unreadable_or_malformed_host_file_is_one_line_exit_2(
    tmp_path: Path, dynfx: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    one_line_error(dynfx(*TM, "--hosts", str(tmp_path / "missing.txt")), "--hosts", "cannot read")
    bad = tmp_path / "hosts.txt"
    bad.write_text("1 1 127.0.0.1:3000\n1 ten\n")
    one_line_error(dynfx(*TM, "--hosts", str(bad)), "line 2")


def test_host_file_gives_hosts_and_peers(tmp_path: Path) -> None:
    from dynfx.terrain.hostfile import read_host_file

    f = tmp_path / "hosts"
    f.write_text("# site host addr\n1 1 127.0.0.1:3000\n\n1 10   # a player\n2 3 127.0.0.3:3001\n")
    hosts, peers = read_host_file(f)
    assert hosts == [(1, 1), (1, 10), (2, 3)]
    assert peers == [("127.0.0.1", 3000), ("127.0.0.3", 3001)]


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--exercise", "300"], ("--exercise must be 0..255", "300")),
        (["--site", "70000"], ("--site must be 0..65535",)),
        (["--max-datagram", "100"], ("--max-datagram",)),
        (["--bind", "nonsense"], ("--bind", "nonsense")),
        (["--damage", "/no/such/rules.json"], ("--damage", "cannot read")),
        (["--dump-matrix", "/no/such/dir/tm.json"], ("--dump-matrix", "does not exist")),
        # the exercise's hidden fault and status options
        (["--loss", "1"], ("--loss must be a fraction in [0, 1)", "1")),
        (["--reorder", "-0.1"], ("--reorder must be a fraction",)),
        (["--partition", "soon"], ("--partition", "START:SECONDS")),
        (["--partition", "3:0"], ("--partition", "SECONDS > 0")),
        (["--status", "/no/such/dir/s.json"], ("--status", "does not exist")),
    ],
)
def test_bad_flags_are_one_line(
    args: list[str],
    needles: tuple[str, ...],
    cli: Callable[..., Any],
    one_line_error: Callable[..., str],
) -> None:
    one_line_error(cli(*TM, *args), *needles)


def test_unicast_needs_a_peer(cli: Callable[..., Any], one_line_error: Callable[..., str]) -> None:
    one_line_error(cli("terrain-manager", "--site", "1", "--host", "1", "--headless"), "--peer")


def test_site_and_host_are_required(
    cli: Callable[..., Any], usage_error: Callable[..., str]
) -> None:
    usage_error(cli("terrain-manager", "--headless"), "--site")
    usage_error(cli(*TM, "--transport", "carrier-pigeon"), "--transport")


def test_the_exercises_hidden_options_fault_its_receive_side_and_write_its_status(
    tmp_path: Path, loopback: Callable[[int], str]
) -> None:
    import socket
    import subprocess
    import sys
    import time

    from dynfx.dis import Header, RequestId, encode_pdu
    from dynfx.exercise.convergence import read_status

    status = tmp_path / "tm.status.json"
    tm = (loopback(40), 3000)
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    probe.bind(("127.0.0.1", 0))
    # half of what it hears is lost, counted; its status file appears at once
    argv = ["terrain-manager", "--site", "1", "--host", "1", "--bind", f"{tm[0]}:{tm[1]}",
            "--peer", "{}:{}".format(*probe.getsockname()), "--headless", "--duration", "4",
            "--loss", "0.5", "--fault-seed", "4", "--status", str(status), "--terrain", "flat"]  # fmt: skip
    proc = subprocess.Popen([sys.executable, "-m", "dynfx", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)  # fmt: skip
    try:
        deadline = time.monotonic() + 20
        while read_status(status, pid=proc.pid) is None and time.monotonic() < deadline:
            time.sleep(0.05)
        s = read_status(status, pid=proc.pid)
        assert s is not None and s.name == "terrain-manager" and s.records == 0
        for _ in range(40):
            probe.sendto(encode_pdu(RequestId(entries=()), Header()), tm)
            time.sleep(0.01)
        out, err = proc.communicate(timeout=30)
    finally:
        probe.close()
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err[-2000:]
    summary = json.loads(out.strip().splitlines()[-1])
    faults = summary["faults"]
    assert 5 < faults["lost"] < 35, faults  # 40 Request IDs at 50 % loss
    assert summary["stats"]["pdus_in"]["request_id"] == 40 - faults["lost"]
