"""Ray picking: the nearest polygon within 5000 m, triangles and quads, both faces."""

from __future__ import annotations

import numpy as np

from dynfx.explosions.pick import MAX_RANGE, ray_hit

WALL = np.array([[[-1, 10, -1], [1, 10, -1], [1, 10, 1], [-1, 10, 1]]], float)  # a quad at y=10


def test_hits_a_quad_in_front_at_the_right_point() -> None:
    hit = ray_hit(WALL, np.zeros(3), np.array([0.1, 1.0, 0.05]))
    assert hit is not None and hit.polygon == 0
    assert np.allclose(hit.point, [1.0, 10.0, 0.5])
    assert np.isclose(hit.distance, np.linalg.norm([1.0, 10.0, 0.5]))


def test_nearest_of_several_and_back_faces_count() -> None:
    near = WALL[:, ::-1] + [0, -4, 0]  # reversed winding: its back faces the eye
    tris = np.concatenate([WALL[:, :3], near[:, :3], WALL[:, [0, 2, 3]], near[:, [0, 2, 3]]])
    hit = ray_hit(tris, np.zeros(3), np.array([0.0, 1.0, 0.0]))
    assert hit is not None and np.isclose(hit.distance, 6.0)


def test_misses_behind_beside_and_beyond_5000_m() -> None:
    assert ray_hit(WALL, np.zeros(3), np.array([0.0, -1.0, 0.0])) is None
    assert ray_hit(WALL, np.zeros(3), np.array([1.0, 1.0, 0.0])) is None
    far = WALL + [0, MAX_RANGE, 0]
    assert ray_hit(far, np.zeros(3), np.array([0.0, 1.0, 0.0])) is None
    assert ray_hit(far, np.zeros(3), np.array([0.0, 1.0, 0.0]), max_range=6000) is not None
    assert ray_hit(np.zeros((0, 3, 3)), np.zeros(3), np.array([0.0, 1.0, 0.0])) is None
