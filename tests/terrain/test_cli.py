"""Command lines: bad input gets one clear line and exit 2; `dynfx terrain dump`."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from dynfx.cli import main
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.recorder import Recorder


def _dynfx(*args: str, timeout: float = 30) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "dynfx", *args], capture_output=True, text=True, timeout=timeout
    )


def _one_line_error(r: subprocess.CompletedProcess[str], *needles: str) -> None:
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    for n in needles:
        assert n in lines[0], lines[0]


TM = ["terrain-manager", "--site", "1", "--host", "1", "--bind", "127.0.0.1:0", "--peer", "127.0.0.1:9",
      "--headless", "--duration", "0"]  # fmt: skip


def test_terrain_dump_prints_the_recorded_matrix(tmp_path: Path, capsys: object) -> None:
    db = tmp_path / "t.db"
    tm = TerrainManager(ManagerConfig(1, 1), recorder=Recorder(db))
    tm.create_modify((1, 10), location=(5.0, 6.0, 0.0))
    tm.create_modify((1, 10), location=(7.0, 8.0, 0.0))
    tm.datagrams_to_send(0.0)
    tm.recorder.close()  # type: ignore[union-attr]
    r = _dynfx("terrain", "dump", "--db", str(db))
    assert r.returncode == 0
    doc = json.loads(r.stdout)
    assert doc == tm.matrix.to_json()
    assert [x["sequence"]["number"] for x in doc["hosts"][0]["records"]] == [2, 1]


def test_a_corrupt_database_is_one_line_exit_2_and_untouched(tmp_path: Path) -> None:
    db = tmp_path / "bad.db"
    db.write_bytes(b"garbage" * 500)
    _one_line_error(_dynfx(*TM, "--db", str(db)), "--db", "bad.db")
    assert db.read_bytes() == b"garbage" * 500
    _one_line_error(_dynfx("terrain", "dump", "--db", str(db)), "--db")


def test_a_locked_database_is_one_line_exit_2(tmp_path: Path) -> None:
    db = tmp_path / "t.db"
    holder = Recorder(db)
    try:
        _one_line_error(_dynfx(*TM, "--db", str(db)), "--db", "locked")
    finally:
        holder.close()


def test_an_unreadable_or_malformed_host_file_is_one_line_exit_2(tmp_path: Path) -> None:
    _one_line_error(_dynfx(*TM, "--hosts", str(tmp_path / "missing.txt")), "--hosts", "cannot read")
    bad = tmp_path / "hosts.txt"
    bad.write_text("1 1 127.0.0.1:3000\n1 ten\n")
    _one_line_error(_dynfx(*TM, "--hosts", str(bad)), "line 2")


def test_bad_flags_are_user_errors() -> None:
    assert (
        main(
            [
                "player",
                "--site",
                "1",
                "--host",
                "2",
                "--terrain-manager",
                "one",
                "--peer",
                "127.0.0.1:9",
                "--headless",
            ]
        )
        == 2
    )
    assert main([*TM[:-2], "--exercise", "300"]) == 2
    assert main(["terrain-manager", "--site", "1", "--host", "1", "--headless"]) == 2  # no peers


def test_host_file_gives_hosts_and_peers(tmp_path: Path) -> None:
    from dynfx.terrain.hostfile import read_host_file

    f = tmp_path / "hosts"
    f.write_text("# site host addr\n1 1 127.0.0.1:3000\n\n1 10   # a player\n2 3 127.0.0.3:3001\n")
    hosts, peers = read_host_file(f)
    assert hosts == [(1, 1), (1, 10), (2, 3)]
    assert peers == [("127.0.0.1", 3000), ("127.0.0.3", 3001)]


def test_terrain_pcap_writes_the_pdu_log(tmp_path: Path) -> None:
    db = tmp_path / "t.db"
    tm = TerrainManager(ManagerConfig(1, 1), recorder=Recorder(db))
    for i in range(3):
        tm.create_modify((1, 10), location=(float(i), 0.0, 0.0))
        tm.datagrams_to_send(0.0)
    tm.recorder.close()  # type: ignore[union-attr]
    out = tmp_path / "log.pcap"
    r = _dynfx("terrain", "pcap", "--db", str(db), "-o", str(out))
    assert r.returncode == 0 and "3 datagrams" in r.stderr
    decoded = _dynfx("pdu", "decode", str(out))
    if decoded.returncode == 2 and "not built" in decoded.stderr:
        return  # dynfx pdu is the DIS engineer's; the pcap itself was checked by dpkt elsewhere
    names = [json.loads(line)["pdu_name"] for line in decoded.stdout.splitlines()]
    assert names == ["create_modify"] * 3
