"""Natural clouds from the thesis's distributions: the presets' shapes, seeds, shading and normals,
the cloud file's version 2, and the clouds a design puts in the wind world."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from dynfx.clouds import cloudfile as cf
from dynfx.clouds import natural as nt
from dynfx.clouds.distributions import NORMAL_FRACTIONS, Distribution
from dynfx.clouds.presets import NAMES, fair_weather_field, preset
from dynfx.clouds.puff import Light, Material, shade, sun_direction
from dynfx.errors import UserError

CUMULI = ("cumulus_humilis", "cumulus_congestus")


def stats(name: str, seed: int = 0) -> dict[str, float]:
    return nt.layout_stats(*preset(name, seed).puffs())


def test_one_column_per_standard_deviation_is_the_thesis_s_six_fractions() -> None:
    assert np.array_equal(nt.normal_areas(1.0), NORMAL_FRACTIONS)
    finer = nt.normal_areas(1.75)
    assert finer.size == 11 and finer.sum() == pytest.approx(0.9973, abs=1e-4)
    assert np.allclose(finer, finer[::-1])  # symmetric about the middle column


def test_largest_remainder_adds_up_and_prefers_the_middle_on_ties() -> None:
    q = np.array([0.5, 1.5, 1.5, 0.5])
    counts = nt.largest_remainder(q, 4, np.abs(np.arange(4) - 1.5))
    assert counts.sum() == 4 and counts.tolist() == [0, 2, 2, 0]
    rng = np.random.default_rng(3)
    for n in (1, 7, 50, 333):
        w = rng.random(20)
        assert nt.largest_remainder(w / w.sum() * n, n, np.zeros(20)).sum() == n


@pytest.mark.parametrize("name", NAMES)
def test_every_preset_has_a_flat_base_and_its_puff_count(name: str) -> None:
    d = preset(name)
    centres, sizes = d.puffs()
    assert centres.shape == (d.puff_count, 3) and sizes.shape == (d.puff_count,)
    assert np.all(sizes > 0)
    s = nt.layout_stats(centres, sizes)
    assert s["base_flatness"] > 0.95, s  # the bottoms of the underside puffs are level
    assert s["size_spread"] > 0.04, s  # not one puff size (the thesis's lattice has 0)


@pytest.mark.parametrize("name", CUMULI)
def test_cumulus_tops_are_rounded(name: str) -> None:
    # the preset and most of its kind: the tops follow a dome (R² of top = a - b r²)
    assert stats(name)["top_roundness"] > 0.7
    rounds = [stats(name, seed)["top_roundness"] for seed in range(12)]
    assert np.median(rounds) > 0.6


def test_the_presets_have_the_shapes_of_their_kinds_and_differ() -> None:
    s = {n: stats(n) for n in NAMES}
    assert s["cumulus_humilis"]["aspect"] > 1.8  # wide and flat
    assert 0.6 < s["cumulus_congestus"]["aspect"] < 1.3  # as tall as it is wide
    assert s["stratocumulus"]["aspect"] > 3.5  # a sheet
    assert s["cumulus_congestus"]["height_m"] > 2.5 * s["cumulus_humilis"]["height_m"]
    for a, b in itertools.combinations(NAMES, 2):
        va = np.array([s[a]["aspect"], s[a]["height_m"] / 1000, s[a]["width_m"] / 1000])
        vb = np.array([s[b]["aspect"], s[b]["height_m"] / 1000, s[b]["width_m"] / 1000])
        assert np.abs(va - vb).max() > 0.25, (a, b)


def test_the_thesis_s_normal_cloud_is_a_lattice_the_presets_are_not() -> None:
    thesis = cf.CloudDesign(puff_count=40, scale=60.0).with_distribution(Distribution.NORMAL, 3)
    ts = nt.layout_stats(*thesis.puffs())
    assert ts["size_spread"] == 0.0
    c, _ = thesis.puffs()
    assert len(np.unique(np.round(c[:, 2], 6))) <= 5  # stacked rows
    hc, _ = preset("cumulus_humilis").puffs()
    assert len(np.unique(np.round(hc[:, 2], 6))) > 20  # puffs off the lattice


@pytest.mark.parametrize("name", NAMES)
def test_a_seed_is_one_cloud_and_another_seed_another(name: str) -> None:
    a, b, c = (preset(name, s).puffs()[0] for s in (4, 4, 5))
    assert np.array_equal(a, b)
    assert a.shape != c.shape or not np.allclose(a, c)


def test_the_base_is_darker_and_normals_point_out_of_the_cloud() -> None:
    d = preset("cumulus_congestus")
    c, s = d.puffs()
    shades = d.puff_shades()
    assert shades.min() == pytest.approx(d.material.bottom_shade)
    assert shades.max() == pytest.approx(1.0)
    low, high = c[:, 2] < np.percentile(c[:, 2], 15), c[:, 2] > np.percentile(c[:, 2], 85)
    assert shades[low].mean() < shades[high].mean() - 0.2
    n = d.puff_normals()
    assert np.all(np.linalg.norm(n, axis=1) <= 1.0 + 1e-9)
    assert n[high, 2].mean() > 0.5 and n[low, 2].mean() < 0.0  # tops face up, the base down
    east = c[:, 0] > np.percentile(c[:, 0], 85)
    assert n[east, 0].mean() > 0.4
    thesis = cf.CloudDesign(puff_count=30, scale=10.0)
    assert not np.any(thesis.puff_normals())  # the thesis's clouds: each puff lit alone


def test_the_light_model_lights_the_sun_side_of_a_natural_cloud() -> None:
    m, light = Material(), Light(quadrant=1)
    sun = sun_direction(1).astype(float)
    facing = np.array([0.0, 0.0, 1.0])  # the puff's own normal, towards the eye above
    lit = shade(facing, facing, m, light, height_shade=1.0, cloud_normal=sun)[0]
    dark = shade(facing, facing, m, light, height_shade=1.0, cloud_normal=-sun)[0]
    base = shade(facing, facing, m, light, height_shade=0.6, cloud_normal=-sun)[0]
    assert lit[:3].mean() > dark[:3].mean() + 0.2
    assert base[:3].mean() < dark[:3].mean() - 0.1  # the base's shade dims the whole colour
    thesis = shade(facing, facing, m, light, height_shade=1.0)[0]
    assert np.allclose(shade(facing, facing, m, light, cloud_normal=(0, 0, 0))[0], thesis)


@pytest.mark.parametrize("name", NAMES)
def test_presets_load_and_save_as_cloud_files_version_2(name: str, tmp_path) -> None:
    d = preset(name, 7)
    path = cf.save(d, tmp_path / f"{name}.json")
    doc = json.loads(path.read_text())
    assert doc["version"] == 2 and doc["distribution"]["seed"] == 7
    assert doc["distribution"]["kind"] == name
    back = cf.load(path)
    assert back == d
    assert np.array_equal(back.puffs()[0], d.puffs()[0])


def test_the_thesis_s_clouds_are_still_written_as_version_1(tmp_path) -> None:
    d = cf.CloudDesign(puff_count=100).with_distribution(Distribution.UNIFORM, 3, 4)
    doc = cf.to_dict(d)
    assert doc["version"] == 1 and "seed" not in doc["distribution"]
    assert cf.from_dict(doc) == d


def test_version_1_files_cannot_hold_natural_clouds() -> None:
    doc = cf.to_dict(preset("cumulus_humilis"))
    doc["version"] = 1
    with pytest.raises(UserError, match=r"distribution.seed: needs version 2"):
        cf.from_dict(doc, "old.json")
    del doc["distribution"]["seed"]
    with pytest.raises(UserError, match=r"distribution.kind: cumulus_humilis needs version 2"):
        cf.from_dict(doc, "old.json")
    doc = cf.to_dict(preset("stratocumulus"))
    doc["distribution"]["seed"] = -1
    with pytest.raises(UserError, match=r"distribution.seed: expected a whole number"):
        cf.from_dict(doc, "bad.json")


def test_preset_names_and_a_bad_one() -> None:
    assert preset("Cumulus-Humilis").distribution is Distribution.CUMULUS_HUMILIS
    with pytest.raises(UserError, match="no cloud preset 'cirrus'"):
        preset("cirrus")


def test_the_fair_weather_field_puts_fifty_varied_cumulus_in_the_wind_world() -> None:
    d = fair_weather_field(3)
    clouds = d.field_clouds(seed=1)
    assert len(clouds) == 50
    counts = np.array([len(c[1]) for c in clouds])
    assert counts.max() <= 50 and counts.min() >= 12 and counts.std() > 4
    widths = np.array([nt.layout_stats(c[0], c[1])["width_m"] for c in clouds])
    heights = np.array([nt.layout_stats(c[0], c[1])["height_m"] for c in clouds])
    assert widths.max() > 1.8 * widths.min() and heights.max() > 2 * heights.min()
    for centres, sizes, shades, normals, ref in clouds:
        assert ref is not None
        assert centres[ref, 2] - sizes[ref] == pytest.approx((centres[:, 2] - sizes).min(), abs=5)
        assert shades.shape == sizes.shape and normals.shape == centres.shape
    assert d.spawn_z() == cf.NATURAL_BASE_M
    again = [c[0] for c in d.field_clouds(seed=1)]
    assert all(np.array_equal(a, c[0]) for a, c in zip(again, clouds, strict=True))


def test_a_natural_kind_fills_the_wind_world_with_its_kind_within_the_puff_limit() -> None:
    d = preset("cumulus_congestus")  # 150 puffs: over the thesis's 50-puff limit
    clouds = d.field_clouds(seed=2)
    assert len(clouds) == 50
    assert all(len(c[1]) <= 50 for c in clouds)
    # fewer, larger puffs keep a congestus's size
    assert np.mean([c[1].mean() for c in clouds]) > 1.2 * d.scale
    thesis = cf.CloudDesign(puff_count=40, scale=60.0)
    (one,) = thesis.field_clouds(seed=2)
    assert one[4] is None and len(one[1]) == 40 and thesis.spawn_z() is None


def test_the_fair_weather_patch_keeps_its_members_bases_on_one_level() -> None:
    c, s = preset("fair_weather").puffs()
    bottoms = c[:, 2] - s
    assert np.ptp(bottoms[bottoms < np.percentile(bottoms, 30)]) < 0.5 * s.mean()
    assert np.ptp(c[:, 0]) > 1500.0  # a patch of sky, not one cloud
