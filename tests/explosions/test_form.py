"""The explodable conversion on hand-made geo-sets and on Khronos's MeshPrimitiveModes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynfx.explosions.form import Binding, GeoSet, Primitive, convert, convert_geoset
from dynfx.explosions.gltf import read_gltf


def strip_grid(n: int) -> np.ndarray:
    """A zig-zag strip in the xy plane: 0,2,4... along y=0, 1,3,5... along y=1 (faces +z)."""
    return np.array([[i // 2, i % 2, 0.0] for i in range(n)], dtype=np.float64)


def thesis_figure_20(stream: np.ndarray, length: int) -> np.ndarray:
    """The thesis's Figure 20: each next triangle copies the previous two vertices and the next."""
    return np.array([stream[i : i + 3] for i in range(length - 2)])


def test_strip_triangles_keep_winding_where_figure_20_flips_them() -> None:
    coords = strip_grid(8)
    # zig-zag starting at the bottom: (0,0),(0,1),(1,0) is clockwise seen from +z -> reverse start
    coords = coords[:, [1, 0, 2]]  # swap x and y: now the first triangle is counter-clockwise
    g = GeoSet(Primitive.TRISTRIPS, coords, lengths=np.array([8]))
    ps, dropped = convert_geoset(g)
    assert ps is not None and dropped == 0
    assert len(ps) == 6
    assert np.allclose(ps.normals, [0, 0, 1])
    naive = thesis_figure_20(coords, 8)
    n = np.cross(naive[:, 1] - naive[:, 0], naive[:, 2] - naive[:, 0])
    assert np.allclose(np.sign(n[:, 2]), [1, -1, 1, -1, 1, -1])  # what our conversion avoids


def test_strip_order_matches_opengl_and_flat_first_is_a_rotation() -> None:
    coords = np.eye(3).repeat(2, axis=0) + np.arange(6)[:, None]  # any distinct points
    g = GeoSet(Primitive.TRISTRIPS, coords, lengths=np.array([5]), index=np.array([0, 1, 2, 3, 4]))
    ps, _ = convert_geoset(g)
    assert ps is not None
    expected = coords[[[0, 1, 2], [2, 1, 3], [2, 3, 4]]]
    assert np.array_equal(ps.positions, expected)
    g2 = GeoSet(
        Primitive.TRISTRIPS, coords, lengths=np.array([5]), index=np.arange(5), flat_first=True
    )
    ps2, _ = convert_geoset(g2)
    assert ps2 is not None
    assert np.array_equal(ps2.positions[1], coords[[1, 3, 2]])  # (v1, v3, v2): same winding
    assert np.allclose(ps2.normals, ps.normals)


def test_several_strips_of_different_lengths_restart_and_drop_degenerates() -> None:
    coords = strip_grid(10)[:, [1, 0, 2]]
    # strip A: 0..4 (3 triangles); strip B: 5,5,6,7 has a repeated vertex -> (5,5,6) dropped
    index = np.array([0, 1, 2, 3, 4, 5, 5, 6, 7])
    g = GeoSet(Primitive.TRISTRIPS, coords, index=index, lengths=np.array([5, 4]))
    ps, dropped = convert_geoset(g)
    assert ps is not None
    assert dropped == 1
    assert len(ps) == 4
    # strip B restarts (nothing from strip A's last vertices); its odd triangle swaps two vertices
    assert np.array_equal(ps.positions[3], coords[[6, 5, 7]])
    assert np.array_equal(ps.positions[:3], coords[[[0, 1, 2], [2, 1, 3], [2, 3, 4]]])


def test_zero_area_triangles_are_dropped() -> None:
    coords = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    ps, dropped = convert_geoset(GeoSet(Primitive.TRIANGLES, coords))
    assert dropped == 1 and ps is not None and len(ps) == 1
    assert np.allclose(ps.normals, [[0, 0, 1]])


def test_fans_decompose_around_the_first_vertex() -> None:
    angles = np.linspace(0, np.pi, 5)
    coords = np.concatenate(
        [[[0, 0, 0]], np.stack([np.cos(angles), np.sin(angles), 0 * angles], 1)]
    )
    ps, _ = convert_geoset(GeoSet(Primitive.TRIFANS, coords, lengths=np.array([6])))
    assert ps is not None and len(ps) == 4
    assert np.allclose(ps.positions[:, 0], 0.0)
    assert np.allclose(ps.normals, [0, 0, 1])


def test_indexing_removed_every_polygon_owns_its_vertices() -> None:
    coords = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    g = GeoSet(Primitive.TRIANGLES, coords, index=np.array([0, 1, 2, 0, 2, 3]))
    form = convert([g])
    s = form.sets[0]
    assert s.positions.shape == (2, 3, 3)
    s.positions[0, 0] += 5.0  # moving one polygon's corner moves nothing else
    assert np.array_equal(s.positions[1, 0], [0, 0, 0])
    assert np.array_equal(coords[0], [0, 0, 0])
    assert form.report.indexed_geosets == 1


