"""Craters as exact integer deformations of the height field (dynfx.terrain.craters)."""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynfx.dis.enums import ObjectType
from dynfx.terrain.craters import REACH, RIM, CraterShape, crater_key, crater_shape
from dynfx.terrain.heightfield import HeightField, Window
from dynfx.terrain.matrix import Record, tombstone

D, R = 2.5, 10.0  # the bench's crater: 20 m across, 2.5 m deep
H = RIM * D


def hilly(extent: float = 1000.0, cell: float = 10.0, seed: int = 0) -> HeightField:
    rng = np.random.default_rng(seed)
    n = round(extent / cell) + 1
    g = np.arange(n) * cell
    z = 40.0 + 15.0 * np.sin(g[None, :] / 170.0) * np.cos(g[:, None] / 230.0)
    return HeightField(z + rng.uniform(-0.5, 0.5, (n, n)), 0.0, 0.0, cell)


def fine_nodes(hf: HeightField, w: Window) -> tuple[np.ndarray, np.ndarray]:
    """The fine nodes over the cells of ``w`` (x, y 2-D)."""
    gi = np.arange(w.i0 * hf.k, w.i1 * hf.k + 1)
    gj = np.arange(w.j0 * hf.k, w.j1 * hf.k + 1)
    return np.meshgrid(hf.x0 + gi * hf.fine, hf.y0 + gj * hf.fine)


def volume(hf: HeightField, base: HeightField, w: Window) -> tuple[float, float]:
    """(net, dug) volume in m^3 of the deformation over ``w`` (the bilinear surface's integral)."""
    x, y = fine_nodes(hf, w)
    dz = hf.height(x, y) - base.height(x, y)
    wt = np.ones_like(dz)  # trapezoid weights: the bilinear interpolant's exact integral
    wt[0, :] *= 0.5
    wt[-1, :] *= 0.5
    wt[:, 0] *= 0.5
    wt[:, -1] *= 0.5
    a = hf.fine * hf.fine
    return float((dz * wt).sum() * a), float((np.minimum(dz, 0.0) * wt).sum() * a)


# -- the profile -----------------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "shape",
    [
        CraterShape(500.0, 500.0, R, R, D),
        CraterShape(503.3, 488.77, R, R, D),
        CraterShape(431.9, 512.4, 14.0, 6.0, 1.2, 0.6),
        CraterShape(600.0, 400.0, 40.0, 25.0, 8.0, -2.2),
    ],
)
def test_a_crater_inside_the_field_conserves_volume(shape: CraterShape) -> None:
    base = hilly()
    hf = hilly()
    w = hf.set_crater((1, 2, 3), shape)
    assert w is not None
    net, dug = volume(hf, base, w)
    d, h = shape.depth, RIM * shape.depth
    bowl = math.pi * shape.rx * shape.ry * (d - h) / 2.0  # what the rim (5 pi R^2 h / 6) holds
    # below the old ground: the bowl inside rho0^2 = d / (d + h), pi R^2 d^2 / (2 (d + h))
    below = math.pi * shape.rx * shape.ry * d * d / (2.0 * (d + h))
    assert dug == pytest.approx(-below, rel=0.005)
    assert abs(net) < 0.005 * bowl  # the dug soil is the rim


def test_the_bowl_is_depth_deep_at_its_centre() -> None:
    base = hilly()
    hf = hilly()
    hf.set_crater((1, 2, 3), CraterShape(500.0, 500.0, R, R, D))  # centre on a fine node
    got = float(hf.height([500.0], [500.0])[0] - base.height([500.0], [500.0])[0])
    assert abs(got + D) <= 1e-3


@pytest.mark.parametrize("seed", range(6))
def test_the_bowl_is_depth_deep_at_any_centre_within_the_fine_grids_interpolation(
    seed: int,
) -> None:
    rng = random.Random(seed)
    base = hilly()
    hf = hilly()
    cx, cy = rng.uniform(100, 900), rng.uniform(100, 900)
    d, r = rng.uniform(0.5, 4.0), rng.uniform(3.0, 20.0)
    hf.set_crater((1, 2, 3), CraterShape(cx, cy, r, r, d))
    got = float(hf.height([cx], [cy])[0] - base.height([cx], [cy])[0])
    # the bilinear fine grid over the paraboloid (d + h) rho^2 errs at most A fine^2 / 2 (A the
    # curvature (d + h) / r^2), plus half a millimetre of rounding
    tol = (d + RIM * d) / (r * r) * hf.fine**2 / 2 + 0.0005
    assert -d <= got <= -d + tol + 1e-9


