"""Scenarios: the thesis's one cloud copied, or a field of clouds of several designs, seeded; every
puff of either in one FieldLayout that the viewers draw."""

from __future__ import annotations

import numpy as np
import pytest

from dynfx.clouds.cloudfile import CloudDesign
from dynfx.clouds.distributions import Distribution
from dynfx.clouds.presets import fair_weather_field, preset
from dynfx.winds.population import puff_positions, step
from dynfx.winds.scenario import (
    FieldLayout,
    make_field_scenario,
    make_scenario,
    scenario_for,
)


def _cloud(n: int, size: float, ref: int | None = None):
    c = np.column_stack([np.arange(n) * size, np.zeros(n), np.arange(n) % 2 * size])
    shades = np.linspace(0.6, 1.0, n)
    normals = np.tile([0.0, 0.0, 1.0], (n, 1))
    return c, np.full(n, size), shades, normals, ref


def test_copies_draw_the_same_puffs_as_puff_positions() -> None:
    design = CloudDesign(puff_count=40, scale=60.0).with_distribution(Distribution.NORMAL, 3)
    c, s = design.puffs()
    sc = make_scenario(c, s, seed=4, shades=design.puff_shades())
    p = sc.puffs
    assert p.clouds == sc.layout.clouds == 50 and p.total_puffs == 2000
    assert np.allclose(
        p.centres(sc.state.position),
        puff_positions(sc.state.position, sc.layout.offsets),
        atol=1e-3,
    )
    assert np.array_equal(p.sizes, np.tile(sc.layout.sizes, 50))
    assert np.allclose(p.shades[:40], design.puff_shades()) and not p.normals.any()
    assert p.counts().tolist() == [40] * 50


def test_old_callers_get_unshaded_copies_and_the_default_cloud_rule() -> None:
    c = np.arange(60 * 3, dtype=float).reshape(60, 3)
    sc = make_scenario(c, np.full(60, 30.0), shades=np.zeros(60), normals=np.ones((60, 3)))
    assert sc.layout.default_used and sc.puffs.default_used
    assert sc.puffs.total_puffs == 200 * 5
    assert np.all(sc.puffs.shades == 1.0) and not sc.puffs.normals.any()  # the 5-puff stand-in


def test_a_field_holds_one_cloud_of_each_design_around_its_middle_puff() -> None:
    clouds = [_cloud(3, 10.0, ref=0), _cloud(5, 20.0), _cloud(2, 5.0, ref=1)]
    sc = make_field_scenario(clouds, seed=9, spawn_z=(1200.0, 1300.0))
    p = sc.puffs
    assert sc.layout is p and p.clouds == 3 and p.total_puffs == 10
    assert p.counts().tolist() == [3, 5, 2] and p.puffs_per_cloud == 3
    pos = sc.state.position
    assert np.all((pos[:, 2] >= 1200.0) & (pos[:, 2] <= 1300.0))
    centres = p.centres(pos)
    assert np.allclose(centres[0], pos[0])  # cloud 0's middle puff is its first
    assert np.allclose(centres[3 + 2], pos[1])  # cloud 1's is the thesis's p // 2
    assert np.allclose(centres[8 + 1], pos[2])
    assert np.allclose(centres[4] - centres[3], [20.0, 0.0, 20.0])
    assert np.allclose(p.shades[3:8], np.linspace(0.6, 1.0, 5))
    out = np.empty((10, 3), np.float32)
    assert p.centres(pos, out=out) is out


def test_the_field_moves_with_the_population() -> None:
    sc = make_field_scenario([_cloud(3, 10.0), _cloud(4, 10.0)], seed=2)
    later = step(sc.params, sc.state, 30.0)
    moved = sc.puffs.centres(later.position) - sc.puffs.centres(sc.state.position)
    for k in range(2):
        rows = moved[sc.puffs.cloud == k]
        assert np.allclose(rows, rows[0], atol=1e-3)  # a cloud's puffs move together


def test_one_cloud_alone_is_the_thesis_s_world() -> None:
    (c, s, sh, nm, _) = _cloud(10, 20.0)
    a = make_field_scenario([(c, s, sh, nm, None)], seed=5)
    b = make_scenario(c, s, seed=5, shades=sh, normals=nm)
    assert a.layout.clouds == b.layout.clouds == 50
    assert np.array_equal(a.state.position, b.state.position)
    assert np.array_equal(a.puffs.offsets, b.puffs.offsets)


def test_scenario_for_a_design_asks_it_for_its_clouds_and_their_heights() -> None:
    thesis = CloudDesign(puff_count=30, scale=40.0)
    a = scenario_for(thesis, seed=3)
    c, s = thesis.puffs()
    b = make_scenario(c, s, seed=3)
    assert np.array_equal(a.state.position, b.state.position)  # the thesis's world unchanged
    sky = scenario_for(fair_weather_field(), seed=3)
    assert sky.puffs.clouds == 50 and len(set(sky.puffs.counts().tolist())) > 10
    lo, hi = sky.params.spawn_z
    assert 1000.0 <= lo < hi <= 1500.0
    assert np.all((sky.state.position[:, 2] >= lo) & (sky.state.position[:, 2] <= hi))
    again = scenario_for(fair_weather_field(), seed=3)
    assert np.array_equal(again.puffs.offsets, sky.puffs.offsets)
    other = scenario_for(fair_weather_field(), seed=4)
    assert other.puffs.total_puffs != sky.puffs.total_puffs or not np.array_equal(
        other.puffs.offsets, sky.puffs.offsets
    )
    con = scenario_for(preset("cumulus_congestus"), seed=3)
    assert con.puffs.clouds == 50 and con.puffs.counts().max() <= 50


def test_placed_clouds_and_bad_fields_are_refused() -> None:
    sc = make_field_scenario([_cloud(2, 5.0), _cloud(2, 5.0)], at=[(100.0, 200.0, 1500.0)])
    assert np.allclose(sc.state.position[0], [100.0, 200.0, 1500.0])
    with pytest.raises(ValueError, match="3 placed clouds but the world holds 2"):
        make_field_scenario([_cloud(2, 5.0), _cloud(2, 5.0)], at=[(0.0, 0.0, 1500.0)] * 3)
    with pytest.raises(ValueError, match="at least one cloud"):
        FieldLayout.of([])
    with pytest.raises(ValueError, match="middle puff 7"):
        FieldLayout.of([_cloud(2, 5.0, ref=7), _cloud(2, 5.0)])
    with pytest.raises(ValueError, match="one size per puff"):
        FieldLayout.of([(np.zeros((3, 3)), np.ones(2), None, None, None), _cloud(2, 5.0)])
