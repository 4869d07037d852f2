"""Distributions exactly as thesis IV.B.6 describes them."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from dynfx.clouds.cloudfile import CloudDesign
from dynfx.clouds.distributions import (
    NORMAL_FRACTIONS,
    DepthRefused,
    Distribution,
    arrange,
    check_depth,
    normal,
    normal_column_counts,
    symmetrical_normal,
    uniform,
)


def test_hundred_puffs_normal_columns_follow_the_curve_and_add_up():
    counts = normal_column_counts(100)
    assert counts == [2, 14, 34, 34, 14, 2]
    assert sum(counts) == 100
    # each column within one puff of its share of the normal curve
    for c, f in zip(counts, NORMAL_FRACTIONS, strict=True):
        assert abs(c - 100 * f / sum(NORMAL_FRACTIONS)) < 1


def test_normal_positions_have_those_column_counts():
    grid = normal(100, depth=1)
    cols, per_col = np.unique(grid[:, 0], return_counts=True)
    assert cols.tolist() == [0, 1, 2, 3, 4, 5]
    assert per_col.tolist() == [2, 14, 34, 34, 14, 2]


@given(st.integers(min_value=1, max_value=5000))
def test_column_counts_always_add_up_and_stay_near_quota(n):
    counts = normal_column_counts(n)
    assert sum(counts) == n
    total = sum(NORMAL_FRACTIONS)
    assert all(abs(c - n * f / total) < 1 for c, f in zip(counts, NORMAL_FRACTIONS, strict=True))


def test_normal_column_built_bottom_up_depth_per_row():
    # the thesis's example: a column of 6 puffs at depth 3 is 2 rows of 3
    grid = normal(200, depth=3)
    first = grid[grid[:, 0] == 0]  # 200 puffs -> 4 in the leftmost column
    assert normal_column_counts(200)[0] == 4
    assert first[:, 2].tolist() == [0, 0, 0, 1]
    col2 = grid[grid[:, 0] == 1]
    assert len(col2) == normal_column_counts(200)[1]
    rows, per_row = np.unique(col2[:, 2], return_counts=True)
    assert rows.tolist() == list(range(len(rows)))
    assert all(k == 3 for k in per_row[:-1])
    # within a column, rows never go down in build order
    assert np.all(np.diff(col2[:, 2]) >= 0)


def test_symmetrical_rows_alternate_above_and_below_starting_above():
    grid = symmetrical_normal(100, depth=1)
    col = grid[grid[:, 0] == 2]  # 34 puffs, one per row at depth 1
    signs = np.sign(col[:, 2])
    assert signs[0] == 1
    assert signs.tolist() == [1 if i % 2 == 0 else -1 for i in range(len(col))]
    # mirror image: as many rows above as below (34 rows)
    assert (col[:, 2] > 0).sum() == (col[:, 2] < 0).sum() == 17
    assert sorted(col[col[:, 2] > 0, 2]) == sorted(-col[col[:, 2] < 0, 2])


def test_symmetrical_depth_ten_rows_alternate():
    grid = symmetrical_normal(100, depth=10)
    col = grid[grid[:, 0] == 2]  # 34 puffs at depth 10: rows of 10, 10, 10, 4
    row_z = [col[i, 2] for i in (0, 10, 20, 30)]
    assert [np.sign(z) for z in row_z] == [1, -1, 1, -1]
    assert np.all(col[:10, 2] == col[0, 2])


def test_uniform_follows_figure_4_order():
    grid = uniform(100, rows=4, depth=3)
    # first column: bottom row's 3 puffs front to back, then the next row up ... 4 rows
    first = grid[:12]
    assert np.all(first[:, 0] == 0)
    assert first[:, 2].tolist() == [0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3]
    assert first[:3, 1].tolist() == [-1, 0, 1]
    # then right, back down to the first row
    assert grid[12].tolist() == [1, -1, 0]
    assert np.all(np.diff(grid[:, 0]) >= 0)
    cols = np.unique(grid[:, 0])
    assert len(cols) == 9  # ceil(100 / 12)
    # last column: 4 puffs, a row of 3 and a partial row of 1 centred in depth
    last = grid[grid[:, 0] == 8]
    assert last.tolist() == [[8, -1, 0], [8, 0, 0], [8, 1, 0], [8, 0, 1]]


def test_uniform_no_two_puffs_share_a_place():
    for n, rows, depth in [(100, 4, 3), (200, 5, 5), (200, 4, 10), (50, 3, 3), (1, 1, 1)]:
        grid = uniform(n, rows, depth)
        assert len({tuple(p) for p in grid.tolist()}) == n


@pytest.mark.parametrize(("depth", "too_few", "enough"), [(3, 19, 20), (5, 49, 50), (10, 99, 100)])
def test_depth_requests_refused_below_the_thesis_limits(depth, too_few, enough):
    with pytest.raises(DepthRefused, match=f"at least {enough} puffs"):
        check_depth(depth, too_few)
    check_depth(depth, enough)
    for kind in (Distribution.UNIFORM, Distribution.NORMAL, Distribution.SYMMETRICAL_NORMAL):
        with pytest.raises(DepthRefused):
            arrange(kind, too_few, rows=2, depth=depth)
        assert arrange(kind, enough, rows=2, depth=depth).shape == (enough, 3)


def test_depth_not_offered_is_refused():
    with pytest.raises(DepthRefused, match="not offered"):
        check_depth(4, 1000)


def test_design_puffs_scaled_overlapping_and_centred():
    d = CloudDesign(puff_count=100, scale=10.0).with_distribution(Distribution.UNIFORM, 3, rows=4)
    centres, sizes = d.puffs()
    assert centres.shape == (100, 3) and sizes.shape == (100,)
    assert np.all(sizes == 10.0)
    # centred: the extent is symmetric about the origin
    np.testing.assert_allclose(centres.min(axis=0), -centres.max(axis=0))
    # neighbours closer than a diameter (overlap, no holes) but not on top of each other
    step = np.abs(centres[1] - centres[0]).max()
    assert 0 < step < 2 * sizes[0]


def test_changing_the_count_puts_puffs_back_in_a_row():
    d = CloudDesign(puff_count=100).with_distribution(Distribution.NORMAL, 10).with_count(30)
    assert d.distribution is Distribution.ROW
    centres, _ = d.puffs()
    assert np.all(centres[:, 1:] == 0) and len(np.unique(centres[:, 0])) == 30


def test_puff_shades_darken_towards_the_base():
    d = CloudDesign(puff_count=100).with_distribution(Distribution.NORMAL, 1)
    shades = d.puff_shades()
    z = d.puffs()[0][:, 2]
    assert shades.min() == pytest.approx(d.material.bottom_shade)
    assert shades.max() == pytest.approx(1.0)
    assert shades[np.argmin(z)] == shades.min() and shades[np.argmax(z)] == 1.0
    order = np.argsort(z)
    assert np.all(np.diff(shades[order]) >= -1e-12)  # never brighter lower down
    assert np.all(CloudDesign(puff_count=30).puff_shades() == 1.0)  # a flat row: all alike