def test_the_rim_stands_just_outside_the_radius_and_nothing_changes_beyond_reach() -> None:
    base = hilly()
    hf = hilly()
    cx, cy = 500.0, 500.0
    hf.set_crater((1, 2, 3), CraterShape(cx, cy, R, R, D))
    ang = np.linspace(0.0, 2 * math.pi, 73)
    for rho in (1.02, 1.05, 1.1, 1.2, 1.5, 1.9):
        x, y = cx + rho * R * np.cos(ang), cy + rho * R * np.sin(ang)
        dz = hf.height(x, y) - base.height(x, y)
        assert (dz > 0).all()
        if rho >= 1.1:  # a fine cell's diagonal (0.7 m) past the crest's kink, which it rounds off
            assert np.allclose(dz, H * (REACH - rho) ** 2, atol=5e-3)
        else:
            assert (dz < H + 1e-3).all() and (dz > 0.8 * H * (REACH - rho) ** 2).all()
    for rho in (2.08, 2.5, 3.0, 6.0):  # beyond 2 R plus a fine cell's diagonal: the old ground
        x, y = cx + rho * R * np.cos(ang), cy + rho * R * np.sin(ang)
        assert np.array_equal(hf.height(x, y), base.height(x, y))


def test_the_profile_is_continuous_and_zero_from_reach_on() -> None:
    s = CraterShape(0.0, 0.0, 3.0, 5.0, 2.0, 0.4)
    c, n = math.cos(0.4), math.sin(0.4)
    for rho, want in [(0.0, -2.0), (0.5, (2.0 + RIM * 2.0) * 0.25 - 2.0), (1.0, RIM * 2.0),
                      (1.5, RIM * 2.0 * 0.25), (2.0, 0.0), (2.0001, 0.0), (7.0, 0.0)]:  # fmt: skip
        along = s.offsets(np.array([rho * 3.0 * c]), np.array([rho * 3.0 * n]))[0]
        across = s.offsets(np.array([-rho * 5.0 * n]), np.array([rho * 5.0 * c]))[0]
        assert along == pytest.approx(want, abs=1e-12) and across == pytest.approx(want, abs=1e-12)
    eps = 1e-9
    below = s.offsets(np.array([(1 - eps) * 3.0 * c]), np.array([(1 - eps) * 3.0 * n]))[0]
    above = s.offsets(np.array([(1 + eps) * 3.0 * c]), np.array([(1 + eps) * 3.0 * n]))[0]
    assert below == pytest.approx(above, abs=1e-6)  # bowl meets rim at the crest


def test_bounds_hold_the_whole_rotated_ellipse() -> None:
    s = CraterShape(10.0, -20.0, 9.0, 2.0, 1.0, 0.9)
    x0, y0, x1, y1 = s.bounds()
    t = np.linspace(0.0, 2 * math.pi, 10_001)
    # the rho = REACH ellipse
    ex = REACH * (9.0 * np.cos(t) * math.cos(0.9) - 2.0 * np.sin(t) * math.sin(0.9))
    ey = REACH * (9.0 * np.cos(t) * math.sin(0.9) + 2.0 * np.sin(t) * math.cos(0.9))
    assert x0 <= 10.0 + ex.min() + 1e-9 and x1 >= 10.0 + ex.max() - 1e-9
    assert y0 <= -20.0 + ey.min() + 1e-9 and y1 >= -20.0 + ey.max() - 1e-9
    assert x1 - x0 == pytest.approx(ex.max() - ex.min(), rel=1e-6)  # tight
    assert y1 - y0 == pytest.approx(ey.max() - ey.min(), rel=1e-6)


