"""Real elevation data: a DEM file (GeoTIFF, DTED, anything GDAL reads) onto the exercise's grid.

The ground of an exercise is a grid of heights at nodes of the local east/north/up frame
(:class:`dynfx.terrain.frame.Frame`, a tangent plane at the origin). :func:`load_ground` crops the
DEM to a box of that frame, fills its nodata holes (GDAL's inverse-distance FillNodata), reprojects
it bilinearly onto an orthographic projection centred on the origin (whose x/y are exactly the ENU
east/north of points on the ellipsoid) and adds the tangent plane's drop to the ellipsoid.
:func:`info`, :func:`heights_at` and :func:`footprint` answer questions about a file in its own grid.

Reading needs rasterio (the ``terrain`` extra), imported when a function is first called. Every
problem with the file or the request is a :class:`dynfx.errors.UserError` naming the file.
See docs/terrain.md, "Elevation data".
"""

from __future__ import annotations

import math
import re
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from dynfx.errors import UserError
from dynfx.terrain.frame import Frame

if TYPE_CHECKING:
    from dynfx.terrain.heightfield import HeightField

#: the default battlefield: Monterey, the south of the bay and Fort Ord, 80 m cells (data/README.md)
DEFAULT_DEM = Path(
    str(resources.files("dynfx.terrain").joinpath("data").joinpath("monterey_fort_ord_80m.tif"))
)
DEFAULT_ORIGIN = (36.5967, -121.8750, 0.0)  # the Naval Postgraduate School, as frame.ORIGIN

MAX_NODES_PER_SIDE = 2048  # the default cell grows so that the grid stays within this many cells
MAX_NODES = 8193 * 8193  # a requested cell may not make a grid larger than this

_A = 6378137.0
_F = 1.0 / 298.257223563
_E2 = _F * (2.0 - _F)
_WGS84 = "EPSG:4326"
_MISSING = "reading elevation data needs the 'terrain' extra: pip install 'dynfx[terrain]'"

Box = tuple[float, float, float, float]
F32 = npt.NDArray[np.float32]
F64 = npt.NDArray[np.float64]


def _rasterio() -> Any:
    try:
        import rasterio
        import rasterio.fill
        import rasterio.warp
    except ImportError:
        raise UserError(_MISSING) from None
    return rasterio


# ---------------------------------------------------------------------------------------------
# opening a file


@contextmanager
def _open(path: str | Path) -> Iterator[Any]:
    """The dataset, band 1 checked; every GDAL complaint becomes one UserError line naming it."""
    rio = _rasterio()
    from rasterio.errors import NotGeoreferencedWarning, RasterioError

    p = Path(path)
    if not p.exists():
        raise UserError(f"{p}: no such file")
    if p.is_dir():
        raise UserError(f"{p}: is a folder, not an elevation file")
    try:
        with open(p, "rb"):
            pass
    except OSError as exc:
        raise UserError(f"{p}: cannot read ({exc.strerror})") from None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", NotGeoreferencedWarning)
        try:
            ds = rio.open(p)
        except RasterioError as exc:
            raise UserError(f"{p}: not an elevation raster GDAL can read{_why(exc, p)}") from None
        try:
            with ds:
                if ds.count < 1:
                    raise UserError(f"{p}: has no raster band")
                if ds.crs is None or not ds.crs.wkt:
                    raise UserError(f"{p}: has no coordinate reference system (not georeferenced)")
                if ds.transform.is_identity:
                    raise UserError(f"{p}: has no geotransform (not georeferenced)")
                yield ds
        except RasterioError as exc:
            raise UserError(f"{p}: cannot read{_why(exc, p)}") from None


def _why(exc: Exception, p: Path) -> str:
    text = " ".join(str(exc).split())
    for name in (f"'{p}'", str(p)):
        text = text.replace(name, "").strip(" :.")
    return f" ({text[:200]})" if text else ""


