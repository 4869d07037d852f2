"""What the battlefield view leaves out of a frame without changing its picture: the puffs wholly
outside the eye's view (:func:`dynfx.viewer.puffs.view_planes`, ``PuffField.update(view=)``),
and the water's instructions where the ground has none (the terrain's land shader).

Scene graph only (no window): Panda3D's nodes, lens and shaders are made without drawing.
"""

from __future__ import annotations

import numpy as np

from dynfx.terrain.heightfield import HeightField


def _eye(hpr: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> tuple[object, object, object]:
    from panda3d.core import NodePath, PerspectiveLens

    render = NodePath("render")
    eye = render.attachNewNode("eye")
    eye.setPos(10.0, 20.0, 30.0)
    eye.setHpr(*hpr)
    lens = PerspectiveLens()
    lens.setFov(60.0, 40.0)
    return render, eye, lens


def test_the_view_planes_keep_what_the_eye_sees_and_what_reaches_into_it() -> None:
    from dynfx.viewer.puffs import in_view, view_planes

    render, eye, lens = _eye(hpr=(90.0, 0.0, 0.0))  # heading 90: looking towards -x
    view = view_planes(eye, lens, render)
    here = np.array([10.0, 20.0, 30.0])
    centres = here + np.array(
        [
            [-100.0, 0.0, 0.0],  # straight ahead
            [100.0, 0.0, 0.0],  # behind
            [-100.0, 100.0, 0.0],  # 45 degrees to the side: outside a 60 degree view
            [-100.0, 0.0, 60.0],  # 31 degrees up: outside a 40 degree view
            [-100.0, 0.0, -60.0],  # as far down
            [-100.0, 100.0, 0.0],  # the same as the third, but large enough to reach in
            [1.0, 0.0, 0.0],  # just behind the eye, large enough to reach past it
        ]
    )
    radii = np.array([1.0, 1.0, 1.0, 1.0, 1.0, 60.0, 5.0])
    assert in_view(centres, radii, view).tolist() == [True, False, False, False, False, True, True]


def test_the_battlefield_draws_only_the_puffs_in_view_far_to_near() -> None:
    from dynfx.viewer.puffs import PuffField, in_view, view_planes

    render, eye, lens = _eye()
    field = PuffField(render, 8, camera=eye)
    rng = np.random.default_rng(4)
    centres = np.array([10.0, 20.0, 30.0]) + rng.uniform(-800.0, 800.0, (200, 3))
    sizes = rng.uniform(10.0, 60.0, 200)
    view = view_planes(eye, lens, render)
    field.update(centres, sizes, view=view)
    everything = PuffField(render, 8, camera=eye)
    everything.update(centres, sizes)
    seen = in_view(centres, sizes * 1.1, view)  # the sprite's corners reach past its radius
    assert 0 < field.count < everything.count
    assert set(field.order.tolist()) <= set(np.flatnonzero(seen).tolist())
    # the same puffs in the same order as the whole field's, less those out of view
    kept = set(field.order.tolist())
    assert field.order.tolist() == [i for i in everything.order.tolist() if i in kept]
    assert np.array_equal(field.instances()[:, :3], centres[field.order].astype(np.float32))


def test_ground_without_water_takes_the_land_shader() -> None:
    from panda3d.core import NodePath

    from dynfx.viewer.terrain_node import TerrainNode

    z = np.full((65, 97), 20.0, np.float32)
    z[:, :20] = -15.0  # the sea in the west: the first chunks' column
    ground = HeightField(z, 0.0, 0.0, 80.0)
    node = TerrainNode(NodePath("render"), ground)
    land = node._land_shader
    for key, levels in node._levels.items():
        wet = key[1] == 0
        for level in levels:
            assert (level.getShader() is None) == wet, (key, level)
            assert wet or level.getShader() == land
    assert node.surround is not None and node.surround.getShader() is None  # its west edge is sea
