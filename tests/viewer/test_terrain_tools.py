"""The winds viewer and the blowup harness on a world with real ground: the models stand on it,
the eye and the wind arrows stay above it, and (offscreen) the ground is drawn."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from dynfx.clouds.cloudfile import CloudDesign
from dynfx.terrain.heightfield import HeightField
from dynfx.terrain.world import World
from dynfx.viewer.eye import EyeState
from dynfx.viewer.winds import EYE_LIMITS, WindsTool, clamp_eye
from dynfx.winds.scenario import make_scenario

pytest.importorskip("panda3d")


def hills() -> World:
    x = np.arange(126) * 80.0
    X, Y = np.meshgrid(x, x)
    z = 150.0 + 120.0 * np.sin(X / 1300.0) * np.cos(Y / 1700.0)
    return World((36.6, -121.9, 0.0), HeightField(z.astype(np.float32), 0.0, 0.0, 80.0), "hills")


def test_clamp_eye_keeps_the_eye_above_a_floor() -> None:
    eye = EyeState(pos=(100.0, 100.0, 10.0), heading=0.0, pitch=0.0)
    assert clamp_eye(eye) == eye
    assert clamp_eye(eye, floor=250.0).pos == (100.0, 100.0, 250.0)
    assert clamp_eye(eye, floor=-50.0).pos[2] == max(10.0, EYE_LIMITS[2][0])


def test_the_winds_viewer_keeps_its_eye_and_arrows_above_real_ground() -> None:
    world = hills()
    d = CloudDesign(puff_count=5, scale=40.0)
    c, s = d.puffs()

    class App:
        def mouse_xy(self) -> None:
            return None

    tool = WindsTool(d, make_scenario(c, s), world=world)
    tool.app = App()  # type: ignore[assignment]
    tool.eye.state = EyeState(pos=(3000.0, 3000.0, 5.0), heading=0.0, pitch=0.0)
    tool.simulate(0.1, 0.1)
    x, y, z = tool.eye.state.pos
    assert z >= tool.ground_height(x, y) + EYE_LIMITS[2][0] - 1e-6
    pts, _, _ = tool._arrows()
    mid = pts.reshape(-1, 4, 3)[:, :2].mean(axis=1).astype(np.float64)  # each shaft's middle
    ground = world.ground.height(mid[:, 0], mid[:, 1])
    np.testing.assert_allclose(mid[:, 2], ground + 30.0, atol=0.01)  # ARROW_HEIGHT above it
    flat = WindsTool(d, make_scenario(c, s), world=World.flat())
    assert flat.terrain_ground is None and flat.ground_height(3000.0, 3000.0) == 0.0


def test_blowup_models_stand_on_the_ground_and_the_eye_starts_above_it(tmp_path: Path) -> None:
    from dynfx.exercise.targets import write_target_model
    from dynfx.viewer.blowup import BlowupTool
    from dynfx.viewer.models import load_explodable

    model = str(write_target_model(tmp_path / "target.egg"))
    form = load_explodable(model)
    world = hills()
    tool = BlowupTool([(model, form, (2000.0, 2040.0, 0.0))], world=world)
    h = float(world.ground.height(np.array([2000.0]), np.array([2040.0]))[0])
    bottom = min(0.0, float(form.bounds()[0][2]))
    assert tool.targets[0].position[2] == pytest.approx(h - bottom)
    assert tool.eye[2] >= float(world.ground.height(np.array([0.0]), np.array([0.0]))[0]) + 1.7
    flat = BlowupTool([(model, form, (2000.0, 2040.0, 0.0))], world=World.flat())
    assert flat.targets[0].position[2] == 0.0 and flat.ground is None


SCRIPT = textwrap.dedent(
    """
    import sys
    from pathlib import Path
    sys.path.insert(0, sys.argv[2])
    from test_terrain_tools import hills
    from dynfx.clouds.cloudfile import CloudDesign
    from dynfx.exercise.targets import write_target_model
    from dynfx.viewer.blowup import BlowupTool
    from dynfx.viewer.models import load_explodable
    from dynfx.viewer.shell import ViewerApp, ViewerOptions
    from dynfx.viewer.winds import WindsTool
    from dynfx.winds.scenario import make_scenario

    out, which = Path(sys.argv[1]), sys.argv[3]
    world = hills()
    if which == "winds":
        d = CloudDesign(puff_count=5, scale=40.0)
        c, s = d.puffs()
        tool = WindsTool(d, make_scenario(c, s), world=world)
    else:
        model = str(write_target_model(out / "target.egg"))
        tool = BlowupTool([(model, load_explodable(model), (0.0, 30.0, 0.0))], world=world)
    ViewerApp(tool, ViewerOptions(offscreen=True, size=(320, 180), frames=3,
                                  screenshot=out / f"{which}.png")).run()
    """
)


@pytest.mark.gl
@pytest.mark.parametrize("name", ["winds", "blowup"])
def test_winds_and_blowup_draw_the_ground_offscreen(tmp_path: Path, name: str) -> None:
    from PIL import Image

    r = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(tmp_path), str(Path(__file__).parent), name],
        capture_output=True,
        text=True,
        timeout=240,
    )
    if r.returncode != 0 and "OpenGL" in r.stderr:
        pytest.skip(f"no offscreen OpenGL here: {r.stderr.strip()[-300:]}")
    assert r.returncode == 0, r.stderr[-3000:]
    img = np.asarray(Image.open(tmp_path / f"{name}.png").convert("RGB"), np.float64) / 255
    low = img[int(0.7 * img.shape[0]) :]  # the bottom of the picture: ground, not sky
    green = low[..., 1] > low[..., 2] + 0.05
    assert green.mean() > 0.5
    if name == "winds":  # from 1 km up: lit relief, not one flat colour
        assert low.mean(axis=2).std() > 0.005
