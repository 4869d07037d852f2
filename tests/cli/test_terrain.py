"""``dynfx terrain dump --db PATH`` (the thesis's printMatrix), ``dynfx terrain pcap``, and the
elevation files' ``dynfx terrain info FILE`` and ``dynfx terrain height FILE LAT LON ...``."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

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


# --- elevation files: info and height ----------------------------------------------------------


@pytest.fixture
def monterey(shared_data: Path) -> Path:
    pytest.importorskip("rasterio")
    return shared_data / "terrain" / "monterey_80m_lcc.tif"


def test_help_names_the_elevation_actions(help_of: Callable[..., str]) -> None:
    assert "info" in help_of("terrain") and "height" in help_of("terrain")
    assert "--json" in help_of("terrain", "info")
    assert "FILE LAT LON [LAT LON ...]" in help_of("terrain", "height")


def test_info_prints_a_short_table(monterey: Path, cli: Callable[..., Any]) -> None:
    r = cli("terrain", "info", str(monterey))
    assert r.returncode == 0 and r.stderr == "", r
    rows = dict(line.split(None, 1) for line in r.stdout.splitlines())
    assert "Lambert_Conformal_Conic_2SP" in rows["CRS"]
    assert rows["bounds"] == "lat 36.45792 .. 37.20116, lon -122.33072 .. -121.58187"
    assert rows["size"] == "831 x 1030 cells, int16"
    assert rows["cell"].startswith("80 x 80 metre (about 80.0 x 80.0 m)")
    assert rows["elevation"] == "-2755 .. 1150 m"
    assert rows["nodata"] == "-32768, 0.12 % of the cells"


def test_info_json_is_elevation_info(monterey: Path, cli: Callable[..., Any]) -> None:
    from dynfx.terrain.elevation import info

    r = cli("terrain", "info", str(monterey), "--json")
    assert r.returncode == 0 and r.stderr == ""
    assert json.loads(r.stdout) == info(monterey).to_json()


def test_height_prints_one_value_per_point(monterey: Path, cli: Callable[..., Any]) -> None:
    from dynfx.terrain.elevation import heights_at

    pts = ["36.5967", "-121.875", "37.1106", "-121.8438", "36.70", "-121.95"]
    r = cli("terrain", "height", str(monterey), *pts)
    assert r.returncode == 0 and r.stderr == "", r
    want = heights_at(monterey, [36.5967, 37.1106, 36.70], [-121.875, -121.8438, -121.95])
    assert r.stdout.splitlines() == [f"{v:.2f}" for v in want]
    nps, loma, bay = (float(v) for v in r.stdout.split())
    assert abs(nps - 12.0) < 1.0 and abs(loma - 1150.0) < 5.0 and bay < 0.0  # the bay: seabed
    j = cli("terrain", "height", str(monterey), *pts[:2], "--json")
    assert j.returncode == 0
    doc = json.loads(j.stdout)
    assert doc["points"] == [{"lat": 36.5967, "lon": -121.875, "height_m": want[0]}]


def test_elevation_mistakes_are_one_line_and_print_nothing(
    monterey: Path, tmp_path: Path, cli: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    text = tmp_path / "notes.txt"
    text.write_text("hello\n")
    cases = [
        (("info", str(tmp_path / "none.tif")), ("none.tif", "no such file")),
        (("info", str(text)), ("notes.txt", "not an elevation raster")),
        (("height", str(text), "36.6", "-121.9"), ("notes.txt", "not an elevation raster")),
        (("height", str(monterey), "40", "-121.9"), ("(40.000000, -121.900000)", "outside")),
        (("height", str(monterey), "36.6", "-121.9", "95", "0"), ("95.0", "not a latitude")),
    ]
    for argv, needles in cases:
        r = cli("terrain", *argv)
        one_line_error(r, *needles)
        assert r.stdout == ""


def test_height_needs_pairs_of_numbers(
    monterey: Path, cli: Callable[..., Any], usage_error: Callable[..., str]
) -> None:
    usage_error(cli("terrain", "height", str(monterey), "36.6"), "pairs", "1 numbers")
    usage_error(cli("terrain", "height", str(monterey), "36.6", "-121.9", "37"), "pairs")
    usage_error(cli("terrain", "height", str(monterey), "north", "-121.9"), "invalid float")
    usage_error(cli("terrain", "height", str(monterey)), "LAT LON")
    usage_error(cli("terrain", "info"), "FILE")


def test_elevation_errors_from_a_real_process(
    tmp_path: Path, dynfx: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    pytest.importorskip("rasterio")
    r = dynfx("terrain", "info", str(tmp_path / "gone.dt1"))
    one_line_error(r, "gone.dt1", "no such file")
    assert r.stdout == ""