def _crs_name(crs: Any) -> str:
    """A short name: 'EPSG:4326 (WGS 84)', or 'Lambert_Conformal_Conic_2SP (WGS 84)'."""
    wkt = crs.to_wkt()
    m = re.match(r'\s*\w+\["([^"]*)"', wkt)
    name = m.group(1) if m else ""
    geog = re.search(r'(?:GEOGCS|GEOGCRS|BASEGEOGCRS)\["([^"]*)"', wkt)
    if name.lower() in ("", "unnamed", "unknown"):
        proj = re.search(r'(?:PROJECTION|METHOD)\["([^"]*)"', wkt)
        name = proj.group(1) if proj else "unnamed"
        if geog:
            name = f"{name} ({geog.group(1)})"
    try:
        epsg = crs.to_epsg()
    except Exception:  # noqa: BLE001 - a lookup failure only loses the code
        epsg = None
    return f"EPSG:{epsg} ({name})" if epsg else name


def _proj4(crs: Any) -> str:
    try:
        return str(crs.to_proj4())
    except Exception:  # noqa: BLE001 - not every CRS has a PROJ.4 form
        return ""


# ---------------------------------------------------------------------------------------------
# geometry


def _ecef(lat_deg: npt.ArrayLike, lon_deg: npt.ArrayLike, h: float = 0.0) -> F64:
    lat, lon = np.radians(np.asarray(lat_deg, float)), np.radians(np.asarray(lon_deg, float))
    n = _A / np.sqrt(1.0 - _E2 * np.sin(lat) ** 2)
    out: F64 = np.stack(
        [
            (n + h) * np.cos(lat) * np.cos(lon),
            (n + h) * np.cos(lat) * np.sin(lon),
            (n * (1.0 - _E2) + h) * np.sin(lat),
        ],
        axis=-1,
    )
    return out


def _radii(lat_deg: float) -> tuple[float, float]:
    """(M, N): the meridian and prime-vertical radii of curvature of WGS84 at a latitude."""
    s2 = math.sin(math.radians(lat_deg)) ** 2
    w = math.sqrt(1.0 - _E2 * s2)
    return _A * (1.0 - _E2) / w**3, _A / w


def _ortho(lat: float, lon: float) -> str:
    return f"+proj=ortho +lat_0={lat!r} +lon_0={lon!r} +ellps=WGS84 +units=m +no_defs"


def _apply(t: Any, x: F64, y: F64) -> tuple[F64, F64]:
    """An affine transform applied to arrays of points (``t * (x, y)`` without the operator)."""
    a, b, c, d, e, f = tuple(t)[:6]
    return a * x + b * y + c, d * x + e * y + f


def _to_latlon(ds: Any, cols: npt.ArrayLike, rows: npt.ArrayLike) -> tuple[F64, F64]:
    """Pixel coordinates (0 = the raster's left/top edge) to (lats, lons)."""
    import rasterio.warp

    xs, ys = _apply(ds.transform, np.asarray(cols, float), np.asarray(rows, float))
    lons, lats = rasterio.warp.transform(ds.crs, _WGS84, np.atleast_1d(xs), np.atleast_1d(ys))
    return np.asarray(lats, float), np.asarray(lons, float)


def _to_pixels(ds: Any, lats: F64, lons: F64) -> tuple[F64, F64]:
    """(lats, lons) to fractional pixel coordinates (cols, rows); nan where not transformable."""
    import rasterio.warp

    xs, ys = rasterio.warp.transform(_WGS84, ds.crs, lons, lats)
    with np.errstate(invalid="ignore"):
        cols, rows = _apply(~ds.transform, np.asarray(xs, float), np.asarray(ys, float))
    return np.asarray(cols, float), np.asarray(rows, float)


def _latlon_bounds(ds: Any) -> Box:
    import rasterio.warp

    w, s, e, n = rasterio.warp.transform_bounds(ds.crs, _WGS84, *ds.bounds, densify_pts=101)
    return float(w), float(s), float(e), float(n)


def _covers(ds: Any) -> str:
    w, s, e, n = _latlon_bounds(ds)
    return f"it covers lat {s:.4f}..{n:.4f}, lon {w:.4f}..{e:.4f}"


def _cell_metres(ds: Any, col: float, row: float) -> tuple[float, float]:
    """The ground size (east-west, north-south metres) of one cell at a pixel position."""
    lats, lons = _to_latlon(ds, [col, col + 1.0, col], [row, row, row + 1.0])
    f = Frame(float(lats[0]), float(lons[0]), 0.0)
    enu = f.from_ecef(_ecef(lats, lons))
    return float(np.hypot(*(enu[1] - enu[0])[:2])), float(np.hypot(*(enu[2] - enu[0])[:2]))


