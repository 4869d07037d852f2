"""``dynfx terrain dump --db PATH`` (the thesis's printMatrix) and ``dynfx terrain pcap``."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.recorder import Recorder


def wall() -> float:  # a fake wall clock: the times of the recorded PDU log
    return 1_700_000_000.0


def _recorded(db: Path, n: int) -> TerrainManager:
    tm = TerrainManager(ManagerConfig(1, 1), wall=wall, recorder=Recorder(db))
    for i in range(n):
        tm.create_modify((1, 10), location=(float(i), 0.0, 0.0))
        tm.datagrams_to_send(0.0)
    tm.recorder.close()  # type: ignore[union-attr]
    return tm


def test_help(help_of: Callable[..., str]) -> None:
    text = help_of("terrain")
    assert "dump" in text and "pcap" in text
    assert "--db PATH" in help_of("terrain", "dump")
    assert "-o PCAP" in help_of("terrain", "pcap")


def test_terrain_dump_prints_the_recorded_matrix(tmp_path: Path, dynfx: Callable[..., Any]) -> None:
    db = tmp_path / "t.db"
    tm = TerrainManager(ManagerConfig(1, 1), wall=wall, recorder=Recorder(db))
    tm.create_modify((1, 10), location=(5.0, 6.0, 0.0))
    tm.create_modify((1, 10), location=(7.0, 8.0, 0.0))
    tm.datagrams_to_send(0.0)
    tm.recorder.close()  # type: ignore[union-attr]
    r = dynfx("terrain", "dump", "--db", str(db))
    assert r.returncode == 0
    doc = json.loads(r.stdout)
    assert doc == tm.matrix.to_json()
    assert [x["sequence"]["number"] for x in doc["hosts"][0]["records"]] == [2, 1]


def test_dump_of_a_missing_or_corrupt_database_is_one_line(
    tmp_path: Path, dynfx: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    one_line_error(dynfx("terrain", "dump", "--db", str(tmp_path / "none.db")), "--db", "none.db")
    db = tmp_path / "bad.db"
    db.write_bytes(b"garbage" * 500)
    one_line_error(dynfx("terrain", "dump", "--db", str(db)), "--db")
    assert db.read_bytes() == b"garbage" * 500


def test_terrain_pcap_writes_the_pdu_log(tmp_path: Path, dynfx: Callable[..., Any]) -> None:
    db = tmp_path / "t.db"
    _recorded(db, 3)
    out = tmp_path / "log.pcap"
    r = dynfx("terrain", "pcap", "--db", str(db), "-o", str(out))
    assert r.returncode == 0 and "3 datagrams" in r.stderr
    decoded = dynfx("pdu", "decode", str(out))
    assert decoded.returncode == 0, decoded.stderr
    names = [json.loads(line)["pdu_name"] for line in decoded.stdout.splitlines()]
    assert names == ["create_modify"] * 3


def test_pcap_to_a_missing_folder_is_one_line(
    tmp_path: Path, cli: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    db = tmp_path / "t.db"
    _recorded(db, 1)
    one_line_error(
        cli("terrain", "pcap", "--db", str(db), "-o", str(tmp_path / "no" / "x.pcap")),
        "-o",
        "cannot write",
    )


def test_terrain_needs_an_action_and_a_db(
    cli: Callable[..., Any], usage_error: Callable[..., str]
) -> None:
    usage_error(cli("terrain"), "ACTION")
    usage_error(cli("terrain", "dump"), "--db")
    usage_error(cli("terrain", "pcap", "--db", "x.db"), "-o")
