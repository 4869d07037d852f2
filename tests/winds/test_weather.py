"""Gridded wind from NetCDF and GRIB (fixtures we write, and the real WRF file), and bad input."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from dynfx.errors import UserError
from dynfx.winds.weather import EARTH_RADIUS, WorldMapping, load_wind, standard_height

FIXTURES = Path(__file__).resolve().parents[1] / "data" / "winds"
spec = importlib.util.spec_from_file_location("make_fixtures", FIXTURES / "make_fixtures.py")
assert spec and spec.loader
fx = importlib.util.module_from_spec(spec)
spec.loader.exec_module(fx)


def pt(x: float, y: float, z: float) -> np.ndarray:
    return np.array([[x, y, z]], dtype=np.float64)


# --- NetCDF on an x/y grid in metres, height levels -------------------------------------------


def nc_world(i: int, j: int) -> tuple[float, float]:
    # data centre (0, 0) sits on the world centre (5000, 5000), one data metre per world metre
    return float(fx.NC_X[i]) + 5000.0, float(fx.NC_Y[j]) + 5000.0


@pytest.mark.parametrize(
    ("t", "k", "j", "i"), [(0, 0, 0, 0), (1, 1, 5, 5), (2, 4, 10, 12), (1, 3, 7, 2)]
)
def test_netcdf_wind_at_a_grid_point_is_the_files_value(t: int, k: int, j: int, i: int) -> None:
    f = load_wind(FIXTURES / "small.nc")
    x, y = nc_world(i, j)
    w = f.wind_at(pt(x, y, fx.NC_Z[k]), fx.NC_T[t])[0]
    assert w[0] == fx.u_value(t, k, j, i)
    assert w[1] == fx.v_value(t, k, j, i)


def test_netcdf_interpolates_linearly_between_grid_points() -> None:
    f = load_wind(FIXTURES / "small.nc")
    rng = np.random.default_rng(5)
    fi = rng.uniform(0, 12, 200)
    fj = rng.uniform(0, 10, 200)
    fk = rng.uniform(1, 2, 200)  # between the 500 m and 1500 m levels
    ft = rng.uniform(0, 2, 200)
    x = np.interp(fi, np.arange(13), fx.NC_X) + 5000.0
    y = np.interp(fj, np.arange(11), fx.NC_Y) + 5000.0
    z = 500.0 + (fk - 1.0) * 1000.0
    got = np.array([f.wind_at(pt(x[n], y[n], z[n]), ft[n] * 1800.0)[0] for n in range(200)])
    # the fixture's values are linear in the indices, so linear interpolation is exact
    assert got[:, 0] == pytest.approx(fx.u_value(ft, fk, fj, fi), abs=1e-9)
    assert got[:, 1] == pytest.approx(fx.v_value(ft, fk, fj, fi), abs=1e-9)


def test_midpoints_are_the_mean_of_their_neighbours() -> None:
    f = load_wind(FIXTURES / "small.nc")
    x0, y0 = nc_world(3, 4)
    x1, _ = nc_world(4, 4)
    mid = f.wind_at(pt((x0 + x1) / 2, y0, 1000.0), 900.0)[0, 0]
    corners = [fx.u_value(t, k, 4, i) for t in (0, 1) for k in (1, 2) for i in (3, 4)]
    assert mid == pytest.approx(np.mean(corners))


def test_outside_the_data_the_edge_values_hold() -> None:
    f = load_wind(FIXTURES / "small.nc")
    x, y = nc_world(6, 5)
    assert f.wind_at(pt(x, y, 9000.0), 99_999.0)[0, 0] == fx.u_value(2, 4, 5, 6)
    assert f.wind_at(pt(x, y, 0.0), -5.0)[0, 0] == fx.u_value(0, 0, 5, 6)


def test_netcdf_without_vertical_wind_gets_it_from_convergence() -> None:
    f = load_wind(FIXTURES / "small.nc")
    assert f.w is None
    # du/dx = 0.5 per 2000 m, dv/dy = -0.4 per 2000 m: divergence +5e-5 1/s, so gentle sinking
    d = 0.5 / 2000.0 - 0.4 / 2000.0
    for z in (100.0, 300.0, 2000.0):
        w = f.wind_at(pt(5000.0, 5000.0, z), 0.0)[0, 2]
        assert w == pytest.approx(-d * min(z, f.convergence.depth))


def test_cells_of_a_gridded_field_are_its_grid_cells() -> None:
    f = load_wind(FIXTURES / "small.nc")
    x, y = nc_world(6, 5)
    cells = f.cell_at(
        np.array([[x + 1.0, y + 1.0, 0.0], [x - 1.0, y - 1.0, 0.0], [-1e6, 0.0, 0.0]])
    )
    assert cells.tolist() == [5 * 12 + 6, 4 * 12 + 5, -1]


# --- GRIB on a latitude/longitude grid, pressure levels ----------------------------------------


def grib_world(i: int, j: int) -> tuple[float, float]:
    lat0 = 0.5 * (fx.GRIB_LATS[0] + fx.GRIB_LATS[-1])
    lon0 = 0.5 * (fx.GRIB_LONS[0] + fx.GRIB_LONS[-1])
    x = EARTH_RADIUS * np.cos(np.radians(lat0)) * np.radians(fx.GRIB_LONS[i] - lon0)
    y = EARTH_RADIUS * np.radians(fx.GRIB_LATS[j] - lat0)
    return float(x) + 5000.0, float(y) + 5000.0


@pytest.mark.parametrize(
    ("t", "k", "j", "i"), [(0, 0, 0, 0), (1, 2, 4, 5), (0, 3, 8, 10), (1, 1, 3, 7)]
)
def test_grib_wind_at_a_grid_point_is_the_files_value(t: int, k: int, j: int, i: int) -> None:
    f = load_wind(FIXTURES / "small.grib2")
    x, y = grib_world(i, j)
    z = float(standard_height(np.array([fx.GRIB_LEVELS[k]], float))[0])
    w = f.wind_at(pt(x, y, z), fx.GRIB_HOURS[t] * 3600.0)[0]
    # the file stores IEEE float32: the field returns the stored value (to rounding of the position)
    assert w[0] == pytest.approx(float(np.float32(fx.u_value(t, k, j, i))), abs=1e-9)
    assert w[1] == pytest.approx(float(np.float32(fx.v_value(t, k, j, i))), abs=1e-9)


def test_grib_interpolates_in_time_and_space() -> None:
    f = load_wind(FIXTURES / "small.grib2")
    (xa, ya), (xb, _) = grib_world(4, 4), grib_world(5, 4)
    z = float(standard_height(np.array([850.0]))[0])
    got = f.wind_at(pt(0.25 * xa + 0.75 * xb, ya, z), 3 * 3600.0)[0, 0]
    assert got == pytest.approx(fx.u_value(0.5, 1, 4, 4.75), abs=1e-6)


def test_grib_pressure_levels_become_standard_atmosphere_heights() -> None:
    f = load_wind(FIXTURES / "small.grib2")
    assert f.u.z[0] == pytest.approx(standard_height(np.array(fx.GRIB_LEVELS, float)))
    assert standard_height(np.array([1013.25, 500.0])) == pytest.approx([0.0, 5574.0], abs=2.0)


# --- the real WRF file ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def wrf(shared_data: Path) -> Path:
    path = shared_data / "winds" / "wrf_ci_test_file.nc"
    if not path.exists():
        pytest.skip(f"{path} not found")
    return path


def test_wrf_staggered_components_equal_the_files_values_at_their_own_points(wrf: Path) -> None:
    import xarray as xr

    scale = 40.0  # shrink the 480 km domain onto the world so that many grid points fall inside
    f = load_wind(wrf, mapping=WorldMapping(scale=scale))
    with xr.open_dataset(wrf) as ds:
        dx = float(ds.attrs["DX"])
        U, V, W = ds["U"].values, ds["V"].values, ds["W"].values
    ox = 0.5 * 47 * dx - scale * 5000.0  # world centre on the centre of the 48-point mass grid
    rng = np.random.default_rng(2)
    for _ in range(25):
        t, k = int(rng.integers(4)), int(rng.integers(14))
        i, j = int(rng.integers(49)), int(rng.integers(48))
        # U sits half a grid length west of its mass point (the C grid)
        assert f.u.x[i] == pytest.approx(((i - 0.5) * dx - ox) / scale)
        assert f.u.y[j] == pytest.approx((j * dx - ox) / scale)
        assert f.u.sample(pt(f.u.x[i], f.u.y[j], f.u.z[t, k]), f.u.t[t])[0] == pytest.approx(
            float(U[t, k, j, i]), abs=1e-5
        )
        assert f.v.sample(pt(f.v.x[j], f.v.y[i], f.v.z[t, k]), f.v.t[t])[0] == pytest.approx(
            float(V[t, k, i, j]), abs=1e-5
        )
        assert f.w is not None
        kw = int(rng.integers(15))
        assert f.w.sample(pt(f.w.x[j], f.w.y[j], f.w.z[t, kw]), f.w.t[t])[0] == pytest.approx(
            float(W[t, kw, j, j]), abs=1e-6
        )
    assert f.u.t.tolist() == [0.0, 10800.0, 21600.0, 32400.0]  # 3-hourly records


def test_wrf_interpolates_between_staggered_points_and_times(wrf: Path) -> None:
    import xarray as xr

    f = load_wind(wrf, mapping=WorldMapping(scale=40.0))
    with xr.open_dataset(wrf) as ds:
        U = ds["U"].values
    i, j, k = 20, 22, 3
    xm = 0.5 * (f.u.x[i] + f.u.x[i + 1])
    z = f.u.z[0, k]
    # at t between records the level heights move too: use a time where they are the record's
    got = f.u.sample(pt(xm, f.u.y[j], z), 0.0)[0]
    assert got == pytest.approx(0.5 * (U[0, k, j, i] + U[0, k, j, i + 1]), abs=1e-5)
    mid_t = f.u.sample(pt(f.u.x[i], f.u.y[j], 20_000.0), 5400.0)[
        0
    ]  # above the top: top level holds
    assert mid_t == pytest.approx(0.5 * (U[0, 13, j, i] + U[1, 13, j, i]), abs=1e-5)


def test_wrf_heights_come_from_geopotential(wrf: Path) -> None:
    f = load_wind(wrf)
    assert f.w is not None
    z = f.w.z[0]
    assert z[0] == pytest.approx(0.0, abs=1.0)  # the lowest w level is the ground
    assert 5000.0 < z[-1] < 7000.0  # this file keeps the lowest 15 w levels (about 6 km)
    assert np.all(np.diff(f.u.z, axis=1) > 0)


def test_wrf_winds_move_clouds(wrf: Path) -> None:
    from dynfx.winds.population import MotionParams, initial_state, run

    f = load_wind(wrf)
    p = MotionParams(field=f)
    s = run(p, initial_state(p, 50), 1.0, 60)
    assert s.count == 50
    sp = np.hypot(s.velocity[:, 0], s.velocity[:, 1])
    assert np.all((sp > 1.0) & (sp < 80.0))  # Katrina's outer winds, not zero, not absurd


# --- bad input -------------------------------------------------------------------------------


def test_missing_file(tmp_path: Path) -> None:
    with pytest.raises(UserError, match="does not exist"):
        load_wind(tmp_path / "nope.nc")


def test_not_netcdf_or_grib(tmp_path: Path) -> None:
    bad = tmp_path / "winds.nc"
    bad.write_text("time,u,v\n0,1,2\n")
    with pytest.raises(UserError, match="is not NetCDF or GRIB"):
        load_wind(bad)


def test_truncated_netcdf(tmp_path: Path) -> None:
    bad = tmp_path / "cut.nc"
    bad.write_bytes((FIXTURES / "small.nc").read_bytes()[:600])
    with pytest.raises(UserError, match="could not be read"):
        load_wind(bad)


def test_file_without_wind_components() -> None:
    with pytest.raises(UserError, match=r"has no wind components .*found: ta"):
        load_wind(FIXTURES / "nowind.nc")


def test_data_that_does_not_cover_the_world() -> None:
    # 24 km of data shrunk 3 times is 8 km: less than the 10 km world
    with pytest.raises(UserError, match="does not cover the world"):
        load_wind(FIXTURES / "small.nc", mapping=WorldMapping(scale=3.0))
    with pytest.raises(UserError, match="does not cover the world"):
        load_wind(FIXTURES / "small.grib2", mapping=WorldMapping(origin=(1e6, 0.0)))


def test_reading_grib_leaves_no_index_file_beside_the_data(tmp_path: Path) -> None:
    copy = tmp_path / "w.grib2"
    copy.write_bytes((FIXTURES / "small.grib2").read_bytes())
    load_wind(copy)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["w.grib2"]


def test_fixtures_are_what_the_generator_writes(tmp_path: Path) -> None:
    import xarray as xr

    fx.write_netcdf(tmp_path / "small.nc")
    with xr.open_dataset(tmp_path / "small.nc") as a, xr.open_dataset(FIXTURES / "small.nc") as b:
        assert np.array_equal(a["ua"].values, b["ua"].values) and np.array_equal(
            a["va"].values, b["va"].values
        )


def test_level_units_decide_pressure_or_height(tmp_path: Path) -> None:
    import xarray as xr

    x = np.array([-10_000.0, 0.0, 10_000.0])
    lev = np.array([0.0, 1000.0, 2000.0])
    u = np.broadcast_to(
        lev[:, None, None] / 100.0, (3, 3, 3)
    ).copy()  # u = height / 100 on metres levels
    for units, expect in (("m", 10.0), ("km", 0.01)):
        ds = xr.Dataset(
            {"u": (("level", "y", "x"), u), "v": (("level", "y", "x"), np.zeros((3, 3, 3)))},
            coords={
                "level": ("level", lev, {"units": units}),
                "y": ("y", x, {"units": "m"}),
                "x": ("x", x, {"units": "m"}),
            },
        )
        path = tmp_path / f"lev-{units}.nc"
        ds.to_netcdf(path)
        f = load_wind(path)
        # 'level' in metres (or km) is a height, not a pressure
        assert f.wind_at(pt(5000.0, 5000.0, 1000.0), 0.0)[0, 0] == pytest.approx(expect)
    ds = xr.Dataset(
        {"u": (("level", "y", "x"), u), "v": (("level", "y", "x"), u)},
        coords={"level": ("level", lev, {"units": "K"}), "y": ("y", x), "x": ("x", x)},
    )
    ds.to_netcdf(tmp_path / "theta.nc")
    with pytest.raises(UserError, match="level dimension 'level' has units 'k'"):
        load_wind(tmp_path / "theta.nc")


def test_wind_origin_places_the_world_on_the_data() -> None:
    # the world's (0, 0) at data (-12000, -10000): the fixture's first grid point
    f = load_wind(FIXTURES / "small.nc", mapping=WorldMapping(origin=(-12_000.0, -10_000.0)))
    assert f.wind_at(pt(0.0, 0.0, 0.0), 0.0)[0, 0] == fx.u_value(0, 0, 0, 0)
    assert f.wind_at(pt(2000.0, 4000.0, 0.0), 0.0)[0, 0] == fx.u_value(0, 0, 2, 1)


def test_grib_forecast_steps_are_the_time_axis(tmp_path: Path) -> None:
    path = tmp_path / "fc.grib2"
    fx.write_grib(path, forecast=True)
    f = load_wind(path)
    assert f.u.t.tolist() == [0.0, 6 * 3600.0]
    x, y = grib_world(3, 2)
    z = float(standard_height(np.array([700.0]))[0])
    assert f.wind_at(pt(x, y, z), 3 * 3600.0)[0, 0] == pytest.approx(
        fx.u_value(0.5, 2, 2, 3), abs=1e-6
    )
