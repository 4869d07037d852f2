from __future__ import annotations

import numpy as np
import pymap3d
import pytest

from dynfx.dis.geodesy import LocalFrame


def test_origin_is_nps_and_maps_to_its_ecef() -> None:
    f = LocalFrame()
    (x, y, z) = f.to_ecef([0.0, 0.0, 0.0])
    assert np.allclose((x, y, z), pymap3d.geodetic2ecef(36.5967, -121.8750, 0.0), atol=1e-6)
    assert 6.37e6 < np.linalg.norm((x, y, z)) < 6.39e6


def test_terrain_corners_round_trip_and_distances() -> None:
    f = LocalFrame()
    enu = np.array(
        [[0, 0, 0], [10_000, 0, 0], [0, 10_000, 0], [10_000, 10_000, 50], [5000, 5000, -20]], float
    )
    ecef = f.to_ecef(enu)
    assert ecef.shape == (5, 3)
    assert np.allclose(f.from_ecef(ecef), enu, atol=1e-6)
    # ENU is a tangent plane: straight-line distances are preserved exactly
    assert np.isclose(np.linalg.norm(ecef[1] - ecef[0]), 10_000, atol=1e-6)
    lat, lon, _ = pymap3d.ecef2geodetic(*ecef[2])
    assert lat > 36.5967 and np.isclose(lon, -121.875, atol=1e-6)  # north stays north


def test_vectors_rotate_only() -> None:
    f = LocalFrame(lat_deg=10.0, lon_deg=20.0)
    v = np.array([3.0, 4.0, 5.0])
    w = f.vector_to_ecef(v)
    assert np.isclose(np.linalg.norm(w), np.linalg.norm(v))
    assert np.allclose(f.vector_from_ecef(w), v)
    up = f.vector_to_ecef([0, 0, 1])
    lat, lon = np.radians(10.0), np.radians(20.0)
    assert np.allclose(up, [np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)])


def test_orientation_mapping() -> None:
    f = LocalFrame()
    hpr = np.array([[0.0, 0.0, 0.0], [np.pi / 2, 0.2, -0.3], [-2.0, -0.5, 1.0]])
    dis = f.orientation_to_dis(hpr)
    assert np.allclose(f.orientation_from_dis(dis), hpr)
    # a level entity heading north: its body x axis (nose) is the local north vector in ECEF
    from dynfx.dis.deadreckon import euler_to_matrix

    nose = euler_to_matrix(dis[0])[0]  # first row of world-to-body = body x in world axes
    assert np.allclose(nose, f.vector_to_ecef([0, 1, 0]))
    # heading east, nose 0.2 rad up: the nose points east and up
    nose = euler_to_matrix(f.orientation_to_dis([np.pi / 2, 0.2, 0.0]))[0]
    assert np.allclose(nose, f.vector_to_ecef([np.cos(0.2), 0, np.sin(0.2)]), atol=1e-12)
    # rolled right wing down: the body y axis (right wing) points east-ish and down
    wing = euler_to_matrix(f.orientation_to_dis([0.0, 0.0, 0.3]))[1]
    assert np.allclose(wing, f.vector_to_ecef([np.cos(0.3), 0, -np.sin(0.3)]), atol=1e-12)


def test_bad_origin_is_local_misuse() -> None:
    with pytest.raises(ValueError):
        LocalFrame(lat_deg=91.0)
