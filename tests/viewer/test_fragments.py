"""FragmentNode: the vertex buffer holds exactly the fragments' corners, normals and colours; the
set's texture when its file loads; and offscreen, the fragments are drawn where the pose says."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("panda3d")

from dynfx.explosions.form import Binding, GeoSet, Primitive, convert  # noqa: E402
from dynfx.explosions.physical import EventId, PhysicalParams, advance_to, detonate  # noqa: E402
from dynfx.explosions.pose import fragment_normals, fragment_vertices  # noqa: E402
from dynfx.viewer.fragments import FragmentNode  # noqa: E402


def buffers(node: FragmentNode) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    out = []
    for i in range(node.node.getNumGeoms()):
        geom = node.node.getGeom(i)
        vdata = geom.getVertexData()
        dyn = np.frombuffer(memoryview(vdata.getArray(0)), dtype=np.float32).reshape(-1, 6)
        sta = np.frombuffer(memoryview(vdata.getArray(1)), dtype=np.float32).reshape(-1, 6)
        prim = geom.getPrimitive(0).makeCopy()
        prim.makeIndexed()
        idx = np.array(prim.getVertexList(), dtype=np.int64)
        out.append((dyn[:, 0:3], dyn[:, 3:6], sta[:, 0:4], idx))
    return out


def test_buffers_follow_the_pose_with_colours_in_each_binding() -> None:
    from panda3d.core import NodePath

    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 1], [2, 0, 0], [3, 0, 0], [2, 0, 1]], float)
    quads = np.array([[0, 1, 0], [1, 1, 0], [1, 1, 1], [0, 1, 1]], float)
    form = convert(
        [
            GeoSet(
                Primitive.TRIANGLES,
                tri,
                colors=np.array([[1, 0, 0, 1], [0, 1, 0, 1]]),
                color_binding=Binding.PER_PRIMITIVE,
            ),
            GeoSet(
                Primitive.QUADS,
                quads,
                colors=np.array([0.2, 0.3, 0.4, 1.0]),
                color_binding=Binding.OVERALL,
            ),
        ]
    )
    root = NodePath("root")
    node = FragmentNode(root, form)
    p = PhysicalParams()
    state = advance_to(p, detonate(form, (1, -1, 0.5), EventId(1, 1, 1), p), 0.4)
    node.update(state)
    verts, norms = fragment_vertices(form, state), fragment_normals(form, state)
    (v0, n0, c0, i0), (v1, n1, c1, i1) = buffers(node)
    assert np.allclose(v0, verts[0].reshape(-1, 3), atol=1e-5)
    assert np.allclose(n0, np.repeat(norms[0], 3, axis=0), atol=1e-6)
    assert np.allclose(c0, [[1, 0, 0, 1]] * 3 + [[0, 1, 0, 1]] * 3)
    assert np.array_equal(i0, np.arange(6))
    assert np.allclose(v1, verts[1].reshape(-1, 3), atol=1e-5)
    assert np.allclose(c1, [[0.2, 0.3, 0.4, 1.0]] * 4)
    assert np.array_equal(i1, [0, 1, 2, 0, 2, 3])  # a quad draws as two triangles of its corners
    assert node.triangles == 4


def quad_form(texture: str | None = None, colour: tuple[float, ...] = (1.0, 0.0, 0.0, 1.0)) -> Any:
    quad = np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], float)
    return convert(
        [
            GeoSet(
                Primitive.QUADS,
                quad,
                colors=np.array(colour),
                color_binding=Binding.OVERALL,
                texcoords=np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float),
                texture=texture,
            )
        ]
    )


def test_a_new_node_shows_the_intact_model_and_draws_its_triangles() -> None:
    from panda3d.core import NodePath

    form = quad_form()
    node = FragmentNode(NodePath("root"), form, name="wall")
    ((v, n, c, _),) = buffers(node)
    assert np.allclose(v, form.sets[0].positions.reshape(-1, 3), atol=1e-6)
    assert np.allclose(c, [[1, 0, 0, 1]] * 4)
    assert node.path.getName() == "wall" and node.triangles == 2


def test_a_texture_is_drawn_only_when_its_file_loads(tmp_path: Path) -> None:
    from panda3d.core import NodePath, TextureAttrib
    from PIL import Image

    png = tmp_path / "skin.png"
    Image.new("RGB", (4, 4), (0, 255, 0)).save(png)
    for texture, textured in ((str(png), True), (str(tmp_path / "missing.png"), False)):
        node = FragmentNode(NodePath("root"), quad_form(texture))
        state = node.node.getGeomState(0)
        assert state.hasAttrib(TextureAttrib) is textured, texture


def test_remove_takes_the_node_out_of_the_scene() -> None:
    from panda3d.core import NodePath

    root = NodePath("root")
    node = FragmentNode(root, quad_form())
    assert root.getNumChildren() == 1
    node.remove()
    assert root.getNumChildren() == 0


SCRIPT = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    from panda3d.core import loadPrcFileData, PNMImage
    loadPrcFileData("", "window-type offscreen\\nload-display p3headlessgl\\nwin-size 160 120\\n"
                    "audio-library-name null\\nframebuffer-alpha false\\nnotify-level error")
    from direct.showbase.ShowBase import ShowBase
    from dynfx.explosions.form import Binding, GeoSet, Primitive, convert
    from dynfx.explosions.physical import EventId, PhysicalParams, advance_to, detonate
    from dynfx.viewer.fragments import FragmentNode

    base = ShowBase()
    base.setBackgroundColor(0, 0, 1, 1)
    base.camLens.setFov(60)
    quad = np.array([[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], float)
    form = convert([GeoSet(Primitive.QUADS, quad, colors=np.array([1.0, 0, 0, 1]),
                           color_binding=Binding.OVERALL)])
    holder = base.render.attachNewNode("model")
    holder.setPos(0, 6, 0)
    node = FragmentNode(holder, form)

    def centre():
        base.graphicsEngine.renderFrame()
        base.graphicsEngine.renderFrame()
        img = PNMImage()
        base.win.getScreenshot(img)
        return list(img.getXel(80, 60))

    out = {"intact": centre()}
    p = PhysicalParams()
    node.update(advance_to(p, detonate(form, (0, 0, 0), EventId(1, 1, 1), p), 3.0))
    out["exploded"] = centre()
    json.dump(out, open(sys.argv[1], "w"))
    """
)


@pytest.mark.gl
def test_the_fragments_are_drawn_where_the_pose_puts_them(tmp_path: Path) -> None:
    out = tmp_path / "px.json"
    r = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(out)], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 0, r.stderr
    px = json.loads(out.read_text())
    assert px["intact"][0] > 0.5 and px["intact"][2] < 0.2, "the red quad fills the middle"
    assert px["exploded"][2] > 0.9, "blown away: the background shows through"
