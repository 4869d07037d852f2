"""Source polygons through Panda3D's egg library: quads stay quads (the thesis's building)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("panda3d")

from dynfx.explosions.form import Binding  # noqa: E402
from dynfx.viewer.models import load_explodable, load_model, load_source_polygons  # noqa: E402

WALLS = [
    ([0, 0, 0], [4, 0, 0], [4, 0, 3], [0, 0, 3]),
    ([4, 0, 0], [4, 4, 0], [4, 4, 3], [4, 0, 3]),
    ([4, 4, 0], [0, 4, 0], [0, 4, 3], [4, 4, 3]),
    ([0, 4, 0], [0, 0, 0], [0, 0, 3], [0, 4, 3]),
    ([0, 0, 3], [4, 0, 3], [4, 4, 3], [0, 4, 3]),
    ([1, -1, 0], [3, -1, 0], [3, -1, 2], [1, -1, 2]),
    ([5, 1, 0], [5, 3, 0], [5, 3, 2], [5, 1, 2]),
]
COLOURS = [
    (0.8, 0.2, 0.2, 1),
    (0.2, 0.8, 0.2, 1),
    (0.2, 0.2, 0.8, 1),
    (0.8, 0.8, 0.2, 1),
    (0.5, 0.5, 0.5, 1),
    (0.9, 0.6, 0.3, 1),
    (0.3, 0.6, 0.9, 1),
]


def building_egg(path: Path) -> Path:
    """The thesis's seven-quad building, each quad its own colour."""
    verts, polys = [], []
    for q, (quad, colour) in enumerate(zip(WALLS, COLOURS, strict=True)):
        refs = []
        for c, p in enumerate(quad):
            i = 4 * q + c
            verts.append(f"<Vertex> {i} {{ {p[0]} {p[1]} {p[2]} }}")
            refs.append(str(i))
        polys.append(
            f"<Polygon> {{ <RGBA> {{ {' '.join(map(str, colour))} }} "
            f"<VertexRef> {{ {' '.join(refs)} <Ref> {{ vp }} }} }}"
        )
    path.write_text(
        "<CoordinateSystem> { Z-up }\n<VertexPool> vp {\n"
        + "\n".join(verts)
        + "\n}\n"
        + "\n".join(polys)
        + "\n"
    )
    return path


def test_seven_quad_building_explodes_as_seven_quads(tmp_path: Path) -> None:
    egg = building_egg(tmp_path / "building.egg")
    model = load_source_polygons(egg)
    assert model.source_primitives == {"quads": 7}
    form = model.explodable()
    assert form.num_quads == 7 and form.num_triangles == 0
    s = form.sets[0]
    assert np.allclose(s.positions, np.array(WALLS, float))
    # one colour per quad: a per-primitive binding, each quad keeping its own
    assert s.color_binding is Binding.PER_PRIMITIVE
    assert np.allclose(s.colors, np.array(COLOURS), atol=1e-6)
    assert np.allclose(s.normals[:5], [[0, -1, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, 0, 1]])
    # Panda3D itself draws them as 14 triangles
    assert load_model(egg).explodable().num_triangles == 14


def test_bent_and_concave_polygons_are_triangulated(tmp_path: Path) -> None:
    egg = tmp_path / "shapes.egg"
    # a bent quad (not flat) and a concave L-shaped hexagon
    egg.write_text(
        "<CoordinateSystem> { Z-up }\n<VertexPool> vp {\n"
        "<Vertex> 0 { 0 0 0 } <Vertex> 1 { 1 0 0 } <Vertex> 2 { 1 1 0.5 } <Vertex> 3 { 0 1 0 }\n"
        "<Vertex> 4 { 0 0 2 } <Vertex> 5 { 2 0 2 } <Vertex> 6 { 2 1 2 } <Vertex> 7 { 1 1 2 }\n"
        "<Vertex> 8 { 1 2 2 } <Vertex> 9 { 0 2 2 }\n}\n"
        "<Polygon> { <VertexRef> { 0 1 2 3 <Ref> { vp } } }\n"
        "<Polygon> { <VertexRef> { 4 5 6 7 8 9 <Ref> { vp } } }\n"
    )
    model = load_source_polygons(egg)
    assert model.source_primitives == {"quads": 1, "polygons": 1}
    form = model.explodable()
    assert form.num_quads == 0
    assert form.num_triangles == 2 + 4
    hexagon = form.sets[0].positions[2:]
    area = 0.5 * np.linalg.norm(
        np.cross(hexagon[:, 1] - hexagon[:, 0], hexagon[:, 2] - hexagon[:, 0]), axis=1
    )
    assert area.sum() == pytest.approx(3.0)  # the L covers three unit squares, no more
    assert np.allclose(form.sets[0].normals[2:], [0, 0, 1])


