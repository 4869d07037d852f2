"""Real gridded wind data from NetCDF and GRIB files, through xarray (imported lazily).

:func:`load_wind` reads u and v (and w, when the file has a vertical wind in m/s) into a
:class:`dynfx.winds.gridded.GriddedField` in the world's frame. Every problem a user can cause
(missing file, not NetCDF/GRIB, no wind components, data that does not cover the world) raises
:class:`dynfx.errors.UserError` with one line naming the file.

Mapping the data's region onto the world (stated, and printed in the field's description):

- Horizontal coordinates become metres on a plane. WRF files use their own map-projection grid,
  mass point ``(i, j)`` at ``(i * DX, j * DY)``, U at ``((i - 1/2) DX, j DY)``, V at
  ``(i DX, (j - 1/2) DY)``. Latitude/longitude grids use the local equirectangular (tangent-plane)
  projection about the grid's centre ``(lat0, lon0)``: ``x = R cos(lat0) (lon - lon0)``,
  ``y = R (lat - lat0)``, ``R = 6,371,000 m``. Grids given in ``m`` or ``km`` are used as they are.
- ``world = (data - origin) / scale``: by default the world's centre sits on the data's centre and
  one world metre is one data metre (``scale = 1``); ``scale > 1`` shrinks a larger region onto the
  world. Wind speeds are never scaled, and heights are not scaled (world Z = height above ground).
- Heights: WRF levels from geopotential, ``(PH + PHB) / g - HGT``, averaged over the domain per level
  and time (terrain-following levels treated as flat: the error is the level's height spread);
  pressure levels by the ICAO standard atmosphere ``z = 44330.8 (1 - (p / 1013.25) ** 0.190263)``;
  height levels as they are. Time: seconds since the file's first record.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from dynfx.errors import UserError
from dynfx.winds.convergence import Convergence
from dynfx.winds.field import FloatArray, World
from dynfx.winds.gridded import ComponentGrid, GriddedField

EARTH_RADIUS = 6_371_000.0
G = 9.81

U_NAMES = ("u", "ua", "uwnd", "UGRD", "u_wind", "U")
V_NAMES = ("v", "va", "vwnd", "VGRD", "v_wind", "V")
U_STANDARD = ("eastward_wind", "x_wind")
V_STANDARD = ("northward_wind", "y_wind")
W_NAMES = ("wz", "w", "wa", "W")
W_STANDARD = ("upward_air_velocity",)
TIME_DIMS = ("time", "Time", "valid_time", "t", "step")
PRESSURE_DIMS = ("isobaricInhPa", "pressure", "plev", "isobaric", "lev_p", "level", "lev")
HEIGHT_DIMS = ("heightAboveGround", "height", "z", "altitude", "alt", "height_above_ground")
LAT_DIMS = ("latitude", "lat", "XLAT")
LON_DIMS = ("longitude", "lon", "XLONG")


@dataclass(frozen=True, slots=True)
class WorldMapping:
    """``world = (data - origin) / scale`` in X and Y; ``origin=None`` centres the world on the data."""

    scale: float = 1.0
    origin: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not self.scale > 0.0:
            raise UserError(f"--wind-scale must be positive, got {self.scale}")


def sniff_format(path: Path) -> str:
    """``"netcdf"`` or ``"grib"`` from the file's first bytes, else UserError."""
    if not path.exists():
        raise UserError(f"wind file {path} does not exist")
    if not path.is_file():
        raise UserError(f"wind file {path} is not a file")
    with path.open("rb") as f:
        head = f.read(8)
    if head[:3] == b"CDF" or head == b"\x89HDF\r\n\x1a\n":
        return "netcdf"
    if head[:4] == b"GRIB":
        return "grib"
    raise UserError(f"wind file {path} is not NetCDF or GRIB (its first bytes are {head[:4]!r})")


