"""The models' light and colours: the sun where Panda3D's light shines from, faces turned up lighter
than the sides, and never a black silhouette for a model without colour."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("panda3d")

from dynfx.explosions.form import Binding, PolygonSet  # noqa: E402
from dynfx.viewer.fragments import NEUTRAL, display_colours  # noqa: E402
from dynfx.viewer.lighting import Lighting  # noqa: E402


@pytest.mark.parametrize("hpr", [(35.0, -55.0, 0.0), (-30.0, -50.0, 0.0), (120.0, -20.0, 0.0)])
def test_the_sun_direction_is_where_the_directional_light_shines_from(
    hpr: tuple[float, float, float],
) -> None:
    from panda3d.core import NodePath

    node = NodePath("sun")
    node.setHpr(*hpr)
    shine = node.getQuat().getForward()  # a directional light shines along its node's forward
    towards = Lighting(sun_hpr=hpr).sun_direction()
    np.testing.assert_allclose(towards, -np.array([shine[0], shine[1], shine[2]]), atol=1e-6)
    assert towards[2] > 0.0  # above the horizon


def test_faces_up_are_lighter_than_sides_and_faces_down_are_not_black() -> None:
    lt = Lighting()
    up, side, down = (lt.brightness(np.array(n)) for n in ([0, 0, 1], [1, 0, 0], [0, 0, -1]))
    assert up.mean() > side.mean() and up.mean() > down.mean()
    assert down.min() > 0.3  # ambient and the ground's bounce
    sunny = lt.brightness(lt.sun_direction())
    assert sunny.mean() > up.mean()


def polys(colors: np.ndarray | None, binding: Binding, texture: str | None = None) -> PolygonSet:
    n = 2
    pos = np.zeros((n, 3, 3))
    pos[:, 1, 0] = 1.0
    pos[:, 2, 1] = 1.0
    tex = np.zeros((n, 3, 2)) if texture else None
    return PolygonSet(pos, np.tile([0.0, 0.0, 1.0], (n, 1)), colors, binding, tex, texture)


def test_a_model_without_colour_or_in_black_gets_the_neutral_material(tmp_path: Path) -> None:
    black = np.array([0.0, 0.0, 0.0, 1.0], np.float32)
    for s in (polys(None, Binding.OFF), polys(black, Binding.OVERALL)):
        c = display_colours(s)
        assert c.shape == (2, 3, 4)
        np.testing.assert_allclose(c[..., :3], np.broadcast_to(NEUTRAL, (2, 3, 3)), atol=1e-6)
        assert (c[..., 3] == 1.0).all()
    # tank.FLT's faces: black, to be multiplied by a texture; the texture there: white under it
    png = tmp_path / "t.png"
    png.write_bytes(b"not read here")
    c = display_colours(polys(black, Binding.OVERALL, str(png)))
    assert (c[..., :3] == 1.0).all()
    # a texture that does not exist: the neutral material again
    c = display_colours(polys(black, Binding.OVERALL, str(tmp_path / "missing.tga")))
    np.testing.assert_allclose(c[0, 0, :3], NEUTRAL, atol=1e-6)


def test_a_model_keeps_its_own_colours() -> None:
    own = np.array([[0.36, 0.4, 0.22, 1.0], [0.0, 0.0, 0.0, 1.0]], np.float32)  # olive, black
    c = display_colours(polys(own, Binding.PER_PRIMITIVE))
    np.testing.assert_allclose(c[0, :, :3], np.tile(own[0, :3], (3, 1)), atol=1e-6)
    assert (c[1, :, :3] == 0.0).all()  # a black part of a coloured model stays black
