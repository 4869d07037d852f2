"""Write the small wind fixtures the winds tests read (run: .venv/bin/python tests/data/winds/make_fixtures.py).

- ``small.grib2``: u and v on a 0.05-degree latitude/longitude grid (9 x 11 points), pressure levels
  1000/850/700/500 hPa, two analysis times six hours apart; written with eccodes from its
  ``regular_ll_pl_grib2`` sample, IEEE packing so values are stored exactly.
- ``small.nc``: ``ua``/``va`` (standard names eastward_wind/northward_wind) on an x/y grid in metres
  (2 km spacing, 13 x 11 points), height levels 0/500/1500/3000/6000 m, three times 30 minutes apart.
- ``nowind.nc``: the same grid with only air temperature (no wind components).

Values are simple functions of the grid indices (see ``u_value``/``v_value``) so tests can say
what the field must be at any grid point.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent

GRIB_LATS = 36.40 + 0.05 * np.arange(9)  # south to north
GRIB_LONS = -122.30 + 0.05 * np.arange(11)
GRIB_LEVELS = (1000, 850, 700, 500)
GRIB_HOURS = (0, 6)

NC_X = -12_000.0 + 2000.0 * np.arange(13)
NC_Y = -10_000.0 + 2000.0 * np.arange(11)
NC_Z = (0.0, 500.0, 1500.0, 3000.0, 6000.0)
NC_T = (0.0, 1800.0, 3600.0)


def u_value(t: int, k: int, j: int, i: int) -> float:
    return 5.0 + 0.5 * i + 0.25 * j + 1.5 * k + 2.0 * t


def v_value(t: int, k: int, j: int, i: int) -> float:
    return -3.0 + 0.2 * i - 0.4 * j + 0.75 * k - 1.0 * t


def grid(fn, nt: int, nz: int, ny: int, nx: int) -> np.ndarray:  # type: ignore[no-untyped-def]
    t, k, j, i = np.meshgrid(
        np.arange(nt), np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij"
    )
    return np.vectorize(fn)(t, k, j, i).astype(np.float64)


def write_grib(path: Path, forecast: bool = False) -> None:
    """Two analyses 6 h apart; with ``forecast``, one forecast at steps 0 and 6 h instead."""
    import eccodes as ec

    ny, nx = GRIB_LATS.size, GRIB_LONS.size
    with path.open("wb") as f:
        for ti, hour in enumerate(GRIB_HOURS):
            for k, level in enumerate(GRIB_LEVELS):
                for short, fn in (("u", u_value), ("v", v_value)):
                    h = ec.codes_grib_new_from_samples("regular_ll_pl_grib2")
                    try:
                        ec.codes_set(h, "centre", "ecmf")
                        ec.codes_set(h, "dataDate", 20260101)
                        ec.codes_set(h, "dataTime", 0 if forecast else hour * 100)
                        ec.codes_set(h, "stepRange", str(hour) if forecast else "0")
                        ec.codes_set(h, "typeOfLevel", "isobaricInhPa")
                        ec.codes_set(h, "level", level)
                        ec.codes_set(h, "shortName", short)
                        ec.codes_set(h, "Ni", nx)
                        ec.codes_set(h, "Nj", ny)
                        ec.codes_set(h, "jScansPositively", 1)
                        ec.codes_set(h, "latitudeOfFirstGridPointInDegrees", float(GRIB_LATS[0]))
                        ec.codes_set(h, "latitudeOfLastGridPointInDegrees", float(GRIB_LATS[-1]))
                        ec.codes_set(
                            h, "longitudeOfFirstGridPointInDegrees", float(GRIB_LONS[0]) % 360.0
                        )
                        ec.codes_set(
                            h, "longitudeOfLastGridPointInDegrees", float(GRIB_LONS[-1]) % 360.0
                        )
                        ec.codes_set(h, "iDirectionIncrementInDegrees", 0.05)
                        ec.codes_set(h, "jDirectionIncrementInDegrees", 0.05)
                        ec.codes_set(h, "packingType", "grid_ieee")
                        vals = np.array([[fn(ti, k, j, i) for i in range(nx)] for j in range(ny)])
                        ec.codes_set_values(h, vals.ravel())
                        ec.codes_write(h, f)
                    finally:
                        ec.codes_release(h)


def write_netcdf(path: Path, with_wind: bool = True) -> None:
    import xarray as xr

    shape = (len(NC_T), len(NC_Z), NC_Y.size, NC_X.size)
    coords = {
        "time": ("time", np.array(NC_T), {"units": "s", "long_name": "seconds"}),
        "height": ("height", np.array(NC_Z), {"units": "m", "positive": "up"}),
        "y": ("y", NC_Y, {"units": "m"}),
        "x": ("x", NC_X, {"units": "m"}),
    }
    dims = ("time", "height", "y", "x")
    data: dict[str, tuple[tuple[str, ...], np.ndarray, dict[str, str]]] = {
        "ta": (dims, np.full(shape, 288.0), {"standard_name": "air_temperature", "units": "K"})
    }
    if with_wind:
        data["ua"] = (
            dims,
            grid(u_value, *shape),
            {"standard_name": "eastward_wind", "units": "m s-1"},
        )
        data["va"] = (
            dims,
            grid(v_value, *shape),
            {"standard_name": "northward_wind", "units": "m s-1"},
        )
    ds = xr.Dataset(data, coords=coords, attrs={"title": "dynfx wind test fixture"})
    ds.time.attrs.pop("units", None)
    ds.to_netcdf(path, engine="netcdf4")


def main() -> None:
    write_grib(HERE / "small.grib2")
    write_netcdf(HERE / "small.nc")
    write_netcdf(HERE / "nowind.nc", with_wind=False)
    for name in ("small.grib2", "small.nc", "nowind.nc"):
        print(name, (HERE / name).stat().st_size, "bytes")


if __name__ == "__main__":
    main()