def _open(path: Path, fmt: str) -> Any:
    try:
        import xarray as xr
    except ImportError:  # pragma: no cover - depends on the installation
        raise UserError("reading wind files needs xarray: pip install 'dynfx[weather]'") from None
    try:
        if fmt == "netcdf":
            return xr.open_dataset(path, engine="netcdf4", decode_timedelta=True)
        # indexpath="": never write a .idx file beside someone's (maybe read-only) data
        try:
            return xr.open_dataset(
                path, engine="cfgrib", backend_kwargs={"indexpath": ""}, decode_timedelta=True
            )
        except Exception:
            for level in ("isobaricInhPa", "heightAboveGround", "hybrid"):
                try:
                    return xr.open_dataset(
                        path,
                        engine="cfgrib",
                        decode_timedelta=True,
                        backend_kwargs={"indexpath": "", "filter_by_keys": {"typeOfLevel": level}},
                    )
                except Exception:
                    continue
            raise
    except UserError:
        raise
    except Exception as exc:
        raise UserError(
            f"wind file {path} could not be read as {fmt.upper()}: {type(exc).__name__}: {exc}".splitlines()[
                0
            ]
        ) from None


def _find(
    ds: Any,
    names: tuple[str, ...],
    standard: tuple[str, ...],
    units_ok: tuple[str, ...] | None = None,
) -> Any:
    for name in ds.data_vars:
        if ds[name].attrs.get("standard_name") in standard:
            return ds[name]
    for want in names:
        if want in ds.data_vars:
            var = ds[want]
            if units_ok is not None and var.attrs.get("units", "m s-1") not in units_ok:
                continue
            return var
    return None


def _seconds(values: np.ndarray) -> FloatArray:
    v = np.asarray(values)
    if np.issubdtype(v.dtype, np.datetime64) or np.issubdtype(v.dtype, np.timedelta64):
        secs = (v - v[0]).astype("timedelta64[ms]").astype(np.float64) / 1000.0
    else:
        f = v.astype(np.float64)
        secs = f - f[0]
    out: FloatArray = np.asarray(secs, dtype=np.float64)
    return out


def _time_axis(ds: Any, var: Any, path: Path) -> tuple[str | None, FloatArray]:
    for d in TIME_DIMS:
        if d in var.dims:
            if var.sizes[d] == 1:
                return d, np.zeros(1)
            if d == "Time" and "XTIME" in ds.coords:
                return d, _seconds(ds["XTIME"].values)
            if d in ds.coords:
                vals = ds[d].values
            elif d == "step" and "valid_time" in ds.coords:
                vals = ds["valid_time"].values
            else:
                raise UserError(
                    f"wind file {path}: time dimension {d!r} of {var.name} has no coordinate values"
                )
            t = _seconds(vals)
            if not np.all(np.diff(t) > 0):
                raise UserError(f"wind file {path}: times of {var.name} must increase")
            return d, t
    return None, np.zeros(1)


def standard_height(p_hpa: FloatArray) -> FloatArray:
    """Height in metres of pressure ``p_hpa`` in the ICAO standard atmosphere (troposphere)."""
    out: FloatArray = 44330.8 * (1.0 - (np.asarray(p_hpa, dtype=np.float64) / 1013.25) ** 0.190263)
    return out


PRESSURE_UNITS = {
    "hpa": 1.0,
    "mb": 1.0,
    "mbar": 1.0,
    "millibar": 1.0,
    "millibars": 1.0,
    "pa": 0.01,
    "pascal": 0.01,
    "pascals": 0.01,
}
HEIGHT_UNITS = {
    "m": 1.0,
    "meter": 1.0,
    "metre": 1.0,
    "meters": 1.0,
    "metres": 1.0,
    "km": 1000.0,
    "kilometre": 1000.0,
    "kilometer": 1000.0,
}


def _level_axis(ds: Any, var: Any, path: Path) -> tuple[str | None, FloatArray]:
    """The vertical dimension and its heights in metres. Units decide pressure or height; without
    units, the dimension's name does (``isobaricInhPa``, ``plev``, ``level`` ... are hPa)."""
    d = next((n for n in PRESSURE_DIMS + HEIGHT_DIMS if n in var.dims), None)
    if d is None:
        return None, np.zeros(1)
    if d not in ds.coords:
        raise UserError(f"wind file {path}: level dimension {d!r} has no values")
    values = np.asarray(ds[d].values, dtype=np.float64)
    units = str(ds[d].attrs.get("units", "")).strip().lower()
    if units in PRESSURE_UNITS or (not units and d in PRESSURE_DIMS):
        return d, standard_height(values * PRESSURE_UNITS.get(units, 1.0))
    if units in HEIGHT_UNITS or (not units and d in HEIGHT_DIMS):
        return d, values * HEIGHT_UNITS.get(units, 1.0)
    raise UserError(
        f"wind file {path}: level dimension {d!r} has units {units!r} (expected hPa, Pa, m or km)"
    )


