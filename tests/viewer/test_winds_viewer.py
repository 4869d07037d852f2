"""The wind vector simulator's viewer: appendix B's keys, and offscreen runs of `dynfx winds`."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from dynfx.clouds import cloudfile
from dynfx.clouds.cloudfile import CloudDesign
from dynfx.viewer.eye import EyeState
from dynfx.viewer.winds import (
    AERIAL,
    EYE_LIMITS,
    START,
    TRAIL_POINTS,
    VIEWS,
    Trails,
    WindsTool,
    arrow_lines,
    clamp_eye,
)
from dynfx.winds.scenario import make_scenario


class FakeApp:
    def __init__(self) -> None:
        self.messages: list[str] = []

    def message(self, text: str, seconds: float = 3.0) -> None:
        self.messages.append(text)

    def mouse_xy(self) -> None:
        return None


def tool(puffs: int = 100) -> WindsTool:
    d = CloudDesign(puff_count=puffs, scale=40.0)
    c, s = d.puffs()
    t = WindsTool(d, make_scenario(c, s))
    t.app = FakeApp()  # type: ignore[assignment]
    return t


@pytest.mark.parametrize("key", ["f2", "f3", "f4", "f5"])
def test_boundary_views_look_at_their_boundaries(key: str) -> None:
    t = tool()
    t.on_key(key)
    assert t.eye.state == VIEWS[key].eye and t.view == VIEWS[key].name
    # the eye looks along +Y (into the world) from inside the eye's limits
    assert t.eye.state.heading == pytest.approx(0.0) and clamp_eye(t.eye.state) == t.eye.state


def test_views_point_at_the_thesis_boundaries() -> None:
    assert VIEWS["f2"].eye.pos[0] == 7000.0  # between the 2|3 (x 6000) and 3|4 (x 8000) boundaries
    assert VIEWS["f3"].eye.pos[:2] == (4000.0, 5000.0)  # the 6|7 boundary, second row
    assert VIEWS["f4"].eye.pos[:2] == (2000.0, 5000.0)  # 5|6
    assert VIEWS["f5"].eye.pos[0] == 3000.0  # between 0|1 (x 2000) and 1|2 (x 4000)


def test_b_lifts_the_limits_and_b_again_returns() -> None:
    t = tool()
    t.on_key("f3")
    before = t.eye.state
    t.on_key("b")
    assert t.aerial and t.eye.state == AERIAL.eye
    assert AERIAL.eye.pos[2] > EYE_LIMITS[2][1] and AERIAL.eye.pos[1] < 0  # outside the limits
    t.simulate(1 / 30, 1 / 30)
    assert t.eye.state.pos == AERIAL.eye.pos  # not clamped while aerial
    t.on_key("b")
    assert not t.aerial and t.eye.state == before


def test_in_the_world_the_eye_is_held_to_its_limits() -> None:
    t = tool()
    t.eye.state = EyeState(pos=(5000.0, 100.0, 10.0), heading=180.0, pitch=-60.0, speed=300.0)
    for _ in range(30):
        t.simulate(0.1, 0.1)
    x, y, z = t.eye.state.pos
    assert y == 0.0 and z == 3.0  # pinned at the edge and the 3 m floor
    assert clamp_eye(EyeState(pos=(-5.0, 20_000.0, 9000.0))).pos == (0.0, 10_000.0, 8000.0)


def test_f_t_v_toggle_boundaries_trails_arrows() -> None:
    t = tool()
    for key, attr in (("f", "show_boundaries"), ("t", "show_trails"), ("v", "show_arrows")):
        assert getattr(t, attr)
        t.on_key(key)
        assert not getattr(t, attr)
        t.on_key(key)
        assert getattr(t, attr)


def test_other_keys_go_to_the_eye() -> None:
    t = tool()
    t.on_key("arrow_up")
    assert t.eye.state.speed > 0
    assert START.eye.speed == 0


def test_the_simulation_runs_under_the_viewer() -> None:
    t = tool()
    p0 = t.state.position.copy()
    for i in range(60):
        t.simulate((i + 1) / 30, 1 / 30)
    assert t.state.step == 60 and t.state.count == 200
    assert not np.array_equal(p0, t.state.position)
    assert t.counts()["puffs"] == 1000


def test_trails_break_where_a_cloud_re_entered() -> None:
    tr = Trails(2)
    for k in range(5):
        restarted = np.array([k == 3, False])
        tr.add(np.array([[k, 0.0, 0.0], [k, 1.0, 0.0]]), restarted)
    pts, cols, pairs = tr.lines()
    assert pts.shape == (TRAIL_POINTS * 2, 3) and cols.shape[0] == pts.shape[0]
    seg = pts[pairs]
    c0 = seg[seg[:, 0, 1] == 0.0]
    c1 = seg[seg[:, 0, 1] == 1.0]
    assert len(c1) == 4 and len(c0) == 1  # cloud 0's trail restarts at its re-entry
    assert np.all(np.diff(seg[:, :, 0], axis=1) == 1.0)  # each segment joins consecutive samples


def test_arrows_point_downwind_with_length_by_speed() -> None:
    base = np.array([[0.0, 0.0, 30.0], [100.0, 0.0, 30.0]])
    wind = np.array([[10.0, 0.0, 0.0], [0.0, -5.0, 0.0]])
    pts, _, pairs = arrow_lines(base, wind)
    assert pairs.shape == (6, 2)
    shaft0 = pts[pairs[0]]
    shaft1 = pts[pairs[3]]
    assert shaft0[1, 0] - shaft0[0, 0] == pytest.approx(400.0)
    assert shaft1[1, 1] - shaft1[0, 1] == pytest.approx(-200.0)


# --- offscreen runs (Mesa llvmpipe) ----------------------------------------------------------


def run_winds(
    tmp_path: Path, cloud: Path, keys: str, frames: int, name: str
) -> tuple[subprocess.CompletedProcess[str], Path, dict[str, Any]]:
    shot, stats = tmp_path / f"{name}.png", tmp_path / f"{name}.json"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "dynfx",
            "winds",
            "-r",
            str(cloud),
            "--offscreen",
            "--frames",
            str(frames),
            "--size",
            "320x180",
            "--frame-rate",
            "5",
            "--keys",
            keys,
            "--screenshot",
            str(shot),
            "--stats",
            str(stats),
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    return r, shot, json.loads(stats.read_text())


@pytest.mark.gl
def test_offscreen_aerial_run_draws_the_world(tmp_path: Path) -> None:
    pytest.importorskip("panda3d")
    from PIL import Image

    cloud = cloudfile.save(CloudDesign(puff_count=100, scale=90.0), tmp_path / "c.json")
    _, shot, stats = run_winds(tmp_path, cloud, "b f1", 12, "aerial")
    last = stats["frames"][-1]
    assert last["counts"]["clouds"] == 200 and last["counts"]["puffs"] == 1000
    from dynfx.clouds.puff import sprite_puff

    # one sprite per puff
    assert last["counts"]["puff triangles"] == 1000 * sprite_puff().triangle_count
    img = np.asarray(Image.open(shot).convert("RGB"), dtype=np.int32)
    assert img.shape == (180, 320, 3)
    # boundaries drawn in yellow, arrows in blue, puffs in white over the green world
    yellow = (img[..., 0] > 180) & (img[..., 1] > 170) & (img[..., 2] < 140)
    blue = (img[..., 2] > 180) & (img[..., 0] < 90)
    white = img.min(axis=2) > 200
    assert yellow.sum() > 200 and blue.sum() > 20 and white.sum() > 50

    _, shot2, _ = run_winds(tmp_path, cloud, "b f", 12, "aerial-nocells")
    img2 = np.asarray(Image.open(shot2).convert("RGB"), dtype=np.int32)
    yellow2 = (img2[..., 0] > 180) & (img2[..., 1] > 170) & (img2[..., 2] < 140)
    assert yellow2.sum() < yellow.sum() / 4  # `f` hid the boundaries


@pytest.mark.gl
def test_escape_ends_the_run_early(tmp_path: Path) -> None:
    pytest.importorskip("panda3d")
    cloud = cloudfile.save(CloudDesign(puff_count=30, scale=40.0), tmp_path / "c.json")
    _, _, stats = run_winds(tmp_path, cloud, "f2 f3 f4 f5 t v escape", 50, "keys")
    assert len(stats["frames"]) == 7
    assert stats["frames"][-1]["counts"]["clouds"] == 50


@pytest.mark.gl
def test_offscreen_run_with_gridded_wind(tmp_path: Path) -> None:
    pytest.importorskip("panda3d")
    cloud = cloudfile.save(CloudDesign(puff_count=30, scale=60.0), tmp_path / "c.json")
    grib = Path(__file__).resolve().parents[1] / "data" / "winds" / "small.grib2"
    shot, stats = tmp_path / "g.png", tmp_path / "g.json"
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "dynfx",
            "winds",
            "-r",
            str(cloud),
            "--wind",
            str(grib),
            "--offscreen",
            "--frames",
            "6",
            "--size",
            "320x180",
            "--keys",
            "b v",
            "--screenshot",
            str(shot),
            "--stats",
            str(stats),
        ],
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    frames = json.loads(stats.read_text())["frames"]
    assert frames[-1]["counts"]["clouds"] == 50 and frames[-1]["counts"]["puffs"] == 1500
    assert shot.stat().st_size > 1000
