"""The ground (height field) over real processes: a terrain manager restarted from a recorder
that holds craters and a Deletion, and a player joining late, end with the same ground bits."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import pytest

from dynfx.dis.enums import ObjectType
from dynfx.terrain.elevation import DEFAULT_DEM, load_ground
from dynfx.terrain.frame import ORIGIN, Frame
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.recorder import Recorder

pytest.importorskip("rasterio")

Addrs = Procs = Any  # fixtures from tests/net/conftest.py


def fmt(a: tuple[str, int]) -> str:
    return f"{a[0]}:{a[1]}"


def summary_of(out: Path) -> dict[str, Any]:
    """The last JSON line a dynfx process printed (its summary at exit)."""
    lines = [ln for ln in out.read_text().splitlines() if ln.startswith("{")]
    assert lines, out.read_text()[-1500:]
    doc: dict[str, Any] = json.loads(lines[-1])
    return doc


def test_a_late_player_gets_the_terrain_managers_ground_after_a_deletion(
    tmp_path: Path, addrs: Addrs, procs: Procs
) -> None:
    ground = load_ground(DEFAULT_DEM, origin=ORIGIN).heightfield()
    base = ground.digest()
    db = tmp_path / "tm.db"
    rec = Recorder(db)
    tm = TerrainManager(
        ManagerConfig(1, 1), wall=time.time, recorder=rec, frame=Frame(*ORIGIN), ground=ground
    )
    made = []
    for i, (x, y) in enumerate([(4000.0, 5000.0), (4003.0, 5002.0), (6200.0, 3100.0)]):
        r = 3.0 + i
        made.append(
            tm.create_modify(
                (1, 7),
                object_type=ObjectType.CRATER,
                location=(x, y, 0.0),
                height=(-1.5, 0.0),
                length=(-r, r),
                width=(-r, r),
            )  # fmt: skip
        )
    with_three = ground.digest()
    first = made[0]
    assert first is not None
    tm.delete(first.owner, first.object_id)  # the first crater filled in again
    expected = ground.digest()
    assert len(ground.craters) == 2 and expected not in (base, with_three)
    tm.flush_recorder()
    rec.close()

    tm_a, p_a = addrs.new(), addrs.new()
    tm_p = procs.dynfx(
        "tm", "terrain-manager", "--site", "1", "--host", "1", "--bind", fmt(tm_a),
        "--headless", "--db", str(db), "--peer", fmt(p_a),
    )  # fmt: skip
    time.sleep(1.5)  # the manager has loaded its recorder and its DEM
    player = procs.dynfx(
        "p", "player", "--site", "1", "--host", "9", "--terrain-manager", "1:1",
        "--bind", fmt(p_a), "--peer", fmt(tm_a), "--headless", "--reconcile-interval", "0.5",
        "--duration", "4",
    )  # fmt: skip
    # 4 s from its start, however long a loaded machine takes to import and load the DEM
    assert player.wait(90) == 0
    assert procs.stop(tm_p) == 0
    tm_doc, p_doc = summary_of(tmp_path / "tm.out"), summary_of(tmp_path / "p.out")
    assert tm_doc["heightfield_digest"] == expected, "the manager rebuilt another ground"
    assert p_doc["digest"] == tm_doc["digest"], (tmp_path / "p.out").read_text()[-1500:]
    assert p_doc["heightfield_digest"] == expected
