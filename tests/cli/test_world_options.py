"""``--origin``, ``--terrain`` and ``--extent``, shared by every tool of one exercise: what they
make, and the refusals (one line, exit 2, nothing written) for bad elevation data or a bad box."""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from dynfx.cli._common import add_world_arguments, world_from_args
from dynfx.errors import UserError
from dynfx.terrain.frame import ORIGIN

rasterio = pytest.importorskip("rasterio")

SHARED = Path(__file__).resolve().parents[3] / "shared" / "data" / "terrain"
DTED = SHARED / "n33_w116_3arc_v2.dt1"


def world_of(*argv: str, default: str = "default") -> Any:
    p = argparse.ArgumentParser()
    add_world_arguments(p, default)
    return world_from_args(p.parse_args(list(argv)))


def no_crs_tif(path: Path) -> Path:
    """A GeoTIFF with heights but no coordinate reference system."""
    data = np.arange(100, dtype=np.int16).reshape(10, 10)
    with rasterio.open(
        path, "w", driver="GTiff", width=10, height=10, count=1, dtype="int16"
    ) as ds:
        ds.write(data, 1)
    return path


def test_the_default_battlefield_is_the_built_in_dem_at_the_default_origin() -> None:
    w = world_of()
    assert w.origin == ORIGIN and w.source == "default"
    x0, y0, x1, y1 = w.box
    # Monterey and Fort Ord: the thesis's 10 km east and north of the origin, and a margin
    assert x0 <= 0 and y0 <= 0 and x1 >= 10_000 and y1 >= 10_000
    g = w.ground
    assert g.cell == 80.0
    assert float(g.elevation(0.0, 0.0)) == pytest.approx(12.0, abs=3.0)  # NPS reads 12 m
    assert float(g.elevation(2000.0, 8000.0)) < 0.0  # Monterey Bay: water is kept as data
    assert float(g.elevation(8000.0, 5000.0)) > 40.0  # the Fort Ord hills


def test_flat_is_todays_world_and_extent_sizes_it() -> None:
    w = world_of("--terrain", "flat")
    assert w.box == (0.0, 0.0, 10_000.0, 10_000.0) and w.flat_ground
    assert float(np.abs(w.ground.z).max()) == 0.0
    w = world_of("--terrain", "flat", "--extent", "4000", "--origin", "33.5", "-115.5")
    assert w.box == (0.0, 0.0, 4000.0, 4000.0) and w.origin == (33.5, -115.5, 0.0)


@pytest.mark.skipif(not DTED.exists(), reason="needs ../shared/data/terrain")
def test_a_dem_without_origin_is_centred_and_extent_crops_it() -> None:
    w = world_of("--terrain", str(DTED), "--extent", "8000")
    lat, lon, _ = w.origin
    assert lat == pytest.approx(33.5, abs=0.01) and lon == pytest.approx(-115.5, abs=0.01)
    x0, y0, x1, y1 = w.box
    assert x1 - x0 <= 8000 and y1 - y0 <= 8000 and x1 - x0 >= 7800
    assert x0 < 0 < x1 and y0 < 0 < y1


def test_a_saved_ground_comes_back_bit_for_bit(tmp_path: Path) -> None:
    w = world_of("--extent", "3000")
    w.save(tmp_path / "ground.npz")
    back = world_of("--terrain", str(tmp_path / "ground.npz"))
    assert back.origin == w.origin and back.ground.digest() == w.ground.digest()
    with pytest.raises(UserError, match="keeps its own origin"):
        world_of("--terrain", str(tmp_path / "ground.npz"), "--origin", "36", "-121")
    (tmp_path / "bad.npz").write_bytes(b"not a zip")
    with pytest.raises(UserError, match="not a dynfx ground file"):
        world_of("--terrain", str(tmp_path / "bad.npz"))


def _bad_inputs(tmp: Path) -> list[tuple[list[str], tuple[str, ...]]]:
    text = tmp / "notes.txt"
    text.write_text("these are not heights\n")
    locked = tmp / "locked.tif"
    locked.write_bytes((Path(__file__).parent / "conftest.py").read_bytes())
    locked.chmod(0)
    return [
        (
            ["--terrain", str(no_crs_tif(tmp / "nocrs.tif"))],
            ("nocrs.tif", "no coordinate reference system"),
        ),
        (["--origin", "40.0", "-100.0"], ("outside",)),
        (["--extent", "50000"], ("50000",)),
        (["--terrain", str(text)], ("notes.txt",)),
        (["--terrain", str(tmp / "missing.tif")], ("missing.tif", "no such file")),
        (["--origin", "36.6"], ("--origin takes LAT LON [ALT]",)),
        (["--origin", "136.6", "-121.9"], ("--origin", "not a latitude")),
        (["--extent", "-5"], ("--extent must be a positive",)),
    ] + ([(["--terrain", str(locked)], ("locked.tif",))] if os.geteuid() != 0 else [])


@pytest.mark.parametrize("tool", ["exercise", "terrain-manager", "player"])
def test_bad_world_options_are_one_line_and_nothing_is_written(
    tool: str,
    tmp_path: Path,
    cli: Callable[..., Any],
    one_line_error: Callable[..., str],
) -> None:
    out = tmp_path / "ex"
    common = {
        "exercise": ["exercise", "--no-view", "--out", str(out)],
        "terrain-manager": ["terrain-manager", "--site", "1", "--host", "1", "--headless",
                            "--peer", "127.0.0.1:3999", "--db", str(out / "tm.db")],
        "player": ["player", "--site", "1", "--host", "2", "--terrain-manager", "1:1",
                   "--headless", "--peer", "127.0.0.1:3999"],
    }[tool]  # fmt: skip
    for args, needles in _bad_inputs(tmp_path):
        one_line_error(cli(*common, *args), *needles)
        assert not out.exists(), (args, "a refused tool writes nothing")