def _footprint(ds: Any, frame_lat: float, frame_lon: float) -> Box:
    """The largest axis-aligned ENU rectangle inside the ring of the outermost pixel centres."""
    w, h = ds.width, ds.height
    along_x = np.arange(w) + 0.5
    along_y = np.arange(h) + 0.5
    edges = {
        "first col": (np.full(h, 0.5), along_y),
        "last col": (np.full(h, w - 0.5), along_y),
        "first row": (along_x, np.full(w, 0.5)),
        "last row": (along_x, np.full(w, h - 0.5)),
    }
    f = Frame(frame_lat, frame_lon, 0.0)
    enu = {}
    for k, (c, r) in edges.items():
        lats, lons = _to_latlon(ds, c, r)
        e = f.from_ecef(_ecef(lats, lons))
        if not np.all(np.isfinite(e)):
            raise UserError(f"{ds.name}: its edges do not transform to latitude and longitude")
        enu[k] = e
    a, b = enu["first col"], enu["last col"]
    west, east = (a, b) if a[:, 0].mean() <= b[:, 0].mean() else (b, a)
    a, b = enu["first row"], enu["last row"]
    south, north = (a, b) if a[:, 1].mean() <= b[:, 1].mean() else (b, a)
    return (
        float(west[:, 0].max()),
        float(south[:, 1].max()),
        float(east[:, 0].min()),
        float(north[:, 1].min()),
    )


def _origin(origin: Any) -> tuple[float, float, float]:
    try:
        vals = tuple(float(v) for v in origin)
    except (TypeError, ValueError):
        raise UserError(f"origin {origin!r}: expected (lat, lon, alt) numbers") from None
    if len(vals) == 2:
        vals = (*vals, 0.0)
    if len(vals) != 3 or not all(math.isfinite(v) for v in vals):
        raise UserError(f"origin {origin!r}: expected (lat, lon, alt) numbers")
    lat, lon, alt = vals
    if not -90.0 < lat < 90.0 or not -180.0 <= lon <= 360.0:
        raise UserError(f"origin ({lat}, {lon}): latitude or longitude out of range")
    return lat, lon, alt


# ---------------------------------------------------------------------------------------------
# what a file holds


@dataclass(frozen=True)
class DemInfo:
    """What :func:`info` reports about an elevation file."""

    path: str
    driver: str
    crs_name: str
    crs_wkt: str
    crs_proj4: str
    width: int
    height: int
    dtype: str
    cell: tuple[float, float]  #: x, y in the CRS's units
    cell_units: str
    cell_m: tuple[float, float]  #: east-west, north-south metres at the centre
    bounds: Box  #: west, south, east, north (degrees), densified edges
    elevation_min: float | None
    elevation_max: float | None
    nodata: float | None
    nodata_fraction: float

    def to_json(self) -> dict[str, Any]:
        def num(v: float | None) -> float | str | None:
            return None if v is None else (v if math.isfinite(v) else str(v))

        w, s, e, n = self.bounds
        return {
            "path": self.path,
            "driver": self.driver,
            "crs": {"name": self.crs_name, "wkt": self.crs_wkt, "proj4": self.crs_proj4},
            "width": self.width,
            "height": self.height,
            "dtype": self.dtype,
            "cell": {"x": self.cell[0], "y": self.cell[1], "units": self.cell_units},
            "cell_m": {"x": self.cell_m[0], "y": self.cell_m[1]},
            "bounds": {"west": w, "south": s, "east": e, "north": n},
            "elevation_m": {"min": num(self.elevation_min), "max": num(self.elevation_max)},
            "nodata": num(self.nodata),
            "nodata_fraction": self.nodata_fraction,
        }


def _band(ds: Any, window: Any = None) -> tuple[F64, npt.NDArray[np.bool_]]:
    """Band 1 as float64 metres (scale and offset applied) and its nodata mask (True = missing)."""
    a = ds.read(1, window=window, masked=True)
    missing = np.ma.getmaskarray(a)
    data = np.ma.getdata(a).astype(np.float64)
    missing |= ~np.isfinite(data)
    scale, offset = ds.scales[0] or 1.0, ds.offsets[0] or 0.0
    if scale != 1.0 or offset != 0.0:
        data = data * scale + offset
    return data, missing