# -- exact adding and removing ---------------------------------------------------------------------------
def test_removing_a_crater_restores_the_exact_digest() -> None:
    hf = hilly(seed=3)
    pristine = hf.digest()
    hf.set_crater((1, 2, 1), CraterShape(500.0, 500.0, R, R, D))
    hf.set_crater((1, 2, 2), CraterShape(512.3, 495.1, 6.0, 4.0, 1.5, 1.1))  # overlapping
    before = hf.digest()
    cells = hf.tiled_cells().tolist()
    assert before != pristine
    assert hf.set_crater((1, 2, 3), CraterShape(507.7, 503.9, 12.0, 12.0, 3.0)) is not None
    assert hf.digest() != before
    hf.set_crater((1, 2, 3), None)
    assert hf.digest() == before and hf.tiled_cells().tolist() == cells
    assert hf.set_crater((1, 2, 3), None) is None  # nothing there: no change
    hf.set_crater((1, 2, 1), None)
    hf.set_crater((1, 2, 2), None)
    assert hf.digest() == pristine and len(hf.tiled_cells()) == 0 and not hf.craters
    assert hf.digest() == hilly(seed=3).digest()


def test_a_new_shape_for_the_same_key_is_removing_then_adding() -> None:
    a = CraterShape(300.0, 700.0, R, R, D)
    b = CraterShape(305.0, 690.0, 7.0, 12.0, 1.0, 0.3)
    modified, swapped, only_b = hilly(), hilly(), hilly()
    for hf in (modified, swapped, only_b):
        hf.set_crater((1, 9, 1), CraterShape(298.0, 702.0, 4.0, 4.0, 0.7))  # a neighbour
    modified.set_crater((1, 2, 5), a)
    wm = modified.set_crater((1, 2, 5), b)
    swapped.set_crater((1, 2, 5), a)
    wr = swapped.set_crater((1, 2, 5), None)
    wa = swapped.set_crater((1, 2, 5), b)
    only_b.set_crater((1, 2, 5), b)
    assert modified.digest() == swapped.digest() == only_b.digest()
    assert (
        modified.craters == only_b.craters == {(1, 9, 1): only_b.craters[(1, 9, 1)], (1, 2, 5): b}
    )
    assert wm is not None and wr is not None and wa is not None
    assert wm == wr.union(wa)  # the modification re-draws the old shape's cells and the new's
    assert modified.set_crater((1, 2, 5), b) is None  # the same shape again changes nothing


@pytest.mark.parametrize("seed", range(8))
def test_a_crater_changes_only_cells_inside_its_window(seed: int) -> None:
    rng = random.Random(seed)
    hf = hilly(extent=400.0, cell=10.0, seed=seed)
    for n in range(4):  # craters already there, some near the new one
        hf.set_crater((1, 3, n), CraterShape(rng.uniform(0, 400), rng.uniform(0, 400),
                                              rng.uniform(2, 15), rng.uniform(2, 15), 1.0))  # fmt: skip
    if seed % 2:  # at an edge or a corner: the window is clipped to the field
        cx, cy = rng.choice([0.0, 400.0, rng.uniform(0, 400)]), rng.choice([0.0, 400.0, -3.0])
    else:
        cx, cy = rng.uniform(30, 370), rng.uniform(30, 370)
    shape = CraterShape(cx, cy, rng.uniform(2, 20), rng.uniform(2, 20), rng.uniform(0.5, 3),
                        rng.uniform(-3.2, 3.2))  # fmt: skip
    full = Window(0, 0, hf.nx, hf.ny)
    x, y = fine_nodes(hf, full)
    z0, h0, tiles0 = hf.z.copy(), hf.height(x, y), set(map(tuple, hf.tiled_cells().tolist()))
    fine0 = {c: hf.fine_heights(*c) for c in tiles0}
    w = hf.set_crater((1, 2, 7), shape)
    assert w is not None
    # the window is exactly the cells meeting the crater's box, clipped to the field
    bx0, by0, bx1, by1 = shape.bounds()
    assert w.i0 == max(0, math.floor(bx0 / 10.0)) and w.i1 == min(hf.nx, math.floor(bx1 / 10.0) + 1)
    assert w.j0 == max(0, math.floor(by0 / 10.0)) and w.j1 == min(hf.ny, math.floor(by1 / 10.0) + 1)
    assert np.array_equal(hf.z, z0)  # the base grid is never written
    h1 = hf.height(x, y)
    changed = h1 != h0
    assert changed.any()
    inside = (x >= w.i0 * 10.0) & (x <= w.i1 * 10.0) & (y >= w.j0 * 10.0) & (y <= w.j1 * 10.0)
    assert not (changed & ~inside).any()
    tiles1 = set(map(tuple, hf.tiled_cells().tolist()))
    for j, i in tiles1 ^ tiles0:
        assert w.j0 <= j < w.j1 and w.i0 <= i < w.i1
    for j, i in tiles0 & tiles1:
        if not (w.j0 <= j < w.j1 and w.i0 <= i < w.i1):
            assert np.array_equal(hf.fine_heights(j, i), fine0[(j, i)])
    assert hf.take_dirty() is not None and hf.take_dirty() is None