def _strip_with_colours(binding: Binding) -> GeoSet:
    coords = strip_grid(9)[:, [1, 0, 2]]
    lengths = np.array([5, 4])  # two strips: 3 + 2 triangles
    colors = {
        Binding.OVERALL: np.array([0.2, 0.4, 0.6, 1.0]),
        Binding.PER_PRIMITIVE: np.array([[1, 0, 0, 1], [0, 0, 1, 1]], float),
        Binding.PER_VERTEX: np.linspace(0, 1, 36).reshape(9, 4),
    }[binding]
    return GeoSet(
        Primitive.TRISTRIPS, coords, lengths=lengths, colors=colors, color_binding=binding
    )


def test_overall_colour_stays_overall() -> None:
    s = convert([_strip_with_colours(Binding.OVERALL)]).sets[0]
    assert s.color_binding is Binding.OVERALL
    assert np.allclose(s.colors, [0.2, 0.4, 0.6, 1.0])


def test_per_primitive_colours_repeat_for_every_triangle_of_their_strip() -> None:
    s = convert([_strip_with_colours(Binding.PER_PRIMITIVE)]).sets[0]
    assert s.color_binding is Binding.PER_PRIMITIVE
    assert s.colors is not None
    assert np.allclose(s.colors, [[1, 0, 0, 1]] * 3 + [[0, 0, 1, 1]] * 2)


def test_per_vertex_colours_follow_their_vertices() -> None:
    g = _strip_with_colours(Binding.PER_VERTEX)
    s = convert([g]).sets[0]
    assert s.colors is not None and s.colors.shape == (5, 3, 4)
    assert g.colors is not None
    for tri in range(5):
        for corner in range(3):
            v = np.flatnonzero((g.coords == s.positions[tri, corner]).all(axis=1))[0]
            assert np.allclose(s.colors[tri, corner], g.colors[v])


def test_texture_coordinates_are_kept_with_their_vertices() -> None:
    coords = strip_grid(6)[:, [1, 0, 2]]
    tex = coords[:, :2] / 3.0
    s = convert([GeoSet(Primitive.TRISTRIPS, coords, lengths=np.array([6]), texcoords=tex)]).sets[0]
    assert s.texcoords is not None
    assert np.allclose(s.texcoords, s.positions[:, :, :2] / 3.0)


def building(n_quads: int = 7) -> GeoSet:
    """The thesis's seven-quad building: four walls, a roof and two panels."""
    quads = [
        [[0, 0, 0], [4, 0, 0], [4, 0, 3], [0, 0, 3]],
        [[4, 0, 0], [4, 4, 0], [4, 4, 3], [4, 0, 3]],
        [[4, 4, 0], [0, 4, 0], [0, 4, 3], [4, 4, 3]],
        [[0, 4, 0], [0, 0, 0], [0, 0, 3], [0, 4, 3]],
        [[0, 0, 3], [4, 0, 3], [4, 4, 3], [0, 4, 3]],
        [[1, -1, 0], [3, -1, 0], [3, -1, 2], [1, -1, 2]],
        [[5, 1, 0], [5, 3, 0], [5, 3, 2], [5, 1, 2]],
    ][:n_quads]
    return GeoSet(Primitive.QUADS, np.array(quads, float).reshape(-1, 3))


def test_quads_stay_quads_with_one_normal_each() -> None:
    form = convert([building()])
    assert form.num_quads == 7 and form.num_triangles == 0
    s = form.sets[0]
    assert s.corners == 4
    assert np.allclose(s.normals[:5], [[0, -1, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, 0, 1]])
    assert form.report.primitives_before == {"quads": 7}


def test_points_and_lines_are_counted_not_exploded() -> None:
    pts = GeoSet(Primitive.POINTS, np.zeros((3, 3)))
    lines = GeoSet(Primitive.LINESTRIPS, np.eye(3), lengths=np.array([3]))
    form = convert([pts, lines])
    assert form.num_fragments == 0
    assert form.report.primitives_before == {"points": 3, "linestrips": 1}


def test_bad_bindings_are_refused() -> None:
    with pytest.raises(ValueError, match="per_primitive"):
        GeoSet(
            Primitive.TRIANGLES,
            np.zeros((6, 3)),
            colors=np.zeros((3, 4)),
            color_binding=Binding.PER_PRIMITIVE,
        )
    with pytest.raises(ValueError, match="lengths"):
        GeoSet(Primitive.TRISTRIPS, np.zeros((6, 3)), lengths=np.array([4]))
    with pytest.raises(ValueError, match="index"):
        GeoSet(Primitive.TRIANGLES, np.zeros((3, 3)), index=np.array([0, 1, 3]))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(min_value=3, max_value=12), min_size=1, max_size=6))
