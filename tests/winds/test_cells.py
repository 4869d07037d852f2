"""The thesis's ten cells (Figure 11, spec winds.md) and the convergence lift they produce."""

from __future__ import annotations

import numpy as np
import pytest

from dynfx.winds.cells import THESIS_HEADING, THESIS_SPEED, CellField, wind_components
from dynfx.winds.convergence import Convergence, divergence


def centre(field: CellField, cell: int, z: float = 1500.0) -> np.ndarray:
    x0, x1, y0, y1 = field.cell_bounds(cell)
    return np.array([[(x0 + x1) / 2, (y0 + y1) / 2, z]])


def test_cell_numbering_follows_x_then_y() -> None:
    f = CellField()
    pts = np.array(
        [[100, 100, 0], [2100, 100, 0], [9999, 4999, 0], [100, 5001, 0], [9999, 9999, 0]], float
    )
    assert f.cell_at(pts).tolist() == [0, 1, 4, 5, 9]
    assert f.cell_bounds(7) == (4000.0, 6000.0, 5000.0, 10000.0)


def test_points_outside_the_world_have_no_cell() -> None:
    f = CellField()
    pts = np.array([[-1, 100, 0], [100, 10_001, 0], [10_000.5, 5, 0]], float)
    assert f.cell_at(pts).tolist() == [-1, -1, -1]


@pytest.mark.parametrize("cell", range(10))
def test_cell_centre_wind_is_the_tables_speed_and_heading(cell: int) -> None:
    f = CellField()
    w = f.wind_at(centre(f, cell), 0.0)[0]
    assert np.hypot(w[0], w[1]) == pytest.approx(THESIS_SPEED[cell])
    assert np.degrees(np.arctan2(w[1], w[0])) % 360 == pytest.approx(THESIS_HEADING[cell] % 360)
    assert w[2] == pytest.approx(0.0, abs=1e-12)  # far from every boundary: no convergence


def test_velocity_components_fix_the_thesis_typos() -> None:
    # vx = v cos(pitch) cos(heading), vy = v cos(pitch) sin(heading), vz = v sin(pitch)
    w = wind_components(np.array([10.0]), np.array([30.0]), np.array([90.0 - 60.0]))[0]
    c = np.cos(np.radians(30.0))
    assert w == pytest.approx([10 * c * c, 10 * c * 0.5, 10 * 0.5])


def test_opposing_boundaries_converge_and_lift() -> None:
    f = CellField()
    at_23 = np.array([[6000.0, 2500.0, 1000.0]])
    at_67 = np.array([[4000.0, 7500.0, 1000.0]])
    at_01 = np.array([[2000.0, 2500.0, 1000.0]])  # 5 -> 25 m/s along X: divergence, sinking
    d23 = divergence(f.horizontal_at, at_23, 0.0, f.convergence.length)[0]
    assert d23 == pytest.approx(-2 * 5 * np.cos(np.radians(20)) / 1000.0)
    assert f.wind_at(at_23, 0.0)[0, 2] == pytest.approx(-d23 * f.convergence.depth)
    assert f.wind_at(at_67, 0.0)[0, 2] > 5.0
    assert f.wind_at(at_01, 0.0)[0, 2] < 0.0


def test_lift_grows_through_the_convergent_layer_and_vanishes_at_the_ground() -> None:
    f = CellField(convergence=Convergence(length=1000.0, depth=500.0))
    zs = np.array([0.0, 100.0, 250.0, 500.0, 2000.0])
    pts = np.column_stack([np.full(5, 6000.0), np.full(5, 2500.0), zs])
    w = f.wind_at(pts, 0.0)[:, 2]
    assert w[0] == 0.0
    assert np.all(np.diff(w[:4]) > 0)
    assert w[3] == pytest.approx(w[4])


def test_fast_wind_equals_the_general_convergence_formula() -> None:
    from dynfx.winds.convergence import vertical_motion

    f = CellField()
    rng = np.random.default_rng(0)
    pts = np.column_stack(
        [
            rng.uniform(-500, 10_500, 5000),
            rng.uniform(-500, 10_500, 5000),
            rng.uniform(0, 4000, 5000),
        ]
    )
    # points exactly on and half a footprint from boundaries too
    edges = np.array(
        [[6000.0, 2500, 800], [5500, 2500, 800], [6500, 2500, 800], [4000, 5000, 300], [0, 0, 0]]
    )
    pts = np.vstack([pts, edges])
    w = f.wind_at(pts, 0.0)
    assert w[:, :2] == pytest.approx(f.horizontal_at(pts, 0.0), abs=1e-12)
    assert w[:, 2] == pytest.approx(
        vertical_motion(f.horizontal_at, pts, 0.0, f.convergence), abs=1e-12
    )
