"""``dynfx.winds.gridded`` on small synthetic grids: exact at grid points, linear between them,
end values held outside, per-time level heights, staggered components, cells and refusals."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from dynfx.winds.convergence import Convergence
from dynfx.winds.field import WindField, World
from dynfx.winds.gridded import ComponentGrid, GriddedField

X = np.array([0.0, 1000.0, 3000.0])  # uneven spacing on purpose
Y = np.array([0.0, 2000.0])
Z = np.array([[0.0, 500.0]])  # one time, two levels
T = np.array([0.0])


def pts(*p: tuple[float, float, float]) -> np.ndarray:
    return np.array(p, dtype=np.float64)


def grid_of(
    f: Callable[..., Any],
    x: np.ndarray = X,
    y: np.ndarray = Y,
    z: np.ndarray = Z,
    t: np.ndarray = T,
) -> ComponentGrid:
    """A component whose value at each grid point is ``f(t, z, y, x)``."""
    tt, zz, yy, xx = np.meshgrid(np.arange(len(t)), np.arange(z.shape[1]), y, x, indexing="ij")
    zval = z[tt, zz]
    values = f(t[tt], zval, yy, xx).astype(np.float64)
    return ComponentGrid(values, t, z, y, x)


def bilinear(t: float, z: float, y: float, x: float) -> float:
    # reproduced exactly by multilinear interpolation (no x^2 terms)
    return 1.0 + 0.002 * x - 0.001 * y + 1e-6 * x * y + 0.01 * z + 2e-6 * x * z


def test_values_at_grid_points_are_exact() -> None:
    g = grid_of(bilinear)
    for k, z in enumerate(Z[0]):
        for j, y in enumerate(Y):
            for i, x in enumerate(X):
                assert g.sample(pts((x, y, z)), 0.0)[0] == pytest.approx(g.values[0, k, j, i])


def test_interpolation_is_linear_along_each_axis_between_points() -> None:
    g = grid_of(bilinear)
    q = pts((500.0, 700.0, 125.0), (2500.0, 1999.0, 400.0), (1000.0, 1000.0, 250.0))
    expected = [bilinear(0.0, z, y, x) for x, y, z in q]
    np.testing.assert_allclose(g.sample(q, 0.0), expected, rtol=1e-12)


def test_outside_the_grid_the_end_value_holds() -> None:
    g = grid_of(bilinear)
    corner = g.sample(pts((3000.0, 2000.0, 500.0)), 0.0)[0]
    beyond = g.sample(pts((9000.0, 5000.0, 4000.0)), 0.0)[0]
    assert beyond == pytest.approx(corner)
    below = g.sample(pts((-50.0, -10.0, -30.0)), 0.0)[0]
    assert below == pytest.approx(bilinear(0.0, 0.0, 0.0, 0.0))
    # only the axis that is outside is clamped: along x the field is still linear
    edge_y = g.sample(pts((500.0, -100.0, 0.0)), 0.0)[0]
    assert edge_y == pytest.approx(bilinear(0.0, 0.0, 0.0, 500.0))


def test_time_is_linear_between_records_and_held_outside() -> None:
    t = np.array([0.0, 100.0])
    z = np.array([[0.0, 500.0], [0.0, 500.0]])
    g = grid_of(lambda t, z, y, x: 2.0 + 0.1 * t + 0 * x, z=z, t=t)
    p = pts((1500.0, 1000.0, 200.0))
    assert g.sample(p, 0.0)[0] == pytest.approx(2.0)
    assert g.sample(p, 25.0)[0] == pytest.approx(4.5)
    assert g.sample(p, 100.0)[0] == pytest.approx(12.0)
    assert g.sample(p, -50.0)[0] == pytest.approx(2.0)
    assert g.sample(p, 1e6)[0] == pytest.approx(12.0)


def test_level_heights_may_change_with_time() -> None:
    # the same values on levels that rise from 0/500 m to 0/1000 m: at 500 m the wind is the top
    # level's at t=0 and halfway between the levels' at t=100
    t = np.array([0.0, 100.0])
    z = np.array([[0.0, 500.0], [0.0, 1000.0]])
    values = np.zeros((2, 2, 2, 3))
    values[:, 1] = 10.0  # 0 m/s at the ground, 10 m/s on the upper level
    g = ComponentGrid(values, t, z, Y, X)
    p = pts((1000.0, 1000.0, 500.0))
    assert g.sample(p, 0.0)[0] == pytest.approx(10.0)
    assert g.sample(p, 100.0)[0] == pytest.approx(5.0)
    assert g.sample(p, 50.0)[0] == pytest.approx(7.5)


def test_single_point_axes_are_constant_along_them() -> None:
    g = ComponentGrid(np.full((1, 1, 1, 1), 3.5), np.array([0.0]), np.array([[0.0]]),
                      np.array([10.0]), np.array([20.0]))  # fmt: skip
    np.testing.assert_array_equal(
        g.sample(pts((0.0, 0.0, 0.0), (1e5, -1e5, 3000.0)), 42.0), [3.5, 3.5]
    )


def test_covers_the_world_only_when_the_grid_contains_it() -> None:
    world = World(x_max=3000.0, y_max=2000.0)
    assert grid_of(bilinear).covers(world)
    assert not grid_of(bilinear).covers(World(x_max=3001.0, y_max=2000.0))
    assert not grid_of(bilinear, x=X + 1.0).covers(world)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"x": np.array([0.0, 1.0])}, "do not fit"),
        ({"z": np.array([0.0, 500.0])}, "do not fit"),
        ({"x": np.array([0.0, 3000.0, 1000.0])}, "axis x must increase"),
        ({"y": np.array([5.0, 5.0])}, "axis y must increase"),
        ({"z": np.array([[500.0, 0.0]])}, "level heights must increase"),
        ({"values": np.full((1, 2, 2, 3), np.nan)}, "finite"),
    ],
)
def test_bad_grids_are_refused(kwargs: dict[str, np.ndarray], message: str) -> None:
    args = {"values": np.zeros((1, 2, 2, 3)), "t": T, "z": Z, "y": Y, "x": X, **kwargs}
    with pytest.raises(ValueError, match=message):
        ComponentGrid(**args)


def test_time_axis_must_increase() -> None:
    with pytest.raises(ValueError, match="axis t must increase"):
        ComponentGrid(np.zeros((2, 1, 2, 3)), np.array([10.0, 0.0]), np.zeros((2, 1)), Y, X)


# --- the field ------------------------------------------------------------------------------


def field(u: ComponentGrid, v: ComponentGrid, w: ComponentGrid | None = None) -> GriddedField:
    return GriddedField(u, v, w, cell_x=X, cell_y=Y, convergence=Convergence(100.0, 500.0))


def const(value: float) -> ComponentGrid:
    return grid_of(lambda t, z, y, x: value + 0 * x)


def test_it_is_a_wind_field() -> None:
    assert isinstance(field(const(1.0), const(2.0)), WindField)


def test_staggered_components_keep_their_own_axes() -> None:
    # WRF's C grid: u on x-staggered points, v on y-staggered points; each is exact on its own
    xs = np.array([-500.0, 500.0, 2000.0, 3500.0])
    ys = np.array([-1000.0, 1000.0, 3000.0])
    u = grid_of(lambda t, z, y, x: 0.001 * x, x=xs)
    v = grid_of(lambda t, z, y, x: -0.002 * y, y=ys)
    f = field(u, v)
    uv = f.horizontal_at(pts((500.0, 0.0, 0.0), (2000.0, 1000.0, 0.0)), 0.0)
    np.testing.assert_allclose(uv, [[0.5, 0.0], [2.0, -2.0]], atol=1e-12)


def test_the_files_vertical_wind_is_used_when_there_is_one() -> None:
    f = field(const(3.0), const(-4.0), const(0.25))
    np.testing.assert_allclose(
        f.wind_at(pts((1500.0, 1000.0, 300.0), (10.0, 10.0, 10.0)), 0.0),
        [[3.0, -4.0, 0.25], [3.0, -4.0, 0.25]],
    )


def test_without_vertical_wind_convergence_makes_air_rise() -> None:
    # u = -k x converges: D = -k, so w = k * min(z, depth)
    k = 0.001
    f = field(grid_of(lambda t, z, y, x: -k * x), const(0.0))
    w = f.wind_at(
        pts((1500.0, 1000.0, 0.0), (1500.0, 1000.0, 200.0), (1500.0, 1000.0, 2000.0)), 0.0
    )
    np.testing.assert_allclose(w[:, 2], [0.0, k * 200.0, k * 500.0], rtol=1e-9)
    still = field(const(5.0), const(5.0)).wind_at(pts((1500.0, 1000.0, 300.0)), 0.0)
    assert still[0, 2] == pytest.approx(0.0, abs=1e-12)


def test_cells_are_the_mass_grid_cells_and_minus_one_outside() -> None:
    f = field(const(0.0), const(0.0))
    cells = f.cell_at(
        pts(
            (10.0, 10.0, 0.0),  # first cell
            (1500.0, 10.0, 0.0),  # second column
            (3000.0, 2000.0, 0.0),  # the last edge belongs to the last cell
            (1000.0, 0.0, 0.0),  # on an inner edge: the upper cell
            (-1.0, 10.0, 0.0),
            (10.0, 2000.5, 0.0),
        )
    )
    assert cells.dtype == np.int32
    assert cells.tolist() == [0, 1, 1, 1, -1, -1]


def test_the_field_covers_the_world_when_both_components_do() -> None:
    world = World(x_max=3000.0, y_max=2000.0)
    assert field(const(0.0), const(0.0)).covers(world)
    narrow = grid_of(bilinear, x=np.array([0.0, 1000.0, 2000.0]))
    assert not field(const(0.0), narrow).covers(world)
    assert not field(narrow, const(0.0)).covers(world)
