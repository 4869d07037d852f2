"""FragmentNode: its buffers place exactly the fragments' corners and normals (the static corners
turned and moved by the pose buffer, as the vertex shader does) with their colours; the set's
texture when its file loads; and offscreen, the fragments are drawn where the pose says."""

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
from dynfx.explosions.pose import fragment_normals, fragment_vertices, rotate  # noqa: E402
from dynfx.viewer.fragments import FragmentNode  # noqa: E402


def buffers(node: FragmentNode) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """Per set: the corners and normals where the vertex shader puts them (the static rows
    turned and moved by the pose buffer's fragment, as the shader does), colours, indices."""
    poses = node.pose_rows().astype(np.float64)
    out = []
    for i in range(node.node.getNumGeoms()):
        geom = node.node.getGeom(i)
        vdata = geom.getVertexData()
        rows = np.frombuffer(memoryview(vdata.getArray(0)), dtype=np.float32).reshape(-1, 13)
        pose = poses[rows[:, 12].astype(np.int64)]
        q = pose[:, 1, :]
        corners = pose[:, 0, 0:3] + rotate(q, rows[:, 0:3].astype(np.float64))
        normals = rotate(q, rows[:, 3:6].astype(np.float64))
        prim = geom.getPrimitive(0).makeCopy()
        prim.makeIndexed()
        idx = np.array(prim.getVertexList(), dtype=np.int64)
        out.append((corners, normals, rows[:, 6:10], idx))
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


def run_offscreen(script: str, out: Path) -> None:
    """Run ``script`` (an offscreen Panda3D program writing ``out``) in its own process."""
    r = subprocess.run(
        [sys.executable, "-c", script, str(out)], capture_output=True, text=True, timeout=120
    )
    assert r.returncode == 0, r.stderr


@pytest.mark.gl
def test_the_fragments_are_drawn_where_the_pose_puts_them(tmp_path: Path) -> None:
    out = tmp_path / "px.json"
    run_offscreen(SCRIPT, out)
    px = json.loads(out.read_text())
    assert px["intact"][0] > 0.5 and px["intact"][2] < 0.2, "the red quad fills the middle"
    assert px["exploded"][2] > 0.9, "blown away: the background shows through"


def test_each_set_gets_the_fragment_shader_of_its_kind_over_a_shader_above(
    tmp_path: Path,
) -> None:
    from panda3d.core import NodePath, ShaderAttrib
    from PIL import Image

    from dynfx.viewer.fragments import SHADER_PRIORITY, fragment_shader

    png = tmp_path / "skin.png"
    Image.new("RGB", (4, 4), (0, 255, 0)).save(png)
    node = FragmentNode(NodePath("root"), quad_form(str(png)))
    plain = FragmentNode(NodePath("root"), quad_form())
    for fn, textured in ((node, True), (plain, False)):
        for shadows in (False, True):
            fn.set_shadows(shadows)
            attrib = fn.node.getGeomState(0).getAttrib(ShaderAttrib)
            assert attrib.getShader() == fragment_shader(shadows, textured)
            assert attrib.getShaderPriority() == SHADER_PRIORITY  # over the rig's shadows'


def test_the_bounds_hold_every_placed_corner() -> None:
    from panda3d.core import NodePath

    form = quad_form()
    node = FragmentNode(NodePath("root"), form)
    p = PhysicalParams()
    state = advance_to(p, detonate(form, (0, 0.3, 0), EventId(1, 1, 2), p), 1.5)
    node.update(state)
    bounds = node.node.getBounds()
    for corner in fragment_vertices(form, state)[0].reshape(-1, 3):
        assert bounds.contains(tuple(map(float, corner)))


