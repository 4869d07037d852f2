"""Fire, smoke and missiles on screen, offscreen on the software renderer: checks that a blank, black
or flat picture cannot pass.

The pictures are made by ``tests/viewer/effects_pictures.py`` (tank.FLT in the blowup harness:
before the shot, during the fireball, 4 s after; the battlefield view beside a missile in flight).
With ``DYNFX_GALLERY=DIR`` they are made at 960x540 and copied into DIR under the gallery's names,
with the gallery's other pictures of the explosions (the battlefield view of an explosion, the
harness with shadows, four explosions at once), which are checked only then:
``DYNFX_GALLERY=docs/images pytest tests/viewer/test_effects_view.py`` renews docs/gallery.md's
"Explosions and missiles".
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("panda3d")

pytestmark = pytest.mark.gl

HERE = Path(__file__).resolve().parent
SKY = np.array([0.53, 0.70, 0.92])  # the shell's background
GALLERY = {
    "before": "blowup-before.png",
    "during": "blowup-during.png",
    "after": "blowup-after.png",
    "missile": "gallery-missile.png",
    "exercise-fire": "gallery-exercise-fire.png",
    "exercise-dust": "gallery-exercise-dust.png",
    "exercise-smoke": "gallery-exercise-smoke.png",
    "shadows": "blowup-shadows.png",
    "simultaneous": "blowup-simultaneous.png",
    "crater": "gallery-crater.png",
}


def gallery() -> Path | None:
    d = os.environ.get("DYNFX_GALLERY")
    return Path(d) if d else None


def make(kind: str, out: Path, model: Path) -> dict[str, str]:
    w, h = (960, 540) if gallery() else (320, 180)
    r = subprocess.run(
        [
            sys.executable,
            str(HERE / "effects_pictures.py"),
            kind,
            str(out),
            str(w),
            str(h),
            str(model),
        ],
        capture_output=True,
        text=True,
        timeout=240,
    )
    assert r.returncode == 0, r.stderr[-3000:]
    doc = json.loads(r.stdout.strip().splitlines()[-1])
    pictures: dict[str, str] = doc["pictures"]
    g = gallery()
    if g is not None:
        g.mkdir(parents=True, exist_ok=True)
        for name, path in pictures.items():
            shutil.copy(path, g / GALLERY[name])
    return pictures


def load(path: str | Path) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(path).convert("RGB"), dtype=np.float64) / 255.0


def warm(img: np.ndarray) -> np.ndarray:
    """Bright warm pixels: fire (white-yellow to orange), nothing else in these scenes."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return (r > 0.85) & (g > 0.4) & (r - b > 0.3)


@pytest.fixture(scope="module")
def blowup(tmp_path_factory: pytest.TempPathFactory, shared_data: Path) -> dict[str, np.ndarray]:
    out = tmp_path_factory.mktemp("effects")
    pictures = make("blowup", out, shared_data / "models" / "tank.FLT")
    return {name: load(path) for name, path in pictures.items()}


def model_mask(before: np.ndarray) -> np.ndarray:
    """Where the intact model is: neither sky nor ground (nor the red cross-hair, nor the
    parameter lines at the top)."""
    h = before.shape[0]
    ground = np.median(before[int(0.9 * h) :].reshape(-1, 3), axis=0)
    far_sky = np.abs(before - SKY).max(axis=2) > 0.08
    far_ground = np.abs(before - ground).max(axis=2) > 0.08
    cross = (before[..., 0] > 0.7) & (before[..., 1] < 0.35)
    mask = far_sky & far_ground & ~cross
    mask[: int(0.14 * h)] = False
    return mask


def test_the_model_is_lit_and_shaded_not_a_black_silhouette(blowup: dict[str, np.ndarray]) -> None:
    before = blowup["before"]
    model = model_mask(before)
    assert model.sum() > 0.01 * model.size  # tank.FLT is there, 22 m ahead
    lum = before.mean(axis=2)[model]
    assert (lum < 0.08).mean() < 0.05  # not black
    assert lum.std() > 0.06 and np.percentile(lum, 90) - np.percentile(lum, 10) > 0.2  # shaded
    assert len(np.unique(np.round(lum, 2))) > 20  # a spread of brightness, not one value


