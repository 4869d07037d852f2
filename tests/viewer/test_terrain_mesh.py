"""The terrain mesh from synthetic height fields: vertex counts per level, normals, holes cut by
craters without cracks, water at the datum, and re-building only the chunks a crater touches."""

from __future__ import annotations

import numpy as np
import pytest

from dynfx.terrain.craters import CraterShape
from dynfx.terrain.heightfield import HeightField
from dynfx.terrain.world import World
from dynfx.viewer.terrain_mesh import WATER_ALPHA, ChunkArrays, TerrainMesher, land_colours, strided

CELL = 80.0


def sloped(nx: int = 64, ny: int = 64, datum: float = 0.0) -> HeightField:
    """A plane rising 5 % to the east and 2 % to the north, 10 m up at the origin."""
    i = np.arange(nx + 1) * CELL
    j = np.arange(ny + 1) * CELL
    z = 10.0 + 0.05 * i[None, :] + 0.02 * j[:, None]
    return HeightField(z.astype(np.float32), 0.0, 0.0, CELL, datum=datum)


def ridge(n: int = 64) -> HeightField:
    x = np.arange(n + 1) * CELL
    X, Y = np.meshgrid(x, x)
    z = 200.0 * np.exp(-(((X - 2600.0 - 300.0 * np.sin(Y / 900.0)) / 700.0) ** 2)) + 5.0
    return HeightField(z.astype(np.float32), 0.0, 0.0, CELL)


def face_normals(a: ChunkArrays, lo: int = 0, hi: int | None = None) -> np.ndarray:
    """Unit normals of the triangles whose first vertex is in [lo, hi)."""
    t = a.triangles.astype(np.intp)
    hi = a.vertex_count if hi is None else hi
    t = t[(t[:, 0] >= lo) & (t[:, 0] < hi)]
    p = a.vertices.astype(np.float64)
    n = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    out: np.ndarray = n / np.linalg.norm(n, axis=1, keepdims=True)
    return out


@pytest.mark.parametrize(("level", "stride"), [(0, 1), (1, 2), (2, 4)])
def test_each_level_has_the_expected_vertices_and_triangles(level: int, stride: int) -> None:
    m = TerrainMesher(sloped(), chunk=32)
    assert (m.rows, m.cols) == (2, 2)
    a = m.build((1, 0), level)
    side = 32 // stride + 1
    assert a.surface == side * side
    assert a.skirt == 4 * 2 * side  # each edge's nodes twice: at the top and at the foot
    assert a.crater == a.water == 0
    assert a.vertex_count == a.surface + a.skirt
    cells = (side - 1) ** 2
    assert a.triangle_count == 2 * cells + 4 * 2 * (side - 1)


def test_a_partial_chunk_keeps_its_last_node_at_every_stride() -> None:
    m = TerrainMesher(sloped(nx=45, ny=40), chunk=32)
    assert list(strided(32, 45, 4)) == [32, 36, 40, 44, 45]
    a = m.build((1, 1), 2)
    xs = np.unique(a.vertices[: a.surface, 0])
    ys = np.unique(a.vertices[: a.surface, 1])
    assert xs[0] == 32 * CELL and xs[-1] == 45 * CELL
    assert ys[0] == 32 * CELL and ys[-1] == 40 * CELL


def test_flat_ground_has_normals_straight_up_and_every_surface_faces_the_sky() -> None:
    g = HeightField.flat(0.0, 0.0, 5000.0, 5000.0)
    m = TerrainMesher(g)
    for key in m.keys:
        for level in range(3):
            a = m.build(key, level)
            np.testing.assert_allclose(a.normals[: a.surface], [[0.0, 0.0, 1.0]] * a.surface)
            assert (face_normals(a, 0, a.surface)[:, 2] > 0.999).all()


def test_normals_of_a_slope_lean_downhill_and_skirts_face_out_of_their_chunk() -> None:
    m = TerrainMesher(sloped(), chunk=32)
    a = m.build((0, 0), 0)
    n = a.normals[: a.surface]
    np.testing.assert_allclose(n[0], np.array([-0.05, -0.02, 1.0]) / np.linalg.norm([-0.05, -0.02, 1]), rtol=1e-5)  # fmt: skip
    lo = a.surface + a.crater
    fn = face_normals(a, lo, lo + a.skirt)
    assert np.abs(fn[:, 2]).max() < 1e-6  # vertical
    tris = a.triangles.astype(np.intp)
    tris = tris[(tris[:, 0] >= lo) & (tris[:, 0] < lo + a.skirt)]
    centre = a.vertices[: a.surface, :2].mean(axis=0)
    out = a.vertices[tris].mean(axis=1)[:, :2] - centre
    assert (np.einsum("ij,ij->i", fn[:, :2], out) > 0).all()
    # each skirt hangs a metre and more below its edge
    for edge in range(4):
        first = lo + edge * 2 * 33
        top, foot = a.vertices[first : first + 33, 2], a.vertices[first + 33 : first + 66, 2]
        assert (top - foot >= 1.0).all()