def test_a_crater_wholly_outside_the_field_is_refused_and_kept_nowhere() -> None:
    hf = hilly(extent=200.0)
    d = hf.digest()
    assert hf.set_crater((1, 2, 1), CraterShape(-50.0, 100.0, R, R, D)) is None  # reach 20 m
    assert hf.set_crater((1, 2, 2), CraterShape(100.0, 221.0, R, R, D)) is None
    assert hf.refused == 2 and not hf.craters and hf.digest() == d and hf.changes == 0
    w = hf.set_crater((1, 2, 3), CraterShape(-15.0, 100.0, R, R, D))  # only its outer rim inside
    assert w is not None and w.i0 == 0 and w.i1 == 1 and (1, 2, 3) in hf.craters
    assert (
        hf.height([0.0, 2.0], [100.0, 100.0])
        > hilly(extent=200.0).height([0.0, 2.0], [100.0, 100.0])
    ).all()
    # moving an existing crater out of the field removes it
    assert hf.set_crater((1, 2, 3), CraterShape(-500.0, 100.0, R, R, D)) is not None
    assert not hf.craters and hf.digest() == d


@settings(max_examples=30, deadline=None)
@given(
    shapes=st.lists(
        st.tuples(
            st.floats(-30, 230),
            st.floats(-30, 230),
            st.floats(0.6, 25),
            st.floats(0.6, 25),
            st.floats(0.05, 6),
            st.floats(-3.2, 3.2),
        ),  # fmt: skip
        min_size=1,
        max_size=6,
    ),
    data=st.data(),
)
def test_any_order_of_adding_and_removing_gives_the_same_bits(
    shapes: list[tuple[float, ...]], data: st.DataObject
) -> None:
    keys = [(1, 2, n) for n in range(len(shapes))]
    ref = hilly(extent=200.0)
    for k, s in zip(keys, shapes, strict=True):
        ref.set_crater(k, CraterShape(*s))
    hf = hilly(extent=200.0)
    for k in data.draw(st.permutations(keys)):
        hf.set_crater(k, CraterShape(*shapes[k[2]]))
    extra = data.draw(st.lists(st.sampled_from(keys), max_size=4))
    for k in extra:  # remove, then put back
        hf.set_crater(k, None)
    for k in reversed(extra):
        hf.set_crater(k, CraterShape(*shapes[k[2]]))
    assert hf.digest() == ref.digest()
    assert hf.craters == ref.craters


# -- records -> shapes -----------------------------------------------------------------------------------
def crater_record(**kw: object) -> Record:
    base: dict[str, object] = dict(owner=(1, 10), seq=4, object_id=7, object_type=ObjectType.CRATER,
                                   location=(100.0, 200.0, 31.0), height=(-1.5, 0.0),
                                   length=(-3.0, 5.0), width=(-2.0, 2.0))  # fmt: skip
    base.update(kw)
    return Record(**base)  # type: ignore[arg-type]