def test_the_fireball_is_bright_and_warm_and_gone_after_three_seconds(
    blowup: dict[str, np.ndarray],
) -> None:
    model = model_mask(blowup["before"])
    during, after = warm(blowup["during"]), warm(blowup["after"])
    assert warm(blowup["before"]).sum() == 0
    assert during.sum() > 2.0 * model.sum()  # the fireball is larger than the tank
    assert during[model].mean() > 0.5  # and in front of it
    assert after.sum() < 5


def test_the_smoke_is_grey_where_the_model_stood(blowup: dict[str, np.ndarray]) -> None:
    before, after = blowup["before"], blowup["after"]
    model = model_mask(before)
    sat = after.max(axis=2) - after.min(axis=2)
    lum = after.mean(axis=2)
    grey = (sat < 0.1) & (lum > 0.1) & (lum < 0.75)
    changed = np.abs(after - before).max(axis=2) > 0.08
    assert (grey & changed)[model].mean() > 0.5
    # above the wreck, where the sky was: the column
    h, w = after.shape[:2]
    ys, xs = np.nonzero(model)
    above = np.zeros_like(model)
    above[int(0.14 * h) : ys.min(), xs.min() : xs.max() + 1] = True
    sky_before = (np.abs(before - SKY).max(axis=2) < 0.05) & above
    assert sky_before.sum() > 50
    assert ((sat < 0.1) & (lum < 0.6))[sky_before].mean() > 0.5


def test_a_missile_in_flight_has_a_body_a_flame_and_a_trail(
    tmp_path: Path, shared_data: Path
) -> None:
    pictures = make("missile", tmp_path, shared_data / "models" / "tank.FLT")
    img = load(pictures["missile"])
    h, w = img.shape[:2]
    sat = img.max(axis=2) - img.min(axis=2)
    lum = img.mean(axis=2)
    trail = (sat < 0.12) & (lum > 0.62)  # white-grey smoke
    assert trail.sum() > 0.02 * h * w
    ys, xs = np.nonzero(trail)
    assert xs.max() - xs.min() > 0.5 * w  # a long trail across the picture
    assert warm(img).sum() > 0.002 * h * w  # the motor's flame
    # the body: grey, darker than the trail, in the trail's band, ahead of the trail's end
    body = (lum < 0.5) & (sat < 0.12)
    band = np.zeros_like(body)
    top, bottom = np.percentile(ys, 5), np.percentile(ys, 95)
    band[int(top) : int(bottom) + 1, int(np.percentile(xs, 95)) :] = True
    assert (body & band).sum() > 0.001 * h * w


def test_a_crater_close_up_is_a_shaded_bowl_in_dug_earth_on_the_flat_ground(
    tmp_path: Path, shared_data: Path
) -> None:
    img = load(make("crater", tmp_path, shared_data / "models" / "tank.FLT")["crater"])
    h, w = img.shape[:2]
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    lum = img.mean(axis=2)
    grass = (g > r + 0.03) & (g > b + 0.08)
    earth = (r > g + 0.02) & (r > b + 0.1)  # brown: the rim's dug earth and the bowl's soil
    middle = np.zeros_like(grass)
    middle[int(0.3 * h) : int(0.8 * h), int(0.25 * w) : int(0.75 * w)] = True
    assert grass[: int(0.3 * h)].mean() > 0.6  # the ground beyond is grass
    assert earth[middle].mean() > 0.5  # the crater and its ejecta fill the middle
    ground = np.median(lum[grass])
    soil = lum[middle & earth]
    assert np.percentile(soil, 5) < 0.6 * ground  # the bowl's shaded side and dark floor
    assert np.percentile(soil, 95) > ground  # the sunlit rim, lighter than the grass
    assert np.percentile(soil, 90) - np.percentile(soil, 10) > 0.15  # shaded, not one colour