def info(path: str | Path) -> DemInfo:
    """Driver, CRS, size, cell size, lat/lon bounds, elevation range and nodata of a DEM file."""
    with _open(path) as ds:
        data, missing = _band(ds)
        valid = data[~missing]
        units = "degree" if ds.crs.is_geographic else str(ds.crs.linear_units or "unknown")
        return DemInfo(
            path=str(path),
            driver=str(ds.driver),
            crs_name=_crs_name(ds.crs),
            crs_wkt=str(ds.crs.to_wkt()),
            crs_proj4=_proj4(ds.crs),
            width=int(ds.width),
            height=int(ds.height),
            dtype=str(ds.dtypes[0]),
            cell=(float(abs(ds.transform.a)), float(abs(ds.transform.e))),
            cell_units=units,
            cell_m=_cell_metres(ds, ds.width / 2.0, ds.height / 2.0),
            bounds=_latlon_bounds(ds),
            elevation_min=float(valid.min()) if valid.size else None,
            elevation_max=float(valid.max()) if valid.size else None,
            nodata=None if ds.nodata is None else float(ds.nodata),
            nodata_fraction=float(missing.mean()) if missing.size else 0.0,
        )


def heights_at(path: str | Path, lats: npt.ArrayLike, lons: npt.ArrayLike) -> F64:
    """Heights (metres, as stored) at points, bilinear between pixel centres in the file's grid.

    Within half a cell of the raster's edge the outermost centres' values extend to the edge; a
    cell next to nodata uses its valid neighbours' weights only. A point outside the raster or
    among nodata only is a UserError naming it.
    """
    la = np.atleast_1d(np.asarray(lats, dtype=np.float64)).ravel()
    lo = np.atleast_1d(np.asarray(lons, dtype=np.float64)).ravel()
    if la.shape != lo.shape:
        raise UserError(f"{la.size} latitudes but {lo.size} longitudes")
    bad = ~(np.isfinite(la) & np.isfinite(lo) & (np.abs(la) <= 90.0))
    if bad.any():
        k = int(np.argmax(bad))
        raise UserError(f"({la[k]}, {lo[k]}): not a latitude and longitude")
    with _open(path) as ds:
        if la.size == 0:
            return np.zeros(0)
        cols, rows = _to_pixels(ds, la, lo)
        w, h = ds.width, ds.height
        with np.errstate(invalid="ignore"):
            outside = ~((cols >= 0) & (cols <= w) & (rows >= 0) & (rows <= h))
        if outside.any():
            k = int(np.argmax(outside))
            raise UserError(f"({la[k]:.6f}, {lo[k]:.6f}) is outside {path} ({_covers(ds)})")
        c = np.clip(cols - 0.5, 0.0, w - 1.0)
        r = np.clip(rows - 0.5, 0.0, h - 1.0)
        c0 = np.minimum(np.floor(c).astype(np.int64), max(w - 2, 0))
        r0 = np.minimum(np.floor(r).astype(np.int64), max(h - 2, 0))
        fc, fr = c - c0, r - r0
        c1, r1 = np.minimum(c0 + 1, w - 1), np.minimum(r0 + 1, h - 1)
        vals, miss = _corners(ds, r0, r1, c0, c1)
        wts = np.stack([(1 - fr) * (1 - fc), (1 - fr) * fc, fr * (1 - fc), fr * fc], axis=1)
        wts = np.where(miss, 0.0, wts)
        total = wts.sum(axis=1)
        empty = total <= 1e-12
        if empty.any():
            k = int(np.argmax(empty))
            raise UserError(f"({la[k]:.6f}, {lo[k]:.6f}): no elevation data there in {path}")
        out: F64 = (np.where(miss, 0.0, vals) * wts).sum(axis=1) / total
        return out