LIT = textwrap.dedent(
    """
    import sys
    import numpy as np
    from panda3d.core import (loadPrcFileData, PNMImage, Geom, GeomNode, GeomTriangles,
                              GeomVertexArrayFormat, GeomVertexData, GeomVertexFormat,
                              InternalName, ColorAttrib, Material)
    loadPrcFileData("", "window-type offscreen\\nload-display p3headlessgl\\nwin-size 200 150\\n"
                    "audio-library-name null\\nframebuffer-alpha false\\nnotify-level error")
    from direct.showbase.ShowBase import ShowBase
    from dynfx.explosions.form import Binding, GeoSet, Primitive, convert
    from dynfx.explosions.physical import EventId, PhysicalParams, advance_to, detonate
    from dynfx.explosions.pose import fragment_normals, fragment_vertices
    from dynfx.viewer.fragments import FragmentNode, display_colours
    from dynfx.viewer.lighting import Lighting, LightRig

    base = ShowBase()
    base.camLens.setFov(60)
    rng = np.random.default_rng(3)
    tris = (rng.uniform(-2, 2, (300, 1, 3)) + rng.uniform(-0.4, 0.4, (300, 3, 3))).reshape(-1, 3)
    form = convert([GeoSet(Primitive.TRIANGLES, tris, colors=rng.uniform(0.1, 1, (300, 4)),
                           color_binding=Binding.PER_PRIMITIVE)])
    p = PhysicalParams()
    state = advance_to(p, detonate(form, (0, 0, -3), EventId(1, 1, 3), p, ground_z=-50), 0.2)
    lit = base.render.attachNewNode("lit")
    LightRig(base.render, Lighting(sun_hpr=(-30.0, -50.0, 0.0))).light(lit)
    holder = lit.attachNewNode("model")
    holder.setPos(0, 9, 0)

    def shot():
        base.graphicsEngine.renderFrame()
        base.graphicsEngine.renderFrame()
        img = PNMImage()
        base.win.getScreenshot(img)
        return np.array([[img.getXel(x, y) for x in range(200)] for y in range(150)])

    node = FragmentNode(holder, form)
    node.update(state)
    shader = shot()
    node.path.hide()
    # the fixed-function pipeline's light on the same corners placed on the CPU
    array = GeomVertexArrayFormat()
    array.addColumn(InternalName.getVertex(), 3, Geom.NTFloat32, Geom.CPoint)
    array.addColumn(InternalName.getNormal(), 3, Geom.NTFloat32, Geom.CNormal)
    array.addColumn(InternalName.getColor(), 4, Geom.NTFloat32, Geom.CColor)
    fmt = GeomVertexFormat()
    fmt.addArray(array)
    vdata = GeomVertexData("ff", GeomVertexFormat.registerFormat(fmt), Geom.UHStatic)
    s = form.sets[0]
    v = fragment_vertices(form, state)[0].reshape(-1, 3)
    n = np.repeat(fragment_normals(form, state)[0], 3, axis=0)
    c = display_colours(s).reshape(-1, 4)
    vdata.setNumRows(len(v))
    rows = np.concatenate([v, n, c], axis=1).astype(np.float32)
    vdata.modifyArray(0).modifyHandle().copyDataFrom(np.ascontiguousarray(rows))
    prim = GeomTriangles(Geom.UHStatic)
    prim.addConsecutiveVertices(0, len(v))
    geom = Geom(vdata)
    geom.addPrimitive(prim)
    gn = GeomNode("ff")
    gn.addGeom(geom)
    ff = holder.attachNewNode(gn)
    ff.setAttrib(ColorAttrib.makeVertex())
    ff.setTwoSided(True)
    m = Material("two-sided")
    m.setTwoside(True)
    ff.setMaterial(m, 1)
    fixed = shot()
    np.savez(sys.argv[1], shader=shader, fixed=fixed)
    """
)


@pytest.mark.gl
def test_fragments_are_lit_as_the_fixed_function_pipeline_lit_them(tmp_path: Path) -> None:
    out = tmp_path / "lit.npz"
    run_offscreen(LIT, out)
    got = np.load(out)
    shader, fixed = got["shader"], got["fixed"]
    differs = np.abs(shader - fixed).max(axis=2) > 3 / 255
    drawn = np.abs(fixed - fixed[0, 0]).max(axis=2) > 0.02  # not the background
    assert drawn.mean() > 0.05, "the fragments fill part of the view"
    assert differs.mean() < 0.005, "the same light and colours (a few edge pixels may differ)"