PUFFS = """
import json
import numpy as np
from panda3d.core import loadPrcFileData, PNMImage
loadPrcFileData("", "window-type offscreen\\nload-display p3headlessgl\\nwin-size 160 120\\n"
                "audio-library-name null\\nframebuffer-alpha false\\nnotify-level error")
from direct.showbase.ShowBase import ShowBase
base = ShowBase()
base.setBackgroundColor(0, 0, 1, 1)
base.camLens.setFov(60)
base.camera.setPos(0, 0, 0)
from dynfx.explosions.particles import PuffFrame
from dynfx.viewer.effects import EffectPuffs, missile_geom

fx = EffectPuffs(base.render, 1)  # grows
f32 = lambda a: np.array(a, np.float32)
frame = PuffFrame(
    centres=f32([[-12, 60, 0], [12, 60, 0], [0, 120, 0]]),
    radii=f32([8, 8, 8]),
    colours=f32([[1.0, 0.2, 0.05, 1.0], [0.5, 0.5, 0.5, 1.0], [0.0, 1.0, 0.0, 1.0]]),
    glow=f32([1, 0, 0]),
    additive=f32([0, 0, 0]),
    turns=f32([0, 1, 2]),
)
fx.show(frame)
base.graphicsEngine.renderFrame(); base.graphicsEngine.renderFrame()
img = PNMImage(); base.win.getScreenshot(img)
px = lambda x, y: list(img.getXel(x, y))
geom = missile_geom().getGeom(0)
vdata = geom.getVertexData()
arr = np.frombuffer(memoryview(vdata.getArray(0)), np.float32).reshape(-1, 10)
print(json.dumps({"order": fx.order.tolist(), "looks": fx.looks().tolist(), "count": fx.count,
                  "left": px(52, 60), "right": px(108, 60), "behind": px(80, 60),
                  "corner": px(2, 2), "body": arr.tolist()}))
"""


def test_effect_puffs_draw_each_puff_in_its_own_colour_lit_or_glowing() -> None:
    r = subprocess.run([sys.executable, "-c", PUFFS], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-3000:]
    d = json.loads(r.stdout.strip().splitlines()[-1])
    assert d["count"] == 3 and d["order"][0] == 2  # the farthest first
    np.testing.assert_allclose(d["looks"][0], [0.0, 1.0, 0.0, 1.0])  # colours follow the order
    left, right, behind = (np.array(d[k]) for k in ("left", "right", "behind"))
    assert left[0] > 0.8 and left[1] < 0.4 and left[2] < 0.3  # the glowing red puff: red
    assert abs(right[0] - right[1]) < 0.05 and 0.15 < right[0] < 0.9 and right[2] < 0.9  # grey
    assert behind[1] > 0.3 and behind[0] < 0.2  # the far green puff, between them
    assert d["corner"] == [0.0, 0.0, 1.0]  # the background untouched
    body = np.array(d["body"])
    pos, nrm = body[:, 0:3], body[:, 3:6]
    radial = pos.copy()
    radial[:, 1] = 0.0
    tube = np.linalg.norm(radial, axis=1) > 0.05  # the body's vertices, not the fins' outer edge
    assert (np.einsum("ij,ij->i", radial[tube], nrm[tube]) >= -1e-6).all()  # normals outward


@pytest.mark.skipif(gallery() is None, reason="the gallery's other pictures: DYNFX_GALLERY=DIR")
def test_the_gallery_pictures_of_the_exercise_view_shadows_and_four_explosions(
    tmp_path: Path, shared_data: Path
) -> None:
    tank = shared_data / "models" / "tank.FLT"
    ex = {k: load(v) for k, v in make("exercise", tmp_path / "ex", tank).items()}
    assert warm(ex["exercise-fire"]).mean() > 0.02
    dust = ex["exercise-dust"]
    brown = (dust[..., 0] > dust[..., 2] + 0.08) & (dust[..., 0] > dust[..., 1])  # soil
    assert brown.mean() > 0.01 and warm(dust).sum() == 0
    smoke = ex["exercise-smoke"]
    sat = smoke.max(axis=2) - smoke.min(axis=2)
    assert ((sat < 0.06) & (smoke.mean(axis=2) < 0.5)).mean() > 0.05  # a grey column
    sh = load(make("shadows", tmp_path / "sh", tank)["shadows"])
    h = sh.shape[0]
    ground = sh[int(0.55 * h) :]
    lum = ground.mean(axis=2)
    assert (lum < 0.6 * np.median(lum)).mean() > 0.01  # shadows on the ground
    four = load(make("simultaneous", tmp_path / "four", tank)["simultaneous"])
    assert np.abs(four - SKY).max(axis=2).mean() > 0.1
