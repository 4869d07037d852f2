"""`dynfx blowup` offscreen, driven by replayed keys as a person would drive it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("panda3d")

pytestmark = pytest.mark.gl


def dynfx(*args: str, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "dynfx", *args], capture_output=True, text=True, timeout=timeout
    )


def blowup(
    tmp: Path,
    name: str,
    models: list[tuple[str, str]],
    frames: int,
    keys: str = "",
    extra: tuple[str, ...] = (),
) -> tuple[subprocess.CompletedProcess[str], Path, Path, dict]:
    shot, dump, stats = tmp / f"{name}.png", tmp / f"{name}.npz", tmp / f"{name}.json"
    args = ["blowup"]
    for pos, model in models:
        args += ["-p", *pos.split(), "-f", model]
    args += [
        "--offscreen",
        "--size",
        "320x240",
        "--frames",
        str(frames),
        "--screenshot",
        str(shot),
        "--dump-fragments",
        str(dump),
        "--stats",
        str(stats),
        *extra,
    ]
    if keys:
        args += ["--keys", keys]
    out = dynfx(*args)
    assert out.returncode == 0, out.stderr
    return out, shot, dump, json.loads(stats.read_text())


def image(path: Path) -> np.ndarray:
    from matplotlib.image import imread

    return np.asarray(imread(str(path)))[..., :3]


def test_shooting_a_model_in_front_explodes_it(tmp_path: Path, shared_data: Path) -> None:
    tank = str(shared_data / "models" / "tank.FLT")
    _, before_png, before_npz, _ = blowup(tmp_path, "before", [("0 20 -1.5", tank)], frames=8)
    out, during_png, during_npz, stats = blowup(
        tmp_path, "during", [("0 20 -1.5", tank)], frames=30, keys="s"
    )
    assert "blowup: hit tank.FLT" in out.stdout
    assert "texture C:/Work/Vehicles/2S19/2s19_ru_desert.tga not found" in out.stderr
    last = stats["frames"][-1]["counts"]
    assert last["hits"] == 1 and last["explosions"] == 1 and last["moving fragments"] > 100
    a, b = image(before_png), image(during_png)
    # where the model was before (neither sky nor ground), most pixels are something else now
    sky = np.array([0.53, 0.70, 0.92])
    ground = np.median(a[200:].reshape(-1, 3), axis=0)
    model = (np.abs(a - sky).max(axis=2) > 0.08) & (np.abs(a - ground).max(axis=2) > 0.08)
    model[:60] = False  # not the parameter lines
    model[100:140, 140:180] = False  # not the cross-hair
    assert model.sum() > 500
    assert (a.sum(axis=2)[model] < 0.15).mean() < 0.05  # lit, not a black silhouette
    changed = np.abs(a - b).sum(axis=2) > 0.1
    assert changed[model].mean() > 0.5
    # the fragments moved away from where they were (the dump holds every corner)
    rest = np.load(before_npz)["positions"]
    now = np.load(during_npz)
    assert now["exploded"].tolist() == [True]
    assert np.allclose(now["rest_positions"], rest)
    moved = np.linalg.norm(now["positions"] - rest, axis=1)
    assert np.median(moved) > 0.05


def test_a_shot_at_empty_sky_is_a_miss(tmp_path: Path) -> None:
    # the teapot stands in front, but ten presses of keypad 8 aim the cross-hair above it
    keys = " ".join(["8"] * 10 + ["s"])
    out, shot, dump, stats = blowup(
        tmp_path, "miss", [("0 12 -1.5", "teapot")], frames=16, keys=keys
    )
    assert "blowup: miss" in out.stdout
    last = stats["frames"][-1]["counts"]
    assert last["misses"] == 1 and last["hits"] == 0 and last["explosions"] == 0
    d = np.load(dump)
    assert np.array_equal(d["positions"], d["rest_positions"])
    # the miss is said on screen: the message line (yellow text) at the bottom centre
    img = image(shot)
    h, w = img.shape[:2]
    bottom = img[int(0.8 * h) :, int(0.25 * w) : int(0.75 * w)]
    yellow = (bottom[..., 0] > 0.8) & (bottom[..., 1] > 0.8) & (bottom[..., 2] < 0.6)
    assert yellow.sum() > 20


def test_no_message_without_a_shot(tmp_path: Path) -> None:
    _, shot, _, _ = blowup(tmp_path, "quiet", [("0 12 -1.5", "teapot")], frames=3)
    img = image(shot)
    h, w = img.shape[:2]
    bottom = img[int(0.8 * h) :, int(0.25 * w) : int(0.75 * w)]
    yellow = (bottom[..., 0] > 0.8) & (bottom[..., 1] > 0.8) & (bottom[..., 2] < 0.6)
    assert yellow.sum() == 0


def test_turning_round_then_shooting_hits_the_model_behind(tmp_path: Path) -> None:
    # 180 one-degree heading presses would be long; a model 30 degrees to the right is enough
    keys = " ".join(["6"] * 30 + ["s"])
    out, _, _, stats = blowup(tmp_path, "turn", [("10 17.32 -1.5", "teapot")], frames=34, keys=keys)
    assert "blowup: hit teapot" in out.stdout, out.stdout


def test_two_explosions_at_once_each_independent(tmp_path: Path) -> None:
    models = [("0 12 -1.5", "teapot"), ("0 30 -1.5", "teapot"), ("30 0 -1.5", "teapot")]
    out, _, dump, stats = blowup(tmp_path, "two", models, frames=12, keys="s s")
    assert out.stdout.count("blowup: hit teapot") == 2  # the second shot passes the first's debris
    d = np.load(dump)
    assert d["exploded"].tolist() == [True, True, False]
    assert stats["frames"][-1]["counts"]["explosions"] == 2
    third = d["model"] == 2
    assert np.array_equal(d["positions"][third], d["rest_positions"][third])
    for m in (0, 1):
        sel = d["model"] == m
        assert np.linalg.norm(d["positions"][sel] - d["rest_positions"][sel], axis=1).max() > 0.5


def test_thesis_motion_runs_150_calls_and_stops(tmp_path: Path) -> None:
    _, _, d160, s160 = blowup(
        tmp_path,
        "t160",
        [("0 12 -1.5", "teapot")],
        frames=160,
        keys="s",
        extra=("--motion", "thesis", "--frame-rate", "60"),
    )
    _, _, d170, _ = blowup(
        tmp_path,
        "t170",
        [("0 12 -1.5", "teapot")],
        frames=170,
        keys="s",
        extra=("--motion", "thesis", "--frame-rate", "60"),
    )
    assert s160["frames"][-1]["counts"]["explosions"] == 0  # finished after 150 calls
    a, b = np.load(d160)["positions"], np.load(d170)["positions"]
    assert np.array_equal(a, b)
    assert np.linalg.norm(a - np.load(d160)["rest_positions"], axis=1).max() > 1.0


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["-p", "0", "10", "0", "-f", "/nonexistent/model.flt"], "model file not found"),
        (["-p", "0", "10", "0"], "-f MODEL is required"),
        (["-p", "0", "10", "0", "-p", "1", "1", "1", "-f", "teapot"], "come in pairs"),
    ],
)
def test_bad_input_is_one_line_and_exit_2(args: list[str], message: str) -> None:
    out = dynfx("blowup", *args, "--offscreen", "--frames", "1")
    assert out.returncode == 2
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and message in lines[0], out.stderr
    assert "Traceback" not in out.stderr


def test_a_model_without_triangles_is_refused(tmp_path: Path) -> None:
    egg = tmp_path / "points.egg"
    egg.write_text(
        "<VertexPool> vp { <Vertex> 0 { 0 0 0 } <Vertex> 1 { 1 0 0 } }\n"
        "<PointLight> { <VertexRef> { 0 1 <Ref> { vp } } }\n"
    )
    out = dynfx("blowup", "-p", "0", "10", "0", "-f", str(egg), "--offscreen", "--frames", "1")
    assert out.returncode == 2 and "no triangles or quads to explode" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