def _corners(ds: Any, r0: Any, r1: Any, c0: Any, c1: Any) -> tuple[F64, npt.NDArray[np.bool_]]:
    """The four neighbours' values and nodata flags, (n, 4): (r0,c0), (r0,c1), (r1,c0), (r1,c1)."""
    from rasterio.windows import Window

    rr = np.stack([r0, r0, r1, r1], axis=1)
    cc = np.stack([c0, c1, c0, c1], axis=1)
    top, left = int(rr.min()), int(cc.min())
    hh, ww = int(rr.max()) - top + 1, int(cc.max()) - left + 1
    if hh * ww <= 16_000_000:  # one read of the points' bounding window
        data, missing = _band(ds, Window(left, top, ww, hh))
        return data[rr - top, cc - left], missing[rr - top, cc - left]
    vals = np.empty(rr.shape)
    miss = np.empty(rr.shape, dtype=bool)
    for k in range(rr.shape[0]):  # points far apart in a huge raster: 2 x 2 reads
        t, lf = int(rr[k].min()), int(cc[k].min())
        d, m = _band(ds, Window(lf, t, int(cc[k].max()) - lf + 1, int(rr[k].max()) - t + 1))
        vals[k], miss[k] = d[rr[k] - t, cc[k] - lf], m[rr[k] - t, cc[k] - lf]
    return vals, miss


def footprint(path: str | Path, origin_latlonalt: Any) -> Box:
    """(x0, y0, x1, y1): the largest axis-aligned ENU rectangle (metres about the origin) inside
    the DEM's data area (the ring of its outermost pixel centres, on the ellipsoid)."""
    lat, lon, _ = _origin(origin_latlonalt)
    with _open(path) as ds:
        return _footprint(ds, lat, lon)


# ---------------------------------------------------------------------------------------------
# the exercise's ground


@dataclass(frozen=True, eq=False)
class Ground:
    """A DEM cropped, filled and reprojected onto the exercise's ENU grid (heights at nodes)."""

    origin: tuple[float, float, float]  #: lat, lon (degrees), alt (metres) of the ENU origin
    box: Box  #: x0, y0, x1, y1 (ENU metres): the outermost nodes
    cell: float  #: metres between nodes
    z: F32  #: (ny+1, nx+1) ENU up of the ground at the nodes; row j north, column i east
    datum: F32  #: ENU up of mean sea level (the ellipsoid) at the same nodes
    nodata_fraction: float  #: of the nodes, whose nearest source cell was nodata before filling
    fill: str  #: how holes were filled
    source: str
    crs: str  #: the source's CRS name

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.z.shape[0]), int(self.z.shape[1])

    def heightfield(self) -> HeightField:
        from dynfx.terrain.heightfield import HeightField

        x0, y0, _, _ = self.box
        return HeightField(self.z, x0, y0, self.cell, datum=self.datum)


def _number(name: str, v: Any) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise UserError(f"{name} {v!r}: expected a number of metres") from None
    if not (f > 0.0 and math.isfinite(f)):
        raise UserError(f"{name} {v!r}: expected a positive number of metres")
    return f


def _snap(lo: float, hi: float, cell: float) -> tuple[float, float]:
    """The edges moved inward to whole cells from the origin (a tolerance of 1e-6 cells)."""
    return math.ceil(lo / cell - 1e-6) * cell, math.floor(hi / cell + 1e-6) * cell


def _square(e: float, lo: float, hi: float, cell: float) -> tuple[float, float]:
    """An edge pair of whole cells, ``e`` long (less a part cell), centred on 0 where the footprint
    ``lo..hi`` allows, else moved inside it."""
    first, last = math.ceil(lo / cell - 1e-6), math.floor(hi / cell + 1e-6)
    n = min(math.floor(e / cell + 1e-6), last - first)
    start = min(max(round(-n / 2.0), first), last - n)
    return start * cell, (start + n) * cell


