"""The grid views' map of the ground: hillshade, contour interval, and the image's layout."""

from __future__ import annotations

import math

import numpy as np
import pytest

from dynfx.terrain.heightfield import HeightField
from dynfx.viewer.hillshade import INTERVALS, contour_interval, hillshade, relief_image


def test_flat_ground_is_shaded_by_the_lights_altitude_alone() -> None:
    np.testing.assert_allclose(hillshade(np.zeros((5, 6)), 80.0), math.sin(math.radians(45.0)))
    np.testing.assert_allclose(hillshade(np.zeros((3, 3)), 80.0, altitude=30.0), 0.5)


def test_slopes_facing_the_north_west_light_are_brighter_than_those_facing_away() -> None:
    x = np.arange(20) * 50.0
    X, Y = np.meshgrid(x, x)  # rows run north
    side = hillshade(0.5 * (X + Y), 50.0)  # rises to the north-east: lit side-on
    nw = hillshade(0.5 * (X - Y), 50.0)  # rises to the south-east: faces the north-west
    se = hillshade(0.5 * (Y - X), 50.0)  # rises to the north-west: faces the south-east
    flat = math.sin(math.radians(45.0))
    assert nw.mean() > flat > se.mean()
    np.testing.assert_allclose(side, flat / math.sqrt(1.5))  # only the normal's z lit
    gentle = hillshade(0.1 * (X - Y), 50.0)
    assert flat < gentle.mean() < hillshade(0.1 * (X - Y), 50.0, exaggeration=2.0).mean()


@pytest.mark.parametrize("relief", [12.0, 40.0, 362.0, 1000.0, 4000.0])
def test_the_contour_interval_gives_a_readable_number_of_lines(relief: float) -> None:
    step = contour_interval(np.array([0.0, relief]))
    assert step in INTERVALS
    assert 6 <= relief / step <= 30


def test_the_relief_image_runs_south_to_north_with_the_sea_blue_and_contours_darker() -> None:
    x = np.arange(41) * 80.0
    X, Y = np.meshgrid(x, x)
    z = (Y - 800.0) * 0.1  # below sea level in the south, rising 10 % to the north
    g = HeightField(z.astype(np.float32), 0.0, 0.0, 80.0)
    img, step = relief_image(g, max_pixels=400)
    assert img.dtype == np.uint8 and img.shape == (321, 321, 3)  # 8 pixels a cell at most
    south, north = img[5, 160].astype(int), img[315, 160].astype(int)
    assert south[2] > south[0] + 30  # the sea
    assert north[1] > north[2]  # land: green over blue
    assert step == 20.0
    column = img[:, 160].astype(int).sum(axis=1)
    land = column[100:]
    lines = land < np.median(land) - 20
    assert 5 <= lines.sum() <= 60  # about one dark pixel per 20 m of the 300 m of land