def test_crater_shape_of_a_record_centre_radii_depth_and_heading() -> None:
    s = crater_shape(crater_record())
    assert s == CraterShape(101.0, 200.0, 4.0, 2.0, 1.5, 0.0)
    psi = 0.7
    s = crater_shape(crater_record(orientation=(psi, 0.3, -0.2)))
    assert s is not None
    assert s.cx == pytest.approx(100.0 + math.cos(psi)) and s.cy == pytest.approx(
        200.0 + math.sin(psi)
    )
    assert (s.rx, s.ry, s.depth, s.psi) == (4.0, 2.0, 1.5, psi)
    # the ends of the length extents lie on the crest (rho = 1), wherever the heading points
    for along in (-3.0, 5.0):
        x = 100.0 + along * math.cos(psi)
        y = 200.0 + along * math.sin(psi)
        assert s.offsets(np.array([x]), np.array([y]))[0] == pytest.approx(RIM * 1.5, abs=1e-9)
    for across in (-2.0, 2.0):  # and the width's, across the heading from the centre
        x = s.cx - across * math.sin(psi)
        y = s.cy + across * math.cos(psi)
        assert s.offsets(np.array([x]), np.array([y]))[0] == pytest.approx(RIM * 1.5, abs=1e-9)
    # an off-centre width extent moves the centre across the heading
    s = crater_shape(crater_record(width=(1.0, 3.0), length=(-4.0, 4.0), orientation=(psi, 0, 0)))
    assert s is not None and s.ry == 1.0
    assert s.cx == pytest.approx(100.0 - 2.0 * math.sin(psi))
    assert s.cy == pytest.approx(200.0 + 2.0 * math.cos(psi))


@pytest.mark.parametrize(
    "kw",
    [
        {"appearance": 0},  # deleted
        {"object_type": ObjectType.BUILDING},
        {"object_type": 0},
        {"length": (2.0, 2.0)},
        {"width": (1.0, -1.0)},
        {"height": (0.0, 0.0)},
        {"height": (1.5, 3.0)},  # a mound is not a crater
        {"length": (-math.inf, 3.0)},
        {"width": (-2.0, math.nan)},
        {"height": (-math.inf, 0.0)},
        {"location": (math.nan, 0.0, 0.0)},
        {"location": (0.0, math.inf, 0.0)},
        {"orientation": (math.nan, 0.0, 0.0)},
    ],
)
def test_crater_shape_is_none_for_anything_but_a_standing_finite_crater(
    kw: dict[str, object],
) -> None:
    assert crater_shape(crater_record(**kw)) is None


def test_a_tombstone_makes_no_crater_and_keys_sort_canonically() -> None:
    assert crater_shape(tombstone((1, 10), 9, 7, (100.0, 200.0, 0.0))) is None
    assert crater_key((1, 10), 7) == (1, 10, 7)
    assert sorted([crater_key((2, 1), 1), crater_key((1, 10), 9), crater_key((1, 10), 2)]) == [
        (1, 10, 2), (1, 10, 9), (2, 1, 1)]  # fmt: skip


def test_follow_adds_modifies_and_removes_the_craters_of_record_changes() -> None:
    hf = hilly()
    pristine = hf.digest()
    a = crater_record(location=(500.0, 500.0, 0.0))
    hf.follow(None, a)
    assert set(hf.craters) == {(1, 10, 7)}
    moved = crater_record(seq=5, location=(520.0, 480.0, 0.0))
    hf.follow(a, moved)
    assert hf.craters[(1, 10, 7)] == crater_shape(moved)
    only = hilly()
    only.set_crater((1, 10, 7), crater_shape(moved))
    assert hf.digest() == only.digest()
    gone = tombstone((1, 10), 6, 7, moved.location)
    hf.follow(moved, gone)
    assert not hf.craters and hf.digest() == pristine
    hf.follow(None, moved)
    hf.follow(moved, None)  # a dropped host
    assert hf.digest() == pristine
    hf.follow(None, crater_record(object_type=ObjectType.BUILDING))  # no crater, no change
    assert hf.digest() == pristine and hf.changes == 5