def test_teapot_quads_cover_the_same_surface_as_panda3ds_triangles() -> None:
    ours = load_explodable("teapot")
    theirs = load_explodable("teapot", keep_quads=False)
    assert ours.num_quads > 800
    assert ours.num_triangles + 2 * ours.num_quads == theirs.num_triangles

    def area(form: object) -> float:
        total = 0.0
        for s in form.sets:  # type: ignore[attr-defined]
            p = s.positions
            if s.corners == 3:
                n = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
            else:
                n = np.cross(p[:, 2] - p[:, 0], p[:, 3] - p[:, 1])
            total += 0.5 * float(np.linalg.norm(n, axis=1).sum())
        return total

    assert area(ours) == pytest.approx(area(theirs), rel=1e-6)
    lo1, hi1 = ours.bounds()
    lo2, hi2 = theirs.bounds()
    assert np.allclose(lo1, lo2, atol=1e-5) and np.allclose(hi1, hi2, atol=1e-5)


def test_tank_faces_through_flt2egg(shared_data: Path) -> None:
    warnings: list[str] = []
    tank = shared_data / "models" / "tank.FLT"
    form = load_explodable(tank, on_warning=warnings.append)
    assert any("2s19_ru_desert.tga not found" in w for w in warnings)
    assert form.num_quads > 500
    theirs = load_explodable(tank, keep_quads=False)
    lo1, hi1 = form.bounds()
    lo2, hi2 = theirs.bounds()
    assert np.allclose(lo1, lo2, atol=1e-5) and np.allclose(hi1, hi2, atol=1e-5)
    for s in form.sets:
        assert s.color_binding is Binding.OVERALL and np.allclose(s.colors, [0, 0, 0, 1])


def test_source_polygons_keep_texture_and_coordinates() -> None:
    form = load_explodable("smiley")
    s = form.sets[0]
    assert s.texture is not None and s.texture.endswith("smiley.rgb")
    assert s.texcoords is not None and s.texcoords.shape == (len(s), s.corners, 2)
    theirs = load_explodable("smiley", keep_quads=False).sets[0]
    assert theirs.texcoords is not None
    # the same texture coordinates over the same corners, whichever path read them
    a = np.concatenate([s.positions.reshape(-1, 3), s.texcoords.reshape(-1, 2)], axis=1)
    b = np.concatenate([theirs.positions.reshape(-1, 3), theirs.texcoords.reshape(-1, 2)], axis=1)
    key = lambda m: m[np.lexsort(np.round(m, 5).T[::-1])]  # noqa: E731
    assert np.allclose(key(a), key(b), atol=1e-5)


def test_instance_transforms_apply_and_group_transforms_do_not_move_vertices(
    tmp_path: Path,
) -> None:
    # egg vertices are in world space, except under an <Instance>, whose vertices are local
    egg = tmp_path / "xf.egg"
    egg.write_text(
        "<CoordinateSystem> { Z-up }\n"
        "<Group> g { <Transform> { <Translate> { 5 0 0 } }\n"
        "  <VertexPool> vp { <Vertex> 0 { 0 0 0 } <Vertex> 1 { 1 0 0 } <Vertex> 2 { 0 1 0 }"
        " <Vertex> 3 { 1 1 0 } }\n"
        "  <Polygon> { <VertexRef> { 0 1 3 2 <Ref> { vp } } } }\n"
        "<Instance> h { <Transform> { <Translate> { 0 0 7 } }\n"
        "  <VertexPool> vq { <Vertex> 0 { 0 0 0 } <Vertex> 1 { 1 0 0 } <Vertex> 2 { 0 1 0 } }\n"
        "  <Polygon> { <VertexRef> { 0 1 2 <Ref> { vq } } } }\n"
    )
    ours = load_explodable(egg)
    theirs = load_explodable(egg, keep_quads=False)  # where Panda3D draws them
    assert ours.num_quads == 1 and ours.num_triangles == 1
    assert np.allclose(ours.sets[0].positions, [[[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]])
    assert np.allclose(ours.sets[1].positions, [[[0, 0, 7], [1, 0, 7], [0, 1, 7]]])
    lo1, hi1 = ours.bounds()
    lo2, hi2 = theirs.bounds()
    assert np.allclose(lo1, lo2) and np.allclose(hi1, hi2)