def load_ground(
    path: str | Path,
    origin: Any = None,
    extent: float | None = None,
    cell: float | None = None,
) -> Ground:
    """The DEM at ``path`` as the exercise's ground about ``origin`` (lat, lon, alt).

    origin: None is the DEM's centre pixel at alt 0. extent: an E x E metre square centred on the
    origin, moved inside the DEM's footprint when it sticks out (default: the whole footprint).
    cell: metres (default: the DEM's own cell at the origin, but the grid at most 2048 cells a
    side). The box's edges are whole cells from the origin, inside the footprint.
    """
    rio = _rasterio()
    from rasterio.enums import Resampling
    from rasterio.transform import Affine
    from rasterio.windows import Window

    src_name = str(path)
    with _open(path) as ds:
        crs_name = _crs_name(ds.crs)
        if origin is None:
            lats, lons = _to_latlon(ds, [ds.width // 2 + 0.5], [ds.height // 2 + 0.5])
            lat, lon, alt = float(lats[0]), float(lons[0]), 0.0
        else:
            lat, lon, alt = _origin(origin)
        ocol, orow = (float(v[0]) for v in _to_pixels(ds, np.array([lat]), np.array([lon])))
        if not (0.0 <= ocol <= ds.width and 0.0 <= orow <= ds.height):
            raise UserError(f"origin ({lat:.6f}, {lon:.6f}) is outside {src_name} ({_covers(ds)})")
        fx0, fy0, fx1, fy1 = _footprint(ds, lat, lon)
        fw, fh = fx1 - fx0, fy1 - fy0
        if fw <= 0.0 or fh <= 0.0:
            raise UserError(f"{src_name}: too small to hold a grid")
        if cell is None:
            cm = _cell_metres(ds, ocol, orow)
            c = max(round((cm[0] + cm[1]) / 2.0, 1), 0.1)
        else:
            c = _number("cell", cell)
        if extent is None:
            if cell is None:
                c = max(c, max(fw, fh) / MAX_NODES_PER_SIDE)
            x0, x1 = _snap(fx0, fx1, c)
            y0, y1 = _snap(fy0, fy1, c)
        else:
            e = _number("extent", extent)
            if e > fw or e > fh:
                raise UserError(
                    f"extent {e:g} m is larger than {src_name} covers about the origin: "
                    f"{fw:.0f} m east-west x {fh:.0f} m north-south"
                )
            if cell is None:
                c = max(c, e / MAX_NODES_PER_SIDE)
            x0, x1 = _square(e, fx0, fx1, c)
            y0, y1 = _square(e, fy0, fy1, c)
        nx, ny = round((x1 - x0) / c), round((y1 - y0) / c)
        if nx < 1 or ny < 1:
            raise UserError(
                f"cell {c:g} m is larger than the box ({x1 - x0:.0f} x {y1 - y0:.0f} m)"
            )
        if (nx + 1) * (ny + 1) > MAX_NODES:
            raise UserError(
                f"cell {c:g} m makes a grid of {nx + 1} x {ny + 1} nodes; "
                f"at most {MAX_NODES} nodes (a larger cell or a smaller extent)"
            )
        dst_crs = _ortho(lat, lon)

        # the source cells under the box, with a margin for the resampling kernel
        t = np.linspace(0.0, 1.0, 65)
        one = np.ones_like(t)
        bx = np.concatenate([x0 + (x1 - x0) * t, x1 * one, x1 - (x1 - x0) * t, x0 * one])
        by = np.concatenate([y0 * one, y0 + (y1 - y0) * t, y1 * one, y1 - (y1 - y0) * t])
        sx, sy = rio.warp.transform(dst_crs, ds.crs, bx, by)
        bc, br = _apply(~ds.transform, np.asarray(sx), np.asarray(sy))
        native = _cell_metres(ds, ocol, orow)
        pad = 3 + math.ceil(c / min(native))
        left = max(int(np.floor(np.min(bc))) - pad, 0)
        top = max(int(np.floor(np.min(br))) - pad, 0)
        right = min(int(np.ceil(np.max(bc))) + pad, ds.width)
        bottom = min(int(np.ceil(np.max(br))) + pad, ds.height)
        src, missing = _band(ds, Window(left, top, right - left, bottom - top))
        a, b, xoff, d, e, yoff = tuple(ds.transform)[:6]
        src_transform = Affine(a, b, xoff + a * left + b * top, d, e, yoff + d * left + e * top)
        src_crs = ds.crs

    n_missing = int(missing.sum())
    if n_missing == missing.size:
        raise UserError(f"{src_name}: no elevation data in the box {_box_text((x0, y0, x1, y1))}")
    src32 = src.astype(np.float32)
    if n_missing:
        reach = float(max(src.shape)) + 1.0
        src32 = rio.fill.fillnodata(
            src32,
            mask=(~missing).astype(np.uint8),
            max_search_distance=reach,
            smoothing_iterations=0,
        ).astype(np.float32)
        fill = (
            f"GDAL FillNodata: inverse distance weighting, search {reach:.0f} cells, no smoothing"
        )
    else:
        fill = "none (no nodata)"
    dst_transform = Affine(c, 0.0, x0 - c / 2.0, 0.0, -c, y1 + c / 2.0)
    shape = (ny + 1, nx + 1)
    # GDAL's bilinear widens its kernel where the grid is coarser than the source: by the true
    # ratio of cell sizes (GDAL's own estimate, from the chunk's source window, is off for small
    # grids and smoothed a 151 x 151 grid of 80 m cells on 80 m cells by up to 1.4 m)
    scale = (native[0] / c, native[1] / c)
    grid = _warp(src32, src_transform, src_crs, dst_transform, dst_crs, shape, scale)
    if n_missing:
        holes = np.zeros(shape, dtype=np.uint8)
        rio.warp.reproject(
            missing.astype(np.uint8),
            holes,
            src_transform=src_transform,
            src_crs=src_crs,
            dst_transform=dst_transform,
            dst_crs=dst_crs,
            resampling=Resampling.nearest,
        )
        fraction = float(holes.mean())
    else:
        fraction = 0.0
    grid = grid[::-1]  # row 0 south
    if not np.all(np.isfinite(grid)):  # pragma: no cover - the box lies inside the source cells
        raise UserError(
            f"{src_name}: reprojection left {int((~np.isfinite(grid)).sum())} nodes empty"
        )
    m, n = _radii(lat)
    xs = x0 + c * np.arange(nx + 1)
    ys = y0 + c * np.arange(ny + 1)
    datum = -(xs[None, :] ** 2 / (2.0 * n) + ys[:, None] ** 2 / (2.0 * m)) - alt
    return Ground(
        origin=(lat, lon, alt),
        box=(float(x0), float(y0), float(x1), float(y1)),
        cell=float(c),
        z=(grid + datum).astype(np.float32),
        datum=datum.astype(np.float32),
        nodata_fraction=fraction,
        fill=fill,
        source=src_name,
        crs=crs_name,
    )


#: the warp's transformer may be off by this many source pixels (GDAL's default, the only one that
#: rasterio.warp.reproject offers, is 0.125: up to 4 m of height on DTED slopes)
WARP_TOLERANCE_PX = 1e-3


def _warp(
    src: F32,
    src_transform: Any,
    src_crs: Any,
    dst_transform: Any,
    dst_crs: str,
    shape: tuple[int, int],
    scale: tuple[float, float],
) -> F32:
    """GDAL's bilinear warp of ``src`` onto the destination grid, through a WarpedVRT over an
    in-memory copy so that the transformer's tolerance and the kernel's scale can be set."""
    from rasterio.enums import Resampling
    from rasterio.io import MemoryFile
    from rasterio.vrt import WarpedVRT

    h, w = src.shape
    with MemoryFile() as mf:
        with mf.open(
            driver="GTiff",
            width=w,
            height=h,
            count=1,
            dtype="float32",
            crs=src_crs,
            transform=src_transform,
        ) as tmp:
            tmp.write(src, 1)
        with (
            mf.open() as tmp,
            WarpedVRT(
                tmp,
                crs=dst_crs,
                transform=dst_transform,
                width=shape[1],
                height=shape[0],
                resampling=Resampling.bilinear,
                tolerance=WARP_TOLERANCE_PX,
                nodata=np.nan,
                XSCALE=repr(min(scale[0], 1.0)),
                YSCALE=repr(min(scale[1], 1.0)),
                NUM_THREADS="ALL_CPUS",
            ) as vrt,
        ):
            out: F32 = vrt.read(1).astype(np.float32)
    return out


def _box_text(box: Box) -> str:
    x0, y0, x1, y1 = box
    return f"x {x0:.0f}..{x1:.0f} m, y {y0:.0f}..{y1:.0f} m"