def _horizontal_axes(ds: Any, var: Any, path: Path) -> tuple[str, str, FloatArray, FloatArray]:
    """(y dim, x dim, y metres, x metres) of a generic (non-WRF) variable."""
    lat = next((d for d in LAT_DIMS if d in var.dims), None)
    lon = next((d for d in LON_DIMS if d in var.dims), None)
    if lat is not None and lon is not None:
        la = np.asarray(ds[lat].values, dtype=np.float64)
        lo = np.asarray(ds[lon].values, dtype=np.float64)
        lat0, lon0 = 0.5 * (la.min() + la.max()), 0.5 * (lo.min() + lo.max())
        x = EARTH_RADIUS * np.cos(np.radians(lat0)) * np.radians(lo - lon0)
        y = EARTH_RADIUS * np.radians(la - lat0)
        return lat, lon, y, x
    if "y" in var.dims and "x" in var.dims and "x" in ds.coords and "y" in ds.coords:

        def metres(name: str) -> FloatArray:
            a = np.asarray(ds[name].values, dtype=np.float64)
            return a * 1000.0 if str(ds[name].attrs.get("units", "m")).lower() == "km" else a

        return "y", "x", metres("y"), metres("x")
    raise UserError(
        f"wind file {path}: {var.name} has no horizontal grid (expected latitude/longitude or x/y in metres; dims {tuple(var.dims)})"
    )


def _generic_component(ds: Any, var: Any, path: Path) -> ComponentGrid:
    tdim, t = _time_axis(ds, var, path)
    zdim, z = _level_axis(ds, var, path)
    ydim, xdim, y, x = _horizontal_axes(ds, var, path)
    used = [d for d in (tdim, zdim, ydim, xdim) if d is not None]
    extra: dict[Hashable, int] = {d: 0 for d in var.dims if d not in used}
    a = var.isel(extra) if extra else var
    arr = np.asarray(a.transpose(*used).values, dtype=np.float64)
    if tdim is None:
        arr = arr[None]
    if zdim is None:
        arr = arr[:, None]
    # every axis increasing (GRIB stores latitude north to south, pressure levels top down)
    if z.shape[0] > 1 and z[0] > z[-1]:
        z, arr = z[::-1], arr[:, ::-1]
    if y.shape[0] > 1 and y[0] > y[-1]:
        y, arr = y[::-1], arr[:, :, ::-1]
    if x.shape[0] > 1 and x[0] > x[-1]:
        x, arr = x[::-1], arr[:, :, :, ::-1]
    zz = np.tile(z, (t.shape[0], 1))
    return _checked(
        path,
        var.name,
        np.ascontiguousarray(arr),
        t,
        zz,
        np.ascontiguousarray(y),
        np.ascontiguousarray(x),
    )


def _checked(
    path: Path,
    name: Any,
    values: FloatArray,
    t: FloatArray,
    z: FloatArray,
    y: FloatArray,
    x: FloatArray,
) -> ComponentGrid:
    try:
        return ComponentGrid(values, t, z, y, x)
    except ValueError as exc:
        raise UserError(f"wind file {path}: {name}: {exc}") from None


def _wrf_components(
    ds: Any, path: Path
) -> tuple[ComponentGrid, ComponentGrid, ComponentGrid | None, FloatArray, FloatArray]:
    dx = float(ds.attrs.get("DX", 0.0))
    dy = float(ds.attrs.get("DY", 0.0))
    if not (dx > 0 and dy > 0):
        raise UserError(f"wind file {path}: WRF file without positive DX/DY attributes")
    t = _seconds(ds["XTIME"].values) if "XTIME" in ds.coords else np.arange(ds.sizes["Time"]) * 1.0
    if "PH" in ds and "PHB" in ds:
        zw = (
            np.asarray(ds["PH"].values, np.float64) + np.asarray(ds["PHB"].values, np.float64)
        ) / G
        if "HGT" in ds:
            zw = zw - np.asarray(ds["HGT"].values, np.float64)[:, None]
        zw_mean = zw.mean(axis=(2, 3))  # (nt, nz_stag)
    else:
        raise UserError(f"wind file {path}: WRF file without PH/PHB (level heights)")
    zm = 0.5 * (zw_mean[:, 1:] + zw_mean[:, :-1])
    nx = ds.sizes["west_east"]
    ny = ds.sizes["south_north"]
    xm, ym = np.arange(nx) * dx, np.arange(ny) * dy
    xs, ys = (np.arange(nx + 1) - 0.5) * dx, (np.arange(ny + 1) - 0.5) * dy

    def values(name: str) -> FloatArray:
        return np.ascontiguousarray(np.asarray(ds[name].values, dtype=np.float64))

    u = _checked(path, "U", values("U"), t, zm, ym, xs)
    v = _checked(path, "V", values("V"), t, zm, ys, xm)
    w = _checked(path, "W", values("W"), t, zw_mean, ym, xm) if "W" in ds else None
    return u, v, w, xm, ym


