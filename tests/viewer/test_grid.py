"""The 2D grid view, offscreen: craters drawn where the matrix says, deleted ones hidden, on the
flat world's plain ground (``--terrain flat``) and on the default DEM's relief map."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.recorder import Recorder

pytestmark = pytest.mark.gl
SIZE = (320, 240)


def wall() -> float:
    """A fixed wall clock: the DIS timestamps do not matter here."""
    return 0.0


def _image(path: Path) -> object:
    mpimg = pytest.importorskip("matplotlib.image")
    return mpimg.imread(path)


def _pixel(
    img: object, x: float, y: float, box: tuple[float, float, float, float] | None = None
) -> tuple[float, float, float]:
    from dynfx.viewer.grid import THESIS_BOX, world_to_pixel

    c, r = world_to_pixel(x, y, SIZE, box or THESIS_BOX)
    px = img[int(r), int(c)]  # type: ignore[index]
    return float(px[0]), float(px[1]), float(px[2])


def _run(db: Path, shot: Path, *extra: str, terrain: str = "flat") -> str:
    r = subprocess.run(
        [sys.executable, "-m", "dynfx", "terrain-manager", "--site", "1", "--host", "1", "--db", str(db),
         "--bind", "127.0.0.1:0", "--peer", "127.0.0.1:9", "--offscreen", "--frames", "4",
         "--size", f"{SIZE[0]}x{SIZE[1]}", "--screenshot", str(shot), "--terrain", terrain, *extra],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    if r.returncode != 0 and "OpenGL" in r.stderr:
        pytest.skip(f"no offscreen OpenGL here: {r.stderr.strip()}")
    assert r.returncode == 0, r.stderr
    return r.stdout


def test_grid_shows_craters_and_buildings_and_hides_deleted_ones(tmp_path: Path) -> None:
    db = tmp_path / "t.db"
    tm = TerrainManager(ManagerConfig(1, 1), wall=wall, recorder=Recorder(db))
    tm.create_modify(
        (1, 10), object_type=1, location=(5500.0, 4500.0, 0.0), length=(-20, 20), width=(-20, 20)
    )
    tm.create_modify(
        (1, 1), object_type=4, location=(2500.0, 7500.0, 0.0), length=(-20, 20), width=(-20, 20)
    )
    tm.datagrams_to_send(0.0)
    tm.recorder.close()  # type: ignore[union-attr]
    shot = tmp_path / "before.png"
    _run(db, shot)
    img = _image(shot)
    crater = _pixel(img, 5500.0, 4500.0)
    building = _pixel(img, 2500.0, 7500.0)
    ground = _pixel(img, 3500.0, 3300.0)
    assert crater[0] > crater[2] + 0.2 and crater[0] > ground[0] + 0.2  # brown
    assert min(building) > 0.55  # grey-white square
    assert ground[1] > ground[0] and max(ground) < 0.4  # dark green ground
    # key d: a test Deletion of the newest object (the building): it disappears from the grid
    shot2 = tmp_path / "after.png"
    out = _run(db, shot2, "--keys", "d")
    img2 = _image(shot2)
    assert max(_pixel(img2, 2500.0, 7500.0)) < 0.4
    assert _pixel(img2, 5500.0, 4500.0)[0] > 0.4
    assert '"records": 2' in out


def test_grid_draws_the_default_dems_relief_with_the_sea_and_the_icons_on_top(
    tmp_path: Path,
) -> None:
    pytest.importorskip("rasterio")
    db = tmp_path / "t.db"
    tm = TerrainManager(ManagerConfig(1, 1), wall=wall, recorder=Recorder(db))
    tm.create_modify(
        (1, 10), object_type=1, location=(7000.0, 2500.0, 0.0), length=(-20, 20), width=(-20, 20)
    )
    tm.datagrams_to_send(0.0)
    tm.recorder.close()  # type: ignore[union-attr]
    shot = tmp_path / "dem.png"
    out = _run(db, shot, terrain="default")
    box = tuple(json.loads(out.splitlines()[-1])["world"]["box"])
    img = _image(shot)
    bay = _pixel(img, 500.0, 8500.0, box)  # Monterey Bay, north-west of the origin
    land = _pixel(img, 7500.0, 1500.0, box)  # the hills south-east
    crater = _pixel(img, 7000.0, 2500.0, box)
    assert bay[2] > bay[0] + 0.15  # blue
    assert land[1] > land[2]  # tinted land
    assert crater[0] > crater[2] + 0.2  # the brown crater icon over the map
