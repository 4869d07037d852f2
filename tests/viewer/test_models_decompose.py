"""Models through Panda3D: the explodable form against Panda3D's own decompose() /
make_nonindexed(), triangle for triangle, on its bundled models and on ../shared/data/models."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("panda3d")

from dynfx.errors import UserError  # noqa: E402
from dynfx.explosions.form import Binding, convert  # noqa: E402
from dynfx.explosions.geometry import polygon_normals  # noqa: E402
from dynfx.viewer.models import load_explodable, load_model, load_node  # noqa: E402
from dynfx.viewer.node_geosets import geosets_from_node, read_format  # noqa: E402


def panda_triangles(root: Any) -> tuple[np.ndarray, np.ndarray]:
    """Every triangle Panda3D draws under ``root``: (n, 3, 3) positions and (n, 3, 4) colours,
    from ``Geom.decompose()`` then ``make_nonindexed()``, in traversal order, zero-area ones out."""
    fmt = read_format()
    tris, cols = [], []
    for gnp in root.findAllMatches("**/+GeomNode"):
        m = np.array([[gnp.getMat(root).getCell(r, c) for c in range(4)] for r in range(4)])
        node = gnp.node()
        for i in range(node.getNumGeoms()):
            geom = node.getGeom(i).decompose()
            geom.makeNonindexed(False)
            raw = np.frombuffer(
                memoryview(geom.getVertexData().convertTo(fmt).getArray(0)), dtype=np.float32
            ).reshape(-1, 12)
            for prim in geom.getPrimitives():
                if type(prim).__name__ != "GeomTriangles":
                    continue
                first, count = prim.getFirstVertex(), prim.getNumVertices()
                rows = raw[first : first + count]
                tris.append(
                    (rows[:, 0:3].astype(np.float64) @ m[:3, :3] + m[3, :3]).reshape(-1, 3, 3)
                )
                cols.append(rows[:, 6:10].reshape(-1, 3, 4))
    t = np.concatenate(tris) if tris else np.zeros((0, 3, 3))
    c = np.concatenate(cols) if cols else np.zeros((0, 3, 4))
    _, ok = polygon_normals(t)
    return t[ok], c[ok]


MODELS = ["teapot", "box", "smiley", "models/panda", "frowney", "jack"]


@pytest.mark.parametrize("name", MODELS)
def test_bundled_models_match_decompose_triangle_for_triangle(name: str) -> None:
    root, _ = load_node(name)
    expected, _ = panda_triangles(root)
    form = load_model(name).explodable()
    got = np.concatenate([s.positions for s in form.sets if s.corners == 3])
    assert got.shape == expected.shape
    assert np.allclose(got, expected, atol=1e-6)
    # one unit normal per triangle, agreeing with the winding Panda3D draws
    n = form.normals()
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
    e = np.cross(expected[:, 1] - expected[:, 0], expected[:, 2] - expected[:, 0])
    assert (np.einsum("ij,ij->i", n, e) > 0).all()


def test_teapot_strips_are_decomposed() -> None:
    report = load_model("teapot").explodable().report
    assert report.primitives_before == {"triangles": 288, "tristrips": 70}
    assert report.triangles_after > 288 + 70  # strips hold several triangles each
    assert report.color_bindings == {"overall": 4}  # its colour lives in the render state


@pytest.mark.parametrize("name", ["tank.FLT", "BoxVertexColors.gltf"])
def test_shared_models_match_decompose(shared_data: Path, name: str) -> None:
    path = shared_data / "models" / name
    root, _ = load_node(path)
    expected, colours = panda_triangles(root)
    form = load_model(path).explodable()
    got = np.concatenate([s.positions for s in form.sets])
    assert np.allclose(got, expected, atol=1e-6)
    if name == "BoxVertexColors.gltf":
        s = form.sets[0]
        assert s.color_binding is Binding.PER_VERTEX
        assert np.allclose(s.colors, colours, atol=1e-6)  # per-vertex colours in each binding


def test_tank_loads_untextured_with_a_warning_and_keeps_its_state_colour(shared_data: Path) -> None:
    warnings: list[str] = []
    form = load_explodable(
        shared_data / "models" / "tank.FLT", on_warning=warnings.append, keep_quads=False
    )
    assert form.num_triangles == 2495
    assert any("2s19_ru_desert.tga not found" in w for w in warnings)
    assert form.report.color_bindings == {"overall": 3}
    for s in form.sets:  # the flat ColorAttrib Panda3D keeps for this model
        assert s.color_binding is Binding.OVERALL
        assert np.allclose(s.colors, [0, 0, 0, 1])
    assert form.report.texcoords_kept
    lo, hi = form.bounds()
    assert 5.0 < float(np.max(hi - lo)) < 15.0  # a howitzer, metres


def test_mesh_primitive_modes_falls_back_to_our_gltf_reader(shared_data: Path) -> None:
    model = load_model(shared_data / "models" / "MeshPrimitiveModes.gltf")
    assert any("panda3d-gltf could not load it" in w for w in model.warnings)
    form = model.explodable()
    assert form.num_triangles == 16
    # y-up turned z-up as Panda3D does: the strip's +z faces now point along -y
    strip = form.sets[0].normals[6:10]
    assert np.allclose(strip, [0, -1, 0])


def test_textured_model_keeps_texture_and_coordinates() -> None:
    form = load_explodable("smiley", keep_quads=False)
    s = form.sets[0]
    assert s.texcoords is not None and s.texcoords.shape == (len(s), 3, 2)
    assert s.texture is not None and s.texture.endswith("smiley.rgb")


def test_obj_and_egg_files_load(tmp_path: Path) -> None:
    obj = tmp_path / "quad.obj"
    obj.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    form = load_explodable(obj, keep_quads=False)
    assert form.num_triangles == 2  # Panda3D triangulates the quad on loading
    kept = load_explodable(obj)  # through obj2egg: the source's quad
    assert kept.num_quads == 1 and kept.num_triangles == 0
    egg = tmp_path / "tri.egg"
    egg.write_text(
        "<CoordinateSystem> { Z-up }\n<VertexPool> vp { <Vertex> 0 { 0 0 0 } <Vertex> 1 { 1 0 0 }"
        " <Vertex> 2 { 0 1 0 } }\n<Polygon> { <RGBA> { 1 0 0 1 } <VertexRef> { 0 1 2 <Ref> { vp } } }\n"
    )
    f2 = load_explodable(egg)
    assert f2.num_triangles == 1
    assert np.allclose(f2.normals(), [[0, 0, 1]])


def test_missing_file_is_one_clear_line(tmp_path: Path) -> None:
    with pytest.raises(UserError, match="not found"):
        load_explodable(tmp_path / "nope.flt")


def test_garbage_file_is_one_clear_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.egg"
    bad.write_text("this is { not an egg")
    with pytest.raises(UserError, match="could not load"):
        load_explodable(bad)


def test_model_without_triangles_is_refused(tmp_path: Path) -> None:
    egg = tmp_path / "points.egg"
    egg.write_text(
        "<VertexPool> vp { <Vertex> 0 { 0 0 0 } <Vertex> 1 { 1 0 0 } }\n"
        "<PointLight> { <VertexRef> { 0 1 <Ref> { vp } } }\n"
    )
    with pytest.raises(UserError, match="no triangles"):
        load_explodable(egg)


def _strips_node(coords: np.ndarray, strips: list[list[int]], fan: bool) -> Any:
    from panda3d.core import (
        Geom,
        GeomNode,
        GeomTrifans,
        GeomTristrips,
        GeomVertexData,
        GeomVertexFormat,
        NodePath,
    )

    vdata = GeomVertexData("t", GeomVertexFormat.getV3(), Geom.UHStatic)
    vdata.setNumRows(len(coords))
    vdata.modifyArray(0).modifyHandle().copyDataFrom(coords.astype(np.float32))
    prim = (GeomTrifans if fan else GeomTristrips)(Geom.UHStatic)
    for strip in strips:
        for i in strip:
            prim.addVertex(i)
        prim.closePrimitive()
    geom = Geom(vdata)
    geom.addPrimitive(prim)
    node = GeomNode("t")
    node.addGeom(geom)
    return NodePath(node)


@settings(max_examples=40, deadline=None)
@given(
    st.integers(min_value=4, max_value=30).flatmap(
        lambda nv: st.tuples(
            st.just(nv),
            st.lists(
                st.lists(st.integers(min_value=0, max_value=nv - 1), min_size=3, max_size=12),
                min_size=1,
                max_size=6,
            ),
            st.booleans(),
            st.integers(min_value=0, max_value=2**31 - 1),
        )
    )
)
def test_random_strips_and_fans_match_decompose(
    case: tuple[int, list[list[int]], bool, int],
) -> None:

    nv, strips, fan, seed = case
    coords = np.random.default_rng(seed).uniform(-5, 5, (nv, 3))
    root = _strips_node(coords, strips, fan)
    expected, _ = panda_triangles(root)  # Panda3D drops repeated-index triangles; zero-area out
    form = convert(geosets_from_node(root))
    got = np.concatenate([s.positions for s in form.sets]) if form.sets else np.zeros((0, 3, 3))
    assert got.shape == expected.shape
    assert np.allclose(got, expected, atol=1e-5)


def test_bam_files_load(tmp_path: Path) -> None:
    root, _ = load_node("teapot")
    bam = tmp_path / "teapot.bam"
    assert root.writeBamFile(str(bam))
    form = load_explodable(bam)  # bam has no source polygons: Panda3D's triangles
    assert form.num_triangles == load_model("teapot").explodable().num_triangles


def test_broken_openflight_file_is_one_clear_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.flt"
    bad.write_bytes(b"\x00\x01garbage" * 10)
    with pytest.raises(UserError, match=r"bad\.flt"):
        load_explodable(bad)
    with pytest.raises(UserError, match=r"bad\.flt"):
        load_explodable(bad, keep_quads=False)