def test_the_surface_faces_up_and_its_colours_follow_slope_and_elevation() -> None:
    m = TerrainMesher(ridge(), chunk=32)
    for key in m.keys:
        a = m.build(key, 0)
        assert (face_normals(a, 0, a.surface)[:, 2] > 0).all()
    steep = land_colours([50.0], [0.6])[0]
    gentle = land_colours([50.0], [0.99])[0]
    beach = land_colours([1.0], [1.0])[0]
    assert abs(steep[0] - steep[1]) < 0.06 and gentle[1] > gentle[0] + 0.08  # rock, grass
    assert beach[0] > 0.65  # sand


def test_a_crater_is_cut_into_its_cell_and_changes_only_its_chunk() -> None:
    g = ridge()
    m = TerrainMesher(g, chunk=32)
    before = {key: m.build(key, 0) for key in m.keys}
    x, y = 40.5 * CELL, 20.5 * CELL  # the middle of cell (20, 40), in chunk (0, 1)
    g.set_crater((1, 1, 1), CraterShape(x, y, 6.0, 6.0, 2.0))
    win = g.take_dirty()
    assert win is not None and m.chunks_touching(win) == [(0, 1)]
    after = {key: m.build(key, 0) for key in m.keys}
    for key in m.keys:
        same = np.array_equal(before[key].vertices, after[key].vertices)
        assert same == (key != (0, 1)), key
    a = after[(0, 1)]
    assert a.crater == (g.k // m.step + 1) ** 2
    assert a.surface == before[(0, 1)].surface
    crater = a.vertices[a.surface : a.surface + a.crater].astype(np.float64)
    u, v = crater[:, 0] / CELL - 40, crater[:, 1] / CELL - 20
    z = g.z.astype(np.float64)
    base = (z[20, 40] * (1 - u) + z[20, 41] * u) * (1 - v) + (
        z[21, 40] * (1 - u) + z[21, 41] * u
    ) * v
    dip = crater[:, 2] - base
    assert dip.min() == pytest.approx(-2.0, abs=0.05)  # the bowl's floor, 2 m below the base
    assert dip.max() > 0.5  # and its rim above it
    assert abs(dip[0]) < 1e-3  # the cell's corner is the base node
    # the bowl's floor is dark soil
    deepest = int(np.argmin(dip))
    assert a.colours[a.surface + deepest, :3].max() < 0.3
    # the base quad of the crater's cell is gone from the surface: fewer surface triangles
    assert a.triangle_count > before[(0, 1)].triangle_count


def test_crater_cells_meet_their_neighbours_without_cracks() -> None:
    g = sloped()
    m = TerrainMesher(g, chunk=32)
    # a crater across the edge between cells (10, 10) and (10, 11) of a sloping plane
    g.set_crater((1, 1, 1), CraterShape(11.0 * CELL, 10.5 * CELL, 5.0, 5.0, 2.0))
    cells = {tuple(int(v) for v in c) for c in g.tiled_cells()}
    assert cells == {(10, 10), (10, 11)}
    a = m.build((0, 0), 0)
    v = a.vertices[a.surface : a.surface + a.crater].astype(np.float64)
    per = a.crater // 2
    west, east = v[:per], v[per:]
    # the shared edge x = 11 cells: the same vertices in both tiles
    we = west[np.isclose(west[:, 0], 11 * CELL)]
    ee = east[np.isclose(east[:, 0], 11 * CELL)]
    np.testing.assert_array_equal(we[np.argsort(we[:, 1])], ee[np.argsort(ee[:, 1])])
    # the edges the tiles share with untiled cells lie on the base mesh's edge (a straight line)
    for tile in (west, east):
        for y_edge in (10 * CELL, 11 * CELL):
            e = tile[np.isclose(tile[:, 1], y_edge)]
            line = 10.0 + 0.05 * e[:, 0] + 0.02 * e[:, 1]
            np.testing.assert_allclose(e[:, 2], line, atol=2e-3)


def test_a_crater_cell_looks_like_the_base_quad_where_the_crater_has_not_reached() -> None:
    g = ridge()
    m = TerrainMesher(g, chunk=32)
    g.set_crater((1, 1, 1), CraterShape(40.5 * CELL, 20.5 * CELL, 6.0, 6.0, 2.0))
    a = m.build((0, 1), 0)
    base = m.build((0, 1), 1)  # no craters at the coarser levels: only base nodes
    crater = slice(a.surface, a.surface + a.crater)
    v, n, c = a.vertices[crater], a.normals[crater], a.colours[crater]
    corners = np.isin(v[:, 0], [40 * CELL, 41 * CELL]) & np.isin(v[:, 1], [20 * CELL, 21 * CELL])
    assert corners.sum() == 4
    for p, nn, cc in zip(v[corners], n[corners], c[corners], strict=True):
        # the surface vertex at the same node (level 0 has every node)
        k = np.flatnonzero((a.vertices[: a.surface, :2] == p[:2]).all(axis=1))[0]
        np.testing.assert_allclose(nn, a.normals[k], atol=1e-5)
        np.testing.assert_allclose(cc, a.colours[k], atol=1e-5)
    assert base.crater == 0


def test_the_surround_carries_the_edges_out_to_the_horizon() -> None:
    g = sloped(datum=150.0)  # the west edge is under water, the east on land
    m = TerrainMesher(g, chunk=32)
    s = m.surround(50_000.0)
    assert s.vertex_count == 4 * 2 * 65 + 16
    v = s.vertices.astype(np.float64)
    assert v[:, 0].min() == pytest.approx(-50_000.0) and v[:, 1].max() == pytest.approx(
        64 * CELL + 50_000.0
    )
    west = v[:, 0] < -1.0
    east = v[:, 0] > 64 * CELL + 1.0
    np.testing.assert_allclose(v[west & (v[:, 1] > 0) & (v[:, 1] < 64 * CELL), 2], 150.0)
    assert (s.colours[west, 3] == np.float32(WATER_ALPHA)).all()
    assert (v[east, 2] > 150.0).all() and (s.colours[east, 3] == 1.0).all()
    assert (face_normals(s)[:, 2] > 0.99).all()  # up (the edges slope 5 % along)


def test_water_is_drawn_at_the_datum_where_the_ground_is_below_it() -> None:
    g = sloped(datum=30.0)  # the plane rises from 10 m: its west is under 30 m of datum
    m = TerrainMesher(g, chunk=32)
    a = m.build((0, 0), 0)
    assert a.water > 0
    w0 = a.surface + a.crater + a.skirt
    water = a.vertices[w0:]
    assert len(water) == a.water
    np.testing.assert_array_equal(water[:, 2], np.float32(30.0))
    assert (a.colours[w0:, 3] == np.float32(WATER_ALPHA)).all()
    assert (a.normals[w0:] == np.array([0, 0, 1], np.float32)).all()
    assert (face_normals(a, w0)[:, 2] > 0.999).all()
    # only cells reaching below the datum carry water
    assert water[:, 0].min() == 0.0 and water[:, 0].max() < 0.5 * 32 * CELL
    dry = m.build((0, 1), 0)
    assert dry.water == 0


def test_lod_switches_grow_with_the_level_and_cover_all_distances() -> None:
    m = TerrainMesher(ridge(), chunk=32)
    sw = m.switches((0, 0))
    assert sw[0][1] == 0.0 and sw[-1][0] >= 1e8
    for (far, _), (_, near) in zip(sw, sw[1:], strict=False):
        assert far == near
    assert m.radius((0, 0)) == pytest.approx(0.5 * np.hypot(32, 32) * CELL)


def test_the_terrain_node_rebuilds_only_the_chunk_a_crater_touches() -> None:
    pytest.importorskip("panda3d")
    from panda3d.core import NodePath

    from dynfx.viewer.terrain_node import TerrainNode

    g = ridge()
    node = TerrainNode(NodePath("render"), g, chunk=32)
    assert node.update() == 0 and node.rebuilt == 0
    tris = dict((k, list(v)) for k, v in node.triangles.items())
    g.set_crater((1, 1, 1), CraterShape(40.5 * CELL, 20.5 * CELL, 6.0, 6.0, 2.0))
    assert node.update() == 1
    assert node.last_rebuilt == [(0, 1)] and node.rebuilt == 1
    for key, levels in node.triangles.items():
        changed = levels != tris[key]
        assert changed == (key == (0, 1)), key
        assert levels[1:] == tris[key][1:]  # the coarser levels are not re-built
    assert node.update() == 0  # nothing new
    # a crater over the corner of four chunks re-builds those four
    g.set_crater((1, 1, 2), CraterShape(32 * CELL, 32 * CELL, 4.0, 4.0, 1.0))
    assert node.update() == 4 and node.rebuilt == 5
    # if another reader took the window, every chunk that has (or had) a crater is re-built
    g.set_crater((1, 1, 1), None)
    g.take_dirty()
    assert node.update() == 4
    assert node.last_rebuilt == [(0, 0), (0, 1), (1, 0), (1, 1)]


def test_the_view_draws_the_engines_ground_before_the_worlds() -> None:
    from dynfx.viewer.terrain_node import view_ground

    world = World((36.6, -121.9, 0.0), ridge(), "ridge")
    own = ridge()
    v = view_ground(own, world)
    assert v.field is own and v.deformed and not v.flat
    v = view_ground(None, world)
    assert v.field is world.ground and not v.deformed and not v.flat
    v = view_ground(None, None)
    assert v.flat and v.box == (0.0, 0.0, 10_000.0, 10_000.0)
    assert view_ground(HeightField.flat(0, 0, 2000, 2000), None).flat
    assert view_ground(None, World.flat(extent=4000.0)).box == (0.0, 0.0, 4000.0, 4000.0)
    assert v.height(5000.0, 5000.0) == 0.0