# -- determinism (issue 11's "must show") ------------------------------------------------------------------
def _records(rng: random.Random, n: int, extent: float) -> list[Record]:
    recs = []
    clusters = [(rng.uniform(0, extent), rng.uniform(0, extent)) for _ in range(12)]
    for k in range(n):
        owner = (1, 10 + k % 3)
        kind = k % 5
        if kind in (0, 1):  # clustered: overlapping
            cx, cy = clusters[k % len(clusters)]
            x, y = cx + rng.uniform(-15, 15), cy + rng.uniform(-15, 15)
        elif kind == 2:  # on or across an edge, corners included
            x = rng.choice(
                [0.0, extent, rng.uniform(-10, 10), extent + rng.uniform(-10, 10), -60.0]
            )
            y = rng.choice([0.0, extent, rng.uniform(0, extent), rng.uniform(-10, 10)])
        else:
            x, y = rng.uniform(0, extent), rng.uniform(0, extent)
        r = rng.uniform(1.0, 12.0)
        e = rng.uniform(0.5, 1.5)
        psi = 0.0 if k % 4 else rng.uniform(-math.pi, math.pi)
        recs.append(crater_record(owner=owner, seq=k + 1, object_id=k // 3 + 1,
                                  location=(x, y, 0.0), orientation=(psi, 0.0, 0.0),
                                  height=(-rng.uniform(0.3, 3.0), 0.0), length=(-r, r),
                                  width=(-r * e, r * e)))  # fmt: skip
    return recs


def test_200_craters_in_20_orders_with_removals_and_readds_give_one_digest_and_rebuild() -> None:
    rng = random.Random(11)
    extent = 800.0
    recs = _records(rng, 200, extent)
    shapes = {crater_key(r.owner, r.object_id): crater_shape(r) for r in recs}
    assert len(shapes) == 200 and all(s is not None for s in shapes.values())
    fresh = hilly(extent=extent, cell=20.0, seed=5)
    rebuilt = hilly(extent=extent, cell=20.0, seed=5)
    rebuilt.rebuild(recs)
    digests = set()
    for _ in range(20):
        hf = hilly(extent=extent, cell=20.0, seed=5)
        keys = list(shapes)
        rng.shuffle(keys)
        pending = keys
        done: list[tuple[int, int, int]] = []
        while pending:
            k = pending.pop()
            roll = rng.random()
            if roll < 0.1:  # first a wrong shape, then the right one (a modification)
                wrong = shapes[k]
                assert wrong is not None
                hf.set_crater(k, CraterShape(wrong.cx + 3.0, wrong.cy, wrong.rx, wrong.ry, 1.0))
            hf.set_crater(k, shapes[k])
            done.append(k)
            if roll > 0.75 and done:  # remove one already there; it comes back later
                gone = done.pop(rng.randrange(len(done)))
                hf.set_crater(gone, None)
                pending.insert(rng.randrange(len(pending) + 1), gone)
        assert set(hf.craters) == set(rebuilt.craters)
        digests.add(hf.digest())
    assert digests == {rebuilt.digest()}
    assert rebuilt.digest() != fresh.digest()
    assert 0 < rebuilt.refused < 200 and len(rebuilt.craters) == 200 - rebuilt.refused
    # a rebuild over a used field forgets what was there
    hf.set_crater((9, 9, 9), CraterShape(400.0, 400.0, 30.0, 30.0, 5.0))
    hf.rebuild(recs)
    assert hf.digest() == rebuilt.digest()
    hf.rebuild([])
    assert hf.digest() == fresh.digest()


def test_craters_beyond_the_limits_deform_nothing_on_any_host() -> None:
    # a remote Create/Modify may carry any float32: a 1e30 m crater must not exhaust memory
    from dynfx.terrain.craters import MAX_DEPTH_M, MAX_RADIUS_M

    def rec(r: float, d: float) -> Record:
        return Record((1, 2), 1, 1, object_type=ObjectType.CRATER, location=(500.0, 500.0, 0.0),
                      height=(-d, 0.0), length=(-r, r), width=(-r, r))  # fmt: skip

    assert crater_shape(rec(MAX_RADIUS_M, MAX_DEPTH_M)) is not None
    assert crater_shape(rec(MAX_RADIUS_M * 1.01, 1.0)) is None
    assert crater_shape(rec(5.0, MAX_DEPTH_M * 1.01)) is None
    assert crater_shape(rec(1e30, 1e30)) is None


def test_craters_that_cancel_leave_no_tile_behind() -> None:
    # a crater and its exact opposite (a mound) leave the canonical form of level ground
    hf = HeightField.flat(0.0, 0.0, 1000.0, 1000.0, 10.0)
    level = hf.digest()
    a = CraterShape(500.0, 500.0, 10.0, 10.0, 2.5)
    hf._add(a, +1)
    hf._add(a, -1)
    assert hf.tiled_cells().shape == (0, 2) and hf.digest() == level
