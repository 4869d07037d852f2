"""The puff's classic and sprite forms, material, light and shading."""

from __future__ import annotations

import numpy as np
import pytest

from dynfx.clouds.puff import (
    Light,
    Material,
    classic_puff,
    shade,
    sprite_puff,
    step_component,
    sun_direction,
)


def test_classic_puff_is_three_perpendicular_octagon_strips():
    g = classic_puff()
    assert g.vertices.shape == (24, 3) and g.strips.shape == (3, 8)
    assert g.triangle_count == 18  # 6 triangles per 8-vertex strip
    normals = [g.normals[s[0]] for s in g.strips]
    for i in range(3):
        for j in range(i + 1, 3):
            assert abs(float(np.dot(normals[i], normals[j]))) < 1e-6
    for s, n in zip(g.strips, normals, strict=True):
        assert np.all(g.normals[s] == n)  # one normal per polygon
        # the polygon lies in the plane through the centre perpendicular to its normal
        assert np.allclose(g.vertices[s] @ n, 0, atol=1e-6)
        assert np.allclose(np.linalg.norm(g.vertices[s], axis=1), 1.0)


def test_classic_triangles_cover_each_octagon_with_consistent_winding():
    g = classic_puff()
    area = 0.0
    for a, b, c in g.triangles:
        cross = np.cross(g.vertices[b] - g.vertices[a], g.vertices[c] - g.vertices[a])
        assert float(np.dot(cross, g.normals[a])) > 0  # counter-clockwise along the normal
        area += 0.5 * float(np.linalg.norm(cross))
    octagon = 0.5 * 8 * np.sin(2 * np.pi / 8)
    assert area == pytest.approx(3 * octagon, rel=1e-5)


def test_texture_coordinates_cover_each_polygon_within_clamp_range():
    g = classic_puff()
    assert g.texcoords.min() >= 0 and g.texcoords.max() <= 1
    for s in g.strips:
        uv = g.texcoords[s]
        assert uv[:, 0].max() - uv[:, 0].min() == pytest.approx(1.0)
        assert uv[:, 1].max() - uv[:, 1].min() > 0.9


def test_sprite_is_an_octagon_covering_the_round_texture():
    g = sprite_puff()
    assert g.triangle_count == 6 and g.vertices.shape == (8, 3)
    assert np.all(g.vertices[:, 2] == 0)
    # every side is tangent to the unit circle: the whole round texture (alpha 0 beyond r 0.98) shows
    for a, b in zip(g.vertices, np.roll(g.vertices, -1, axis=0), strict=True):
        mid = (a + b) / 2
        assert np.linalg.norm(mid) == pytest.approx(1.0)
    # texture coordinates follow the positions: (x, y) -> (0.5 + x / 2, 0.5 + y / 2)
    np.testing.assert_allclose(g.texcoords, 0.5 + 0.5 * g.vertices[:, :2], atol=1e-6)
    area = sum(
        0.5 * np.linalg.norm(np.cross(g.vertices[b] - g.vertices[a], g.vertices[c] - g.vertices[a]))
        for a, b, c in g.triangles
    )
    assert area == pytest.approx(8 * np.tan(np.pi / 8), rel=1e-5) and area < 4.0


def test_steps_are_tenths_and_clamped():
    assert step_component(0.9, 0.1) == 1.0
    assert step_component(1.0, 0.1) == 1.0
    assert step_component(0.0, -0.1) == 0.0
    v = 0.0
    for _ in range(7):
        v = step_component(v, 0.1)
    assert v == 0.7  # no float drift
    m = Material().stepped("ambient", 0, 0.1)
    assert (
        m.ambient[0] == pytest.approx(Material().ambient[0] + 0.1)
        and m.ambient[1:] == Material().ambient[1:]
    )


def test_quadrants_cycle_both_ways():
    light = Light(quadrant=4)
    assert light.next_quadrant(+1).quadrant == 1
    assert Light(quadrant=1).next_quadrant(-1).quadrant == 4
    d = [sun_direction(q) for q in (1, 2, 3, 4)]
    assert d[0][0] > 0 and d[0][1] > 0  # I: +x +y
    assert d[2][0] < 0 and d[2][1] < 0  # III: south-west
    assert all(v[2] > 0 for v in d)


def test_shade_two_sided_and_sun_side_brighter():
    light = Light(quadrant=1, sun_ambient=(0, 0, 0), model_ambient=(0.2, 0.2, 0.2))
    mat = Material(ambient=(1, 1, 1), diffuse=(1, 1, 1), alpha=0.5)
    to_sun = sun_direction(1)
    black = (0.0, 0.0, 0.0, 1.0)
    lit = shade([to_sun], [to_sun], mat, light, black)
    flipped = shade([-to_sun], [to_sun], mat, light, black)  # back face seen: normal turned round
    assert np.allclose(lit, flipped)
    away = shade([-to_sun], [-to_sun], mat, light, black)
    assert lit[0, 0] > away[0, 0]
    assert away[0, 0] == pytest.approx(0.2)  # only the light model's ambient
    assert lit[0, 3] == pytest.approx(0.5)
    one_sided = shade(
        [-to_sun],
        [to_sun],
        mat,
        Light(quadrant=1, two_sided=False, sun_ambient=(0, 0, 0), model_ambient=(0.2, 0.2, 0.2)),
        black,
    )
    assert one_sided[0, 0] < lit[0, 0]


def test_texture_blend_and_texture_alone():
    mat = Material(ambient=(0, 0, 0), diffuse=(0, 0, 0), alpha=0.5)
    out = shade(
        [[0, 0, 1]],
        [[0, 0, 1]],
        mat,
        Light(sun_ambient=(0, 0, 0), model_ambient=(0, 0, 0)),
        (0.25, 0.25, 0.25, 0.8),
    )
    assert out[0, :3] == pytest.approx([0.25] * 3)
    assert out[0, 3] == pytest.approx(0.4)  # material alpha times texture alpha
    alone = shade(
        [[0, 0, 1]], [[0, 0, 1]], Material(texture_only=True), Light(), (0.3, 0.3, 0.3, 0.7)
    )
    assert alone[0].tolist() == pytest.approx([0.3, 0.3, 0.3, 0.7])


def test_height_shade_scales_the_lit_colour_only():
    mat, light = Material(alpha=0.5), Light()
    black = (0.0, 0.0, 0.0, 1.0)
    full = shade([[0, 0, 1]], [[0, 0, 1]], mat, light, black)
    half = shade([[0, 0, 1]], [[0, 0, 1]], mat, light, black, height_shade=0.5)
    assert half[0, :3] == pytest.approx(full[0, :3] * 0.5)
    assert half[0, 3] == full[0, 3]