def _shift(c: ComponentGrid, ox: float, oy: float, scale: float) -> ComponentGrid:
    return ComponentGrid(c.values, c.t, c.z, (c.y - oy) / scale, (c.x - ox) / scale)


def load_wind(
    path: Path | str,
    world: World | None = None,
    mapping: WorldMapping | None = None,
    convergence: Convergence | None = None,
) -> GriddedField:
    """The wind of a NetCDF or GRIB file as a field over ``world`` (see the module's mapping)."""
    path = Path(path)
    world = world or World()
    mapping = mapping or WorldMapping()
    fmt = sniff_format(path)
    ds = _open(path, fmt)
    with ds:
        is_wrf = "U" in ds.data_vars and "west_east_stag" in ds["U"].dims
        if is_wrf:
            u, v, w, cx, cy = _wrf_components(ds, path)
            kind = "WRF C grid, map-projection metres"
        else:
            uvar = _find(ds, U_NAMES, U_STANDARD)
            vvar = _find(ds, V_NAMES, V_STANDARD)
            if uvar is None or vvar is None:
                found = ", ".join(str(n) for n in ds.data_vars) or "no variables"
                raise UserError(
                    f"wind file {path} has no wind components (looked for u/v, ua/va, U/V, UGRD/VGRD or "
                    f"standard names eastward_wind/northward_wind; found: {found})"
                )
            u = _generic_component(ds, uvar, path)
            v = _generic_component(ds, vvar, path)
            wvar = _find(ds, W_NAMES, W_STANDARD, units_ok=("m s-1", "m s**-1", "m/s", "m s^-1"))
            w = _generic_component(ds, wvar, path) if wvar is not None else None
            cx, cy = u.x, u.y
            kind = "tangent plane" if any(d in uvar.dims for d in LAT_DIMS) else "grid metres"
    if mapping.origin is None:
        cxm, cym = 0.5 * (cx[0] + cx[-1]), 0.5 * (cy[0] + cy[-1])
        wx, wy = 0.5 * (world.x_min + world.x_max), 0.5 * (world.y_min + world.y_max)
        ox, oy = cxm - mapping.scale * wx, cym - mapping.scale * wy
    else:
        ox, oy = mapping.origin
    s = mapping.scale
    u, v = _shift(u, ox, oy, s), _shift(v, ox, oy, s)
    w = _shift(w, ox, oy, s) if w is not None else None
    if not (u.covers(world) and v.covers(world)):
        raise UserError(
            f"wind file {path} does not cover the world: data spans X {u.x[0]:.0f}..{u.x[-1]:.0f} m, "
            f"Y {u.y[0]:.0f}..{u.y[-1]:.0f} m in world metres, the world is X {world.x_min:.0f}..{world.x_max:.0f}, "
            f"Y {world.y_min:.0f}..{world.y_max:.0f} (try a larger --wind-scale or another --wind-origin)"
        )
    spacing = max(
        float(np.diff(u.x).mean()) if u.x.shape[0] > 1 else 0.0,
        float(np.diff(u.y).mean()) if u.y.shape[0] > 1 else 0.0,
    )
    conv = convergence or Convergence(length=max(spacing, 1.0))
    desc = f"{path.name}: {kind}, origin ({ox:.0f}, {oy:.0f}) m, scale {s:g}, w {'from file' if w is not None else 'from convergence'}"
    return GriddedField(u, v, w, (cx - ox) / s, (cy - oy) / s, conv, desc)