def test_random_planar_strips_all_face_the_same_way(lengths: list[int]) -> None:
    coords = np.concatenate([strip_grid(n)[:, [1, 0, 2]] + [0, 0, 0] for n in lengths])
    coords[:, 1] += np.repeat(np.arange(len(lengths)) * 2.0, lengths)  # strips side by side
    ps, dropped = convert_geoset(GeoSet(Primitive.TRISTRIPS, coords, lengths=np.array(lengths)))
    assert ps is not None and dropped == 0
    assert len(ps) == sum(n - 2 for n in lengths)
    assert np.allclose(ps.normals, [0, 0, 1])


def test_mesh_primitive_modes_strip_faces_plus_z(shared_data: Path) -> None:
    geosets = read_gltf(shared_data / "models" / "MeshPrimitiveModes.gltf", z_up=False)
    kinds = [g.primitive for g in geosets]
    assert kinds == [
        Primitive.POINTS,
        Primitive.LINES,
        Primitive.LINESTRIPS,
        Primitive.LINESTRIPS,
        Primitive.TRIANGLES,
        Primitive.TRISTRIPS,
        Primitive.TRIFANS,
    ]
    strip = geosets[5]
    ps, dropped = convert_geoset(strip)
    assert ps is not None and dropped == 0
    assert len(ps) == 4
    assert np.allclose(ps.normals, [0, 0, 1])
    fan, _ = convert_geoset(geosets[6])
    assert fan is not None and len(fan) == 6 and np.allclose(fan.normals, [0, 0, 1])
    form = convert(geosets)
    assert form.num_triangles == 16
    assert form.report.primitives_before["points"] == 7


def test_box_vertex_colours_are_per_vertex(shared_data: Path) -> None:
    form = convert(read_gltf(shared_data / "models" / "BoxVertexColors.gltf"))
    s = form.sets[0]
    assert s.color_binding is Binding.PER_VERTEX and s.colors is not None
    assert s.colors.shape == (12, 3, 4)
    assert len(np.unique(s.colors.reshape(-1, 4), axis=0)) > 2


def _tri_area_vectors(pts: np.ndarray, tris: list[tuple[int, int, int]]) -> np.ndarray:
    t = pts[np.array(tris)]
    return 0.5 * np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0])


def test_ear_clipping_a_concave_polygon() -> None:
    from dynfx.explosions.geometry import triangulate_polygon

    ell = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [1, 2, 0], [0, 2, 0]], float)
    tris = triangulate_polygon(ell)
    assert len(tris) == 4
    a = _tri_area_vectors(ell, tris)
    assert np.allclose(a[:, :2], 0) and (a[:, 2] > 0).all()  # same winding as the polygon
    assert a[:, 2].sum() == pytest.approx(3.0)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(min_value=0.3, max_value=2.0), min_size=3, max_size=24),
    st.floats(min_value=0, max_value=6.28),
    st.floats(min_value=-1.5, max_value=1.5),
)
def test_ear_clipping_star_polygons_in_any_plane(
    radii: list[float], yaw: float, tilt: float
) -> None:
    from dynfx.explosions.geometry import triangulate_polygon

    k = len(radii)
    ang = np.arange(k) * 2 * np.pi / k
    flat = np.stack([np.cos(ang) * radii, np.sin(ang) * radii, np.zeros(k)], axis=1)
    cy, sy, ct, stt = np.cos(yaw), np.sin(yaw), np.cos(tilt), np.sin(tilt)
    rot = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array(
        [[1, 0, 0], [0, ct, -stt], [0, stt, ct]]
    )
    pts = flat @ rot.T + [3.0, -1.0, 2.0]
    tris = triangulate_polygon(pts)
    assert len(tris) == k - 2
    a = _tri_area_vectors(pts, tris)
    normal = rot[:, 2]
    assert (a @ normal > -1e-12).all()  # no triangle folds over
    expected = 0.5 * np.sum(np.sin(2 * np.pi / k) * np.array(radii) * np.roll(radii, -1))
    assert float((a @ normal).sum()) == pytest.approx(expected, rel=1e-9, abs=1e-12)


def test_transform_points_and_compose_match_matrix_products() -> None:
    from dynfx.explosions.geometry import compose, transform_points

    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(4, 4)), rng.normal(size=(4, 4))
    a[3] = b[3] = [0, 0, 0, 1]
    pts = rng.normal(size=(50, 3))
    homo = np.concatenate([pts, np.ones((50, 1))], axis=1)
    assert np.allclose(transform_points(pts, a), (homo @ a.T)[:, :3])
    assert np.allclose(compose(a, b), a @ b)
