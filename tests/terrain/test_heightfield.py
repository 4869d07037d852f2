"""The height field's queries: bilinear heights, normals and segment hits (dynfx.terrain.heightfield)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynfx.terrain.craters import CraterShape
from dynfx.terrain.heightfield import HeightField


def random_field(seed: int, ny: int = 9, nx: int = 13, x0: float = -40.0, y0: float = 24.0,
                 cell: float = 8.0, amp: float = 50.0) -> HeightField:  # fmt: skip
    """Random heights; x0, y0 and cell are dyadic so node coordinates map to exact indices."""
    rng = np.random.default_rng(seed)
    return HeightField(rng.uniform(0.0, amp, (ny + 1, nx + 1)).astype(np.float32), x0, y0, cell)


def node_xy(hf: HeightField) -> tuple[np.ndarray, np.ndarray]:
    return np.meshgrid(
        hf.x0 + np.arange(hf.nx + 1) * hf.cell, hf.y0 + np.arange(hf.ny + 1) * hf.cell
    )


# -- height -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(5))
def test_height_is_exact_at_every_node_edges_and_corners_included(seed: int) -> None:
    hf = random_field(seed)
    x, y = node_xy(hf)
    assert np.array_equal(hf.height(x, y), hf.z.astype(np.float64))


def test_height_at_nodes_of_a_non_dyadic_placement_within_a_nanometre() -> None:
    rng = np.random.default_rng(11)
    z = rng.uniform(-30.0, 900.0, (21, 17)).astype(np.float32)
    hf = HeightField(z, 1234.567, -987.654, 30.1)
    x, y = node_xy(hf)
    assert np.allclose(hf.height(x, y), z, rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("seed", range(5))
def test_height_at_cell_centres_is_the_mean_of_the_four_corners(seed: int) -> None:
    hf = random_field(seed)
    z = hf.z.astype(np.float64)
    xc, yc = np.meshgrid(hf.x0 + (np.arange(hf.nx) + 0.5) * hf.cell,
                         hf.y0 + (np.arange(hf.ny) + 0.5) * hf.cell)  # fmt: skip
    want = (z[:-1, :-1] + z[:-1, 1:] + z[1:, :-1] + z[1:, 1:]) / 4.0
    assert np.allclose(hf.height(xc, yc), want, rtol=0.0, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), u=st.floats(0.0, 1.0), v=st.floats(0.0, 1.0),
       i=st.integers(0, 12), j=st.integers(0, 8))  # fmt: skip
def test_height_inside_a_cell_is_the_bilinear_blend_of_its_corners(
    seed: int, u: float, v: float, i: int, j: int
) -> None:
    hf = random_field(seed)
    z = hf.z.astype(np.float64)
    x, y = hf.x0 + (i + u) * hf.cell, hf.y0 + (j + v) * hf.cell
    want = (z[j, i] * (1 - u) + z[j, i + 1] * u) * (1 - v) + (
        z[j + 1, i] * (1 - u) + z[j + 1, i + 1] * u
    ) * v
    got = float(hf.height(x, y))
    assert got == pytest.approx(want, abs=1e-9)
    corners = z[j : j + 2, i : i + 2]
    assert corners.min() - 1e-9 <= got <= corners.max() + 1e-9


def test_height_keeps_the_shape_of_1d_and_2d_arrays_and_agrees_pointwise() -> None:
    hf = random_field(3)
    rng = np.random.default_rng(5)
    x0, y0, x1, y1 = hf.bounds
    xs = rng.uniform(x0, x1, 60)
    ys = rng.uniform(y0, y1, 60)
    flat = hf.height(xs, ys)
    assert flat.shape == (60,) and flat.dtype == np.float64
    grid = hf.height(xs.reshape(6, 10), ys.reshape(6, 10))
    assert grid.shape == (6, 10)
    assert np.array_equal(grid.ravel(), flat)
    one = [float(hf.height(xs[k], ys[k])) for k in range(5)]
    assert one == flat[:5].tolist()
    assert np.asarray(hf.height(xs[0], ys[0])).shape == ()
    assert hf.height(np.empty(0), np.empty(0)).shape == (0,)


def test_outside_the_field_the_height_is_the_nearest_edges() -> None:
    hf = random_field(4)
    x0, y0, x1, y1 = hf.bounds
    ys = np.linspace(y0, y1, 23)
    xs = np.linspace(x0, x1, 31)
    assert np.array_equal(hf.height(np.full(23, x0 - 50.0), ys), hf.height(np.full(23, x0), ys))
    assert np.array_equal(hf.height(np.full(23, x1 + 1e6), ys), hf.height(np.full(23, x1), ys))
    assert np.array_equal(hf.height(xs, np.full(31, y0 - 3.0)), hf.height(xs, np.full(31, y0)))
    assert np.array_equal(hf.height(xs, np.full(31, y1 + 7.5)), hf.height(xs, np.full(31, y1)))
    corners = hf.height(
        [x0 - 9.0, x1 + 9.0, x0 - 1e9, x1 + 1e9], [y0 - 9.0, y0 - 9.0, y1 + 1e9, y1 + 1e9]
    )
    assert corners.tolist() == [float(hf.z[0, 0]), float(hf.z[0, -1]), float(hf.z[-1, 0]),
                                float(hf.z[-1, -1])]  # fmt: skip
    inside = hf.contains([x0, x1, x0 - 1e-3, x1 + 1e-3], [y0, y1, y0, y1])
    assert inside.tolist() == [True, True, False, False]


def test_elevation_is_the_height_above_the_datum() -> None:
    rng = np.random.default_rng(8)
    z = rng.uniform(0.0, 100.0, (6, 7)).astype(np.float32)
    datum = rng.uniform(-20.0, 20.0, (6, 7)).astype(np.float32)
    hf = HeightField(z, 0.0, 0.0, 16.0, datum=datum)
    x, y = rng.uniform(0.0, 96.0, 50), rng.uniform(0.0, 80.0, 50)
    flat = HeightField(datum, 0.0, 0.0, 16.0)
    assert np.allclose(hf.elevation(x, y), hf.height(x, y) - flat.height(x, y), atol=1e-9)


# -- normal -------------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("a", "b", "c"), [(0.25, -0.125, 10.0), (0.0, 0.0, -3.0), (-1.5, 0.75, 2.0)]
)
def test_normal_of_a_plane_is_the_analytic_normal(a: float, b: float, c: float) -> None:
    x0, y0, cell = -64.0, 32.0, 4.0  # dyadic: the plane's node heights are exact in float32
    gx, gy = np.meshgrid(x0 + np.arange(33) * cell, y0 + np.arange(25) * cell)
    hf = HeightField(a * gx + b * gy + c, x0, y0, cell)
    assert np.array_equal(hf.z, (a * gx + b * gy + c).astype(np.float32))
    rng = np.random.default_rng(1)
    xs = rng.uniform(x0 + 1.0, x0 + 32 * cell - 1.0, 200)
    ys = rng.uniform(y0 + 1.0, y0 + 24 * cell - 1.0, 200)
    xs[:3] = [x0 + 4 * cell, x0 + 4 * cell, x0 + 4.5 * cell]  # on a node and on cell edges too
    ys[:3] = [y0 + 5 * cell, y0 + 5.5 * cell, y0 + 6 * cell]
    n = hf.normal(xs, ys)
    want = np.array([-a, -b, 1.0]) / math.sqrt(a * a + b * b + 1.0)
    assert n.shape == (200, 3)
    assert np.allclose(n, want, rtol=0.0, atol=1e-9)
    assert np.allclose(np.linalg.norm(n, axis=-1), 1.0, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(a=st.floats(-2.0, 2.0), b=st.floats(-2.0, 2.0), c=st.floats(-500.0, 500.0),
       fx=st.floats(0.02, 0.98), fy=st.floats(0.02, 0.98))  # fmt: skip
def test_normal_of_any_plane_within_float32_rounding(
    a: float, b: float, c: float, fx: float, fy: float
) -> None:
    x0, y0, cell = 100.0, -200.0, 10.0
    gx, gy = np.meshgrid(x0 + np.arange(11) * cell, y0 + np.arange(11) * cell)
    hf = HeightField(a * gx + b * gy + c, x0, y0, cell)
    n = hf.normal([x0 + fx * 100.0], [y0 + fy * 100.0])[0]
    want = np.array([-a, -b, 1.0]) / math.sqrt(a * a + b * b + 1.0)
    # float32 node heights (|z| < 1500 m: ulp 1.2e-4 m) over the 5 m difference step
    assert np.allclose(n, want, atol=1e-4)


def test_normal_tilts_away_from_a_rising_slope_and_keeps_the_points_shape() -> None:
    gx, _ = np.meshgrid(np.arange(5) * 10.0, np.arange(4) * 10.0)
    hf = HeightField(gx * 0.5, 0.0, 0.0, 10.0)  # rising east
    n = hf.normal(np.full((2, 3), 20.0), np.full((2, 3), 15.0))
    assert n.shape == (2, 3, 3)
    assert (n[..., 0] < 0).all() and np.allclose(n[..., 1], 0.0) and (n[..., 2] > 0).all()


# -- intersect ----------------------------------------------------------------------------------------
def test_vertical_segments_hit_at_the_height_there() -> None:
    hf = random_field(6, amp=80.0)
    rng = np.random.default_rng(2)
    x0, y0, x1, y1 = hf.bounds
    x, y = rng.uniform(x0, x1, 100), rng.uniform(y0, y1, 100)
    p0 = np.stack([x, y, np.full(100, 200.0)], axis=1)
    p1 = np.stack([x, y, np.full(100, -50.0)], axis=1)
    h = hf.intersect(p0, p1)
    assert h.hit.all()
    assert np.allclose(h.points[:, :2], p0[:, :2], atol=1e-12)
    assert np.allclose(h.points[:, 2], hf.height(x, y), atol=1e-3)
    assert np.allclose(h.t, (200.0 - hf.height(x, y)) / 250.0, atol=1e-3 / 250.0)


def test_a_segment_above_the_ground_everywhere_misses() -> None:
    hf = random_field(7, amp=80.0)
    x0, y0, x1, y1 = hf.bounds
    top = float(hf.z.max())
    p0 = [[x0, y0, top + 0.5], [x0 - 100.0, y1 + 20.0, top + 30.0], [x0 + 5.0, y0 + 5.0, top + 1.0]]
    p1 = [[x1, y1, top + 0.5], [x1 + 100.0, y0 - 20.0, top + 0.01], [x0 + 5.0, y0 + 5.0, top + 1.0]]
    h = hf.intersect(p0, p1)
    assert h.hit.tolist() == [False, False, False]
    assert np.isnan(h.t).all() and np.isnan(h.points).all()
    assert h.points.shape == (3, 3)


def test_a_segment_starting_below_the_ground_hits_at_its_start() -> None:
    hf = random_field(8, amp=80.0)
    x0, y0, x1, y1 = hf.bounds
    below = (x0 + 17.0, y0 + 9.0, float(hf.height(x0 + 17.0, y0 + 9.0)) - 0.25)
    on = (x0 + 30.0, y0 + 30.0, float(hf.height(x0 + 30.0, y0 + 30.0)))  # exactly on: a hit
    h = hf.intersect([below, on], [(x1, y1, 500.0), (x1, y1, 500.0)])
    assert h.hit.tolist() == [True, True]
    assert h.t.tolist() == [0.0, 0.0]
    assert np.array_equal(h.points, np.array([below, on]))


def test_a_single_segment_gives_arrays_of_one() -> None:
    hf = random_field(9, amp=10.0)
    h = hf.intersect((0.0, 50.0, 100.0), (0.0, 50.0, -100.0))
    assert h.hit.shape == (1,) and h.t.shape == (1,) and h.points.shape == (1, 3)
    assert h.hit[0] and abs(h.points[0, 2] - float(hf.height(0.0, 50.0))) < 1e-3


def _ridge() -> HeightField:
    """A ridge along y, crest 100 m at x = 5000, on 10 m cells over 10 km x 2 km."""
    x = np.arange(1001) * 10.0
    z = 100.0 * np.exp(-(((x - 5000.0) / 300.0) ** 2))
    return HeightField(np.tile(z, (201, 1)), 0.0, 0.0, 10.0)


def _first_root(hf: HeightField, p0: np.ndarray, p1: np.ndarray, n: int = 2_000_001) -> float:
    """The first t where the segment is at or under the ground, by dense sampling."""
    ts = np.linspace(0.0, 1.0, n)
    q = p0 + (p1 - p0) * ts[:, None]
    under = q[:, 2] <= hf.height(q[:, 0], q[:, 1])
    return float(ts[np.argmax(under)]) if under.any() else math.nan


@pytest.mark.parametrize("toward", [+1, -1])
def test_a_long_oblique_ray_over_a_ridge_hits_its_near_face(toward: int) -> None:
    hf = _ridge()
    # from 9 km off, 60 m up, gently down across the ridge (crest 100 m) to 20 m on the far side
    start = 5000.0 - toward * 4500.0
    p0 = np.array([start, 700.0, 60.0])
    p1 = np.array([5000.0 + toward * 4500.0, 1300.0, 20.0])
    h = hf.intersect(p0, p1)
    assert h.hit[0]
    x, y, z = h.points[0]
    assert toward * (5000.0 - x) > 0  # the near face, before the crest
    assert abs(z - float(hf.height(x, y))) < 1e-3
    length = float(np.linalg.norm(p1 - p0))
    assert abs(h.t[0] - _first_root(hf, p0, p1)) * length < 0.02  # dense reference, 5 mm steps
    # analytically (the smooth ridge, not its bilinear grid): 41.25 m high, 282 m before the crest
    assert abs(z - 41.255) < 0.05 and abs(toward * (5000.0 - x) - 282.3) < 0.5


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), data=st.data())
def test_a_steep_segment_meets_random_ground_at_its_one_crossing(
    seed: int, data: st.DataObject
) -> None:
    # node heights in [0, 50] on 8 m cells: slopes under 50 / 8 * sqrt(2) < 9 m/m, so a segment
    # falling 10 m per metre along the ground crosses it once (no grazing ambiguity)
    hf = random_field(seed)
    x0, y0, x1, y1 = hf.bounds
    xa = data.draw(st.floats(x0, x1))
    ya = data.draw(st.floats(y0, y1))
    ang = data.draw(st.floats(0.0, 2 * math.pi))
    run = data.draw(st.floats(0.0, 12.0))
    za = data.draw(st.floats(-20.0, 130.0))
    p0 = np.array([xa, ya, za])
    p1 = np.array([xa + run * math.cos(ang), ya + run * math.sin(ang), za - 10.0 * run - 1.0])
    h = hf.intersect(p0, p1)
    g0 = float(hf.height(p0[0], p0[1]))
    g1 = float(hf.height(p1[0], p1[1]))
    assert bool(h.hit[0]) == (p0[2] > g0 and p1[2] <= g1 or p0[2] <= g0)
    if p0[2] <= g0:
        assert h.t[0] == 0.0 and np.array_equal(h.points[0], p0)
    elif h.hit[0]:
        x, y, z = h.points[0]
        assert abs(z - float(hf.height(x, y))) < 1e-3
        assert abs(h.t[0] - _first_root(hf, p0, p1, 200_001)) <= 1e-5
    else:
        assert np.isnan(h.t[0]) and np.isnan(h.points[0]).all()


def test_intersect_sees_a_crater_bowl() -> None:
    hf = HeightField.flat(0.0, 0.0, 1000.0, 1000.0, 10.0)
    hf.set_crater((1, 2, 3), CraterShape(500.0, 500.0, 10.0, 10.0, 2.5))
    h = hf.intersect(
        [(500.0, 500.0, 50.0), (700.0, 500.0, 50.0)], [(500.0, 500.0, -50.0), (700.0, 500.0, -50.0)]
    )
    assert h.hit.all()
    assert abs(h.points[0, 2] + 2.5) < 1e-3 and abs(h.points[1, 2]) < 1e-9
    # a ray skimming 10 cm above level ground finds the rim (crest 3/8 of the depth, ~0.94 m)
    h = hf.intersect((300.0, 500.0, 0.1), (700.0, 500.0, 0.1))
    assert h.hit[0] and 480.0 < h.points[0, 0] < 490.0


# -- scalars on deformed ground --------------------------------------------------------------------------
def test_scalar_height_and_normal_on_a_crater() -> None:
    hf = HeightField.flat(0.0, 0.0, 1000.0, 1000.0, 10.0)
    hf.set_crater((1, 2, 3), CraterShape(500.0, 500.0, 10.0, 10.0, 2.5))
    assert abs(float(hf.height(500.0, 500.0)) + 2.5) < 1e-3
    assert hf.normal(500.0, 500.0).shape == (3,)
    assert abs(float(hf.elevation(500.0, 500.0)) + 2.5) < 1e-3


@pytest.mark.parametrize("cell", [80.0, 10.0, 3.3])
def test_a_craters_tiles_hold_its_profile_at_every_fine_node_of_their_cells(cell: float) -> None:
    """Offsets are computed only over the crater's own box: every fine node of every cell it
    touches (outside the box too) holds the rounded profile, and untiled cells hold none."""
    rng = np.random.default_rng(9)
    z = rng.normal(0.0, 3.0, (13, 11)).astype(np.float32)
    hf = HeightField(z, 0.0, 0.0, cell)
    for n in range(40):
        cx, cy = rng.uniform(-5.0, 10 * cell + 5.0), rng.uniform(-5.0, 12 * cell + 5.0)
        psi = float(rng.choice([0.0, rng.uniform(-3.0, 3.0)]))
        shape = CraterShape(cx, cy, *rng.uniform(0.5, 12.0, 2), rng.uniform(0.1, 4.0), psi)
        hf.set_crater((1, 1, 1), None)
        win = hf.set_crater((1, 1, 1), shape)
        assert win == hf.crater_window(shape)
        if win is None:
            continue
        k, f = hf.k, hf.fine
        for j in range(win.j0, win.j1):
            for i in range(win.i0, win.i1):
                xs = hf.x0 + np.arange(i * k, (i + 1) * k + 1, dtype=np.float64) * f
                ys = hf.y0 + np.arange(j * k, (j + 1) * k + 1, dtype=np.float64) * f
                mm = np.rint(shape.offsets(xs[None, :], ys[:, None]) * 1000.0).astype(np.int32)
                bare = HeightField(z, 0.0, 0.0, cell).fine_heights(j, i)
                assert np.array_equal(hf.fine_heights(j, i), bare + mm * 0.001), (n, j, i)
                assert ([j, i] in hf.tiled_cells().tolist()) == bool(mm.any())


# -- deformation blocks ----------------------------------------------------------------------------------
def test_a_small_crater_on_a_coarse_grid_costs_blocks_of_its_own_size() -> None:
    """A 4 m crater on 80 m cells keeps a few blocks of the fine lattice (not a 161 x 161 tile
    per cell); removing it frees them all."""
    hf = HeightField.flat(0.0, 0.0, 800.0, 800.0, 80.0)
    assert hf.k == 160
    hf.set_crater((1, 1, 1), CraterShape(400.0, 400.0, 2.0, 2.0, 1.0))  # on a corner of 4 cells
    d = hf.describe()
    assert d["deformed_cells"] == 4 and 1 <= d["deformation_blocks"] <= 9
    assert hf.tiled_cells().tolist() == [[4, 4], [4, 5], [5, 4], [5, 5]]
    hf.set_crater((1, 1, 1), None)
    assert hf.describe()["deformation_blocks"] == 0 and len(hf.tiled_cells()) == 0


@pytest.mark.parametrize("cell", [80.0, 10.0, 0.7])
def test_the_digest_of_overlapping_craters_is_the_same_in_any_order(cell: float) -> None:
    """Craters straddling blocks and cells, added and removed in different orders, leave the
    same blocks (levelled ones dropped), so the same digest and heights."""
    rng = np.random.default_rng(5)
    z = rng.normal(0.0, 2.0, (7, 8)).astype(np.float32)
    shapes = {
        (1, 1, n): CraterShape(*rng.uniform(0.0, 6 * cell, 2), *rng.uniform(0.4, 9.0, 2),
                               rng.uniform(0.2, 3.0), float(rng.uniform(-3.0, 3.0)))
        for n in range(12)
    }  # fmt: skip
    keys = list(shapes)
    forward, backward = HeightField(z, 0.0, 0.0, cell), HeightField(z, 0.0, 0.0, cell)
    for key in keys:
        forward.set_crater(key, shapes[key])
    for key in reversed(keys):  # with detours: each added, removed and added again
        backward.set_crater(key, shapes[key])
        backward.set_crater(key, None)
        backward.set_crater(key, shapes[key])
    assert forward.digest() == backward.digest()
    assert forward.describe() == backward.describe()
    x, y = rng.uniform(0.0, 7 * cell, 5000), rng.uniform(0.0, 6 * cell, 5000)
    assert np.array_equal(forward.height(x, y), backward.height(x, y))
    for key in keys[::2]:
        forward.set_crater(key, None)
    fresh = HeightField(z, 0.0, 0.0, cell)
    for key in keys[1::2]:
        fresh.set_crater(key, shapes[key])
    assert forward.digest() == fresh.digest() and forward.describe() == fresh.describe()
