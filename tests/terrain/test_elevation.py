"""Real elevation data (dynfx.terrain.elevation) against rasterio's own reading of the same files:
the NOAA Monterey DEM (custom Lambert Conformal Conic, 80 m) and a DTED level 1 tile (EPSG:4326)
from ../shared/data, the shipped default battlefield, and small GeoTIFFs written here."""

from __future__ import annotations

import ast
import math
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("rasterio")

import rasterio  # noqa: E402
import rasterio.warp  # noqa: E402
from rasterio.transform import from_origin  # noqa: E402

from dynfx.errors import UserError  # noqa: E402
from dynfx.terrain import elevation as el  # noqa: E402
from dynfx.terrain.frame import Frame  # noqa: E402

NPS = (36.5967, -121.8750, 0.0)


@pytest.fixture(scope="module")
def monterey(shared_data: Path) -> Path:
    return shared_data / "terrain" / "monterey_80m_lcc.tif"


@pytest.fixture(scope="module")
def dted(shared_data: Path) -> Path:
    return shared_data / "terrain" / "n33_w116_3arc_v2.dt1"


@pytest.fixture(params=["monterey", "dted"])
def dem(request: pytest.FixtureRequest) -> Path:
    p: Path = request.getfixturevalue(request.param)
    return p


def write_tif(path: Path, data: np.ndarray, crs: str | None = "EPSG:32610", **kw: Any) -> Path:
    """A GeoTIFF of ``data`` (north-up, 30 m cells, upper left at UTM 10N 600000, 4050000)."""
    profile: dict[str, Any] = dict(
        driver="GTiff",
        width=data.shape[1],
        height=data.shape[0],
        count=1,
        dtype=str(data.dtype),
        transform=from_origin(600_000.0, 4_050_000.0, 30.0, 30.0),
    )
    if crs is not None:
        profile["crs"] = crs
    profile.update(kw)
    with rasterio.open(path, "w", **profile) as ds:
        ds.write(data, 1)
    return path


def centre_latlon(ds: Any, rows: Any, cols: Any) -> tuple[np.ndarray, np.ndarray]:
    xs, ys = ds.xy(rows, cols)  # pixel centres
    lons, lats = rasterio.warp.transform(ds.crs, "EPSG:4326", np.atleast_1d(xs), np.atleast_1d(ys))
    return np.asarray(lats), np.asarray(lons)


def node_xy(g: el.Ground) -> tuple[np.ndarray, np.ndarray]:
    """ENU x, y of every node."""
    ny, nx = g.z.shape
    x0, y0, _, _ = g.box
    x, y = np.meshgrid(x0 + g.cell * np.arange(nx), y0 + g.cell * np.arange(ny))
    return x, y


def below(g: el.Ground, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The lat/lon of the ellipsoid points at ENU x, y (the inverse orthographic projection)."""
    lons, lats = rasterio.warp.transform(el._ortho(*g.origin[:2]), "EPSG:4326", x, y)
    return np.asarray(lats), np.asarray(lons)


# --- info -----------------------------------------------------------------------------------


def test_info_matches_rasterio(dem: Path) -> None:
    i = el.info(dem)
    with rasterio.open(dem) as ds:
        assert rasterio.crs.CRS.from_wkt(i.crs_wkt) == ds.crs
        assert (i.width, i.height, i.driver) == (ds.width, ds.height, ds.driver)
        assert i.cell == pytest.approx(ds.res, rel=1e-12)
        want = rasterio.warp.transform_bounds(ds.crs, "EPSG:4326", *ds.bounds, densify_pts=101)
        assert i.bounds == pytest.approx(want, abs=1e-9)
        a = ds.read(1, masked=True)
        assert (i.elevation_min, i.elevation_max) == (float(a.min()), float(a.max()))
        assert i.nodata == ds.nodata
        assert i.nodata_fraction == pytest.approx(float(np.ma.getmaskarray(a).mean()))
    doc = i.to_json()
    assert doc["width"] == i.width and doc["crs"]["name"] == i.crs_name


def test_info_of_the_documented_files(monterey: Path, dted: Path) -> None:
    m = el.info(monterey)  # ../shared/data/README.md
    assert "Lambert_Conformal_Conic" in m.crs_name and "+proj=lcc" in m.crs_proj4
    assert (m.width, m.height, m.dtype, m.nodata) == (831, 1030, "int16", -32768.0)
    assert m.bounds == pytest.approx((-122.331, 36.458, -121.582, 37.201), abs=1e-3)
    assert (m.elevation_min, m.elevation_max) == (-2755.0, 1150.0)
    assert m.nodata_fraction == pytest.approx(0.0012, abs=5e-5)
    assert m.cell_units == "metre" and m.cell_m == pytest.approx((80.0, 80.0), abs=0.1)
    d = el.info(dted)
    assert d.crs_name.startswith("EPSG:4326") and d.driver == "DTED" and d.cell_units == "degree"
    assert (d.width, d.height) == (1201, 1201) and d.nodata_fraction == 0.0
    assert d.cell == pytest.approx((3 / 3600, 3 / 3600))
    assert d.cell_m == pytest.approx((77.4, 92.4), abs=0.2)  # at lat 33.5
    assert d.bounds == pytest.approx((-116.0, 33.0, -115.0, 34.0), abs=5e-4)
    assert d.elevation_max == 1619.0


# --- heights_at -----------------------------------------------------------------------------


def test_heights_at_cell_centres_equal_rasterio(dem: Path) -> None:
    rng = np.random.default_rng(11)
    with rasterio.open(dem) as ds:
        a = ds.read(1, masked=True)
        rows = rng.integers(0, ds.height, 400)
        cols = rng.integers(0, ds.width, 400)
        keep = ~np.ma.getmaskarray(a)[rows, cols]
        rows, cols = rows[keep][:50], cols[keep][:50]
        assert len(rows) == 50
        lats, lons = centre_latlon(ds, rows, cols)
        want = a.data[rows, cols].astype(float)
        # and rasterio's sample() at the same points, the other way round
        xs, ys = rasterio.warp.transform("EPSG:4326", ds.crs, lons, lats)
        sampled = np.array([v[0] for v in ds.sample(zip(xs, ys, strict=True))], float)
    got = el.heights_at(dem, lats, lons)
    assert np.abs(got - want).max() < 0.5
    assert np.abs(got - sampled).max() < 0.5


def test_heights_at_is_bilinear_between_centres(dted: Path) -> None:
    with rasterio.open(dted) as ds:
        a = ds.read(1).astype(float)
        r, c = 600, 300
        # the corner shared by four cells: their mean; a third of the way along a row: the blend
        x, y = ds.xy(r, c, offset="lr")
        x2, y2 = ds.xy(r, c + 1 / 3)
        lons, lats = rasterio.warp.transform(ds.crs, "EPSG:4326", [x, x2], [y, y2])
    got = el.heights_at(dted, lats, lons)
    assert got[0] == pytest.approx(a[r : r + 2, c : c + 2].mean(), abs=1e-6)
    assert got[1] == pytest.approx(a[r, c] * 2 / 3 + a[r, c + 1] / 3, abs=1e-6)


def test_the_documented_heights(monterey: Path, dted: Path) -> None:
    # ../shared/data/README.md: the NPS reads 12 m; Loma Prieta 1150 m (true 1155)
    nps, loma = el.heights_at(monterey, [36.5967, 37.1106], [-121.8750, -121.8438])
    assert nps == pytest.approx(12.0, abs=1.0)
    assert loma == pytest.approx(1150.0, abs=5.0)
    salton = el.heights_at(dted, [33.30], [-115.80])  # the Salton Sea's surface, -71 m
    assert salton[0] == pytest.approx(-71.0, abs=0.5)


def test_heights_at_outside_the_raster_names_the_point(monterey: Path) -> None:
    with pytest.raises(UserError, match=r"\(40\.000000, -121\.000000\) is outside .*monterey"):
        el.heights_at(monterey, [36.6, 40.0], [-121.9, -121.0])
    with pytest.raises(UserError, match="not a latitude"):
        el.heights_at(monterey, [95.0], [-121.9])
    with pytest.raises(UserError, match="1 latitudes but 2 longitudes"):
        el.heights_at(monterey, [36.6], [-121.9, -121.8])


# --- footprint and load_ground ------------------------------------------------------------------


def test_footprint_lies_inside_the_data_area(dted: Path) -> None:
    x0, y0, x1, y1 = el.footprint(dted, (33.5, -115.5, 0.0))
    # a one-degree tile about its centre: about 92 km by 111 km, the narrower north edge decides
    assert x1 - x0 == pytest.approx(2 * 46_190, abs=100) and -x0 == pytest.approx(x1, abs=1)
    assert y1 - y0 == pytest.approx(110_800, abs=300)
    f = Frame(33.5, -115.5, 0.0)
    # the tile's outermost pixel centres, at height 0: all outside (or on) the rectangle
    t = np.linspace(0.0, 1.0, 201)
    lat_c, lon_c = 33.0 + 1e-9 + t * (1.0 - 2e-9), -116.0 + 1e-9 + t * (1.0 - 2e-9)
    for lats, lons in ((lat_c, np.full_like(t, -116.0)), (lat_c, np.full_like(t, -115.0))):
        e = f.from_ecef(el._ecef(lats, lons))
        assert np.all((e[:, 0] <= x0 + 1e-6) | (e[:, 0] >= x1 - 1e-6))
    for lats, lons in ((np.full_like(t, 33.0), lon_c), (np.full_like(t, 34.0), lon_c)):
        e = f.from_ecef(el._ecef(lats, lons))
        assert np.all((e[:, 1] <= y0 + 1e-6) | (e[:, 1] >= y1 - 1e-6))


def test_the_orthographic_grid_is_the_enu_frame() -> None:
    """The reprojection's x/y are Frame's east/north of points on the ellipsoid (to a nanometre)."""
    lats, lons = np.array([33.0, 34.0, 36.9, 36.5]), np.array([-116.0, -115.0, -121.5, -122.3])
    for lat0, lon0 in ((33.5, -115.5), NPS[:2]):
        xs, ys = rasterio.warp.transform("EPSG:4326", el._ortho(lat0, lon0), lons, lats)
        enu = Frame(lat0, lon0, 0.0).from_ecef(el._ecef(lats, lons))
        assert np.abs(np.array(xs) - enu[:, 0]).max() < 1e-6
        assert np.abs(np.array(ys) - enu[:, 1]).max() < 1e-6


def check_ground(g: el.Ground, path: Path, near: float, tol: float) -> None:
    ny, nx = g.z.shape
    x0, y0, x1, y1 = g.box
    assert g.z.dtype == np.float32 and g.datum.shape == g.z.shape and g.datum.dtype == np.float32
    assert (nx - 1) * g.cell == pytest.approx(x1 - x0) and (ny - 1) * g.cell == pytest.approx(
        y1 - y0
    )
    for v in g.box:  # snapped: whole cells from the origin
        assert abs(v / g.cell - round(v / g.cell)) < 1e-6
    fx0, fy0, fx1, fy1 = el.footprint(path, g.origin)
    assert fx0 - 1e-3 <= x0 < x1 <= fx1 + 1e-3 and fy0 - 1e-3 <= y0 < y1 <= fy1 + 1e-3
    assert np.isfinite(g.z).all()
    x, y = node_xy(g)
    sel = (np.abs(x) <= near) & (np.abs(y) <= near)
    assert sel.sum() >= 25
    want = el.heights_at(path, *below(g, x[sel], y[sel]))
    got = (g.z - g.datum)[sel]
    assert np.abs(got - want).max() < tol, np.abs(got - want).max()
    # the datum: the ellipsoid's ENU up below each node (Frame, exactly), to a few centimetres
    pick = np.s_[:: max(ny // 9, 1), :: max(nx // 9, 1)]
    lats, lons = below(g, x[pick].ravel(), y[pick].ravel())
    exact = Frame(*g.origin).from_ecef(el._ecef(lats, lons))[:, 2]
    assert np.abs(g.datum[pick].ravel() - exact).max() < 0.05


def test_load_ground_whole_monterey_about_its_centre(monterey: Path) -> None:
    g = el.load_ground(monterey)
    with rasterio.open(monterey) as ds:
        lats, lons = centre_latlon(ds, ds.height // 2, ds.width // 2)
    assert g.origin == pytest.approx((lats[0], lons[0], 0.0))  # origin default: the centre
    assert g.cell == 80.0 and g.crs.startswith("Lambert_Conformal_Conic")
    assert g.z.shape == (1028, 829)
    assert 0.0 < g.nodata_fraction < 0.0012 and "FillNodata" in g.fill
    check_ground(g, monterey, near=3000.0, tol=0.05)


def test_load_ground_around_the_nps(monterey: Path) -> None:
    g = el.load_ground(monterey, origin=NPS, extent=12_000)
    assert g.box == (-6000.0, -6000.0, 6000.0, 6000.0) and g.z.shape == (151, 151)
    assert g.cell == 80.0 and g.nodata_fraction == 0.0 and g.fill.startswith("none")
    assert float((g.z - g.datum)[75, 75]) == pytest.approx(12.0, abs=1.0)
    assert (g.z - g.datum).min() < 0.0  # the bay stays water
    check_ground(g, monterey, near=2000.0, tol=0.05)
    # a 12 km corner drops about 11 m below the tangent plane
    assert float(g.datum[0, 0]) == pytest.approx(-(6000**2 + 6000**2) / (2 * 6_372_000), abs=0.1)


def test_load_ground_whole_dted_tile(dted: Path) -> None:
    g = el.load_ground(dted)
    assert g.origin == pytest.approx((33.5, -115.5, 0.0), abs=1e-9)
    assert g.cell == 84.9  # (77.4 + 92.4) / 2, rounded to 0.1 m; the cap (110.8 km / 2048) is less
    assert g.z.shape == (1305, 1089)
    # GDAL's bilinear widens its kernel where the grid is coarser than the source (77 m east-west)
    check_ground(g, dted, near=2000.0, tol=2.0)


def test_load_ground_dted_finer_than_the_source(dted: Path) -> None:
    g = el.load_ground(dted, origin=(33.4, -115.7, 30.0), extent=20_000, cell=30)
    assert g.box == (-9990.0, -9990.0, 9990.0, 9990.0) and g.z.shape == (667, 667)
    assert g.datum[333, 333] == pytest.approx(-30.0)  # the origin 30 m above sea level
    check_ground(g, dted, near=5000.0, tol=0.1)  # steep: 1e-3 pixel of warp tolerance


def test_the_cell_grows_to_keep_the_grid_at_2048(tmp_path: Path) -> None:
    data = np.tile(np.arange(3000, dtype=np.float32), (300, 1))  # 90 km by 9 km of 30 m cells
    g = el.load_ground(write_tif(tmp_path / "long.tif", data))
    assert g.cell > 30.0 and g.z.shape[1] - 1 <= 2048
    fx0, _, fx1, _ = el.footprint(tmp_path / "long.tif", g.origin)
    assert g.cell == pytest.approx((fx1 - fx0) / 2048)
    assert el.load_ground(tmp_path / "long.tif", extent=1000).cell == 30.0


def test_an_extent_is_moved_inside_the_footprint() -> None:
    # the default battlefield: the NPS lies 1.1 km inside its south-west corner
    g = el.load_ground(el.DEFAULT_DEM, origin=NPS, extent=8000)
    assert g.box == (-1120.0, -1120.0, 6880.0, 6880.0) and g.z.shape == (101, 101)
    g = el.load_ground(el.DEFAULT_DEM, origin=NPS, extent=4000, cell=100)
    assert g.box == (-1100.0, -1100.0, 2900.0, 2900.0)


# --- the default battlefield ----------------------------------------------------------------------


def test_the_default_dem_is_shipped_and_covers_the_battlefield(monterey: Path) -> None:
    assert el.DEFAULT_DEM.is_file() and el.DEFAULT_DEM.stat().st_size < 1_000_000
    i = el.info(el.DEFAULT_DEM)
    assert i.cell == (80.0, 80.0) and i.dtype == "int16" and i.nodata_fraction == 0.0
    x0, y0, x1, y1 = el.footprint(el.DEFAULT_DEM, NPS)
    assert x0 <= -1000 and y0 <= -1000 and x1 >= 11_000 and y1 >= 11_000
    with rasterio.open(el.DEFAULT_DEM) as ds:
        assert ds.crs == rasterio.open(monterey).crs and ds.profile["compress"] == "deflate"
    # the same heights as the source it was cut from, and Fort Ord's hills 10 km north-east
    g = el.load_ground(el.DEFAULT_DEM, origin=NPS)
    assert g.box[0] <= -1000 and g.box[2] >= 11_000
    rng = np.random.default_rng(3)
    lats = rng.uniform(36.59, 36.69, 30)
    lons = rng.uniform(-121.88, -121.76, 30)
    ours = el.heights_at(el.DEFAULT_DEM, lats, lons)
    assert np.abs(ours - el.heights_at(monterey, lats, lons)).max() < 1e-9
    ord_hills = el.heights_at(el.DEFAULT_DEM, [36.655], [-121.77])[0]
    assert ord_hills > 50.0


# --- nodata ---------------------------------------------------------------------------------------


def test_nodata_holes_are_filled_and_counted(tmp_path: Path) -> None:
    yy, xx = np.mgrid[0:80, 0:80]
    plane = (100.0 + 0.5 * xx + 0.25 * yy).astype(np.float32)
    data = plane.copy()
    data[30:40, 30:40] = -9999.0  # a 10 x 10 hole in the middle
    data[5, 60] = -9999.0
    p = write_tif(tmp_path / "holes.tif", data, nodata=-9999.0)
    assert el.info(p).nodata_fraction == pytest.approx(101 / 6400)
    g = el.load_ground(p, cell=30)
    assert np.isfinite(g.z).all() and "FillNodata" in g.fill
    # a 300 m hole in a 2.4 km square: a little under 101 / 6400 of the nodes (the box is smaller)
    assert 0.010 < g.nodata_fraction < 0.025
    h = g.z - g.datum
    assert h.min() > 100.0 - 1.0 and h.max() < 100.0 + 0.5 * 80 + 0.25 * 80 + 1.0  # no -9999
    # inverse distance weighting inside the hole: between the values around it
    ny, nx = h.shape
    mid = float(h[ny // 2, nx // 2])
    assert plane[29:41, 29:41].min() - 1 < mid < plane[29:41, 29:41].max() + 1


def test_nan_nodata_is_nodata_too(tmp_path: Path) -> None:
    data = np.full((20, 20), 50.0, np.float32)
    data[3:6, 3:6] = np.nan
    p = write_tif(tmp_path / "nan.tif", data)
    assert el.info(p).nodata_fraction == pytest.approx(9 / 400)
    g = el.load_ground(p)
    assert np.allclose(g.z - g.datum, 50.0, atol=1e-3)


def test_a_dem_of_nodata_only_is_refused(tmp_path: Path) -> None:
    p = write_tif(tmp_path / "void.tif", np.full((20, 20), -32768, np.int16), nodata=-32768)
    with pytest.raises(UserError, match="void.tif: no elevation data"):
        el.load_ground(p)
    with pytest.raises(UserError, match="no elevation data there"):
        el.heights_at(p, *centre_of(p))


def centre_of(p: Path) -> tuple[list[float], list[float]]:
    with rasterio.open(p) as ds:
        lats, lons = centre_latlon(ds, ds.height // 2, ds.width // 2)
    return [float(lats[0])], [float(lons[0])]


# --- mistakes ------------------------------------------------------------------------------------


def test_a_raster_without_a_crs_is_refused(tmp_path: Path) -> None:
    p = write_tif(tmp_path / "nocrs.tif", np.zeros((10, 10), np.float32), crs=None)
    for call in (el.info, lambda q: el.load_ground(q), lambda q: el.footprint(q, NPS)):
        with pytest.raises(UserError, match=r"nocrs\.tif: has no coordinate reference system"):
            call(p)


def test_an_origin_outside_the_dem_is_refused(monterey: Path) -> None:
    with pytest.raises(UserError, match=r"origin \(40\.000000, -121\.875000\) is outside .*covers"):
        el.load_ground(monterey, origin=(40.0, -121.875, 0.0))
    with pytest.raises(UserError, match="origin"):
        el.load_ground(monterey, origin=("north", 1, 2))


def test_an_extent_larger_than_the_dem_says_what_it_covers() -> None:
    with pytest.raises(UserError, match=r"extent 20000 m is larger than .* 12304 m east-west"):
        el.load_ground(el.DEFAULT_DEM, origin=NPS, extent=20_000)
    with pytest.raises(UserError, match="extent -5"):
        el.load_ground(el.DEFAULT_DEM, origin=NPS, extent=-5)
    with pytest.raises(UserError, match="cell 50000 m is larger than the box"):
        el.load_ground(el.DEFAULT_DEM, origin=NPS, cell=50_000)
    with pytest.raises(UserError, match="nodes"):
        el.load_ground(el.DEFAULT_DEM, origin=NPS, cell=0.5)


def test_files_that_are_not_elevation_rasters(tmp_path: Path) -> None:
    text = tmp_path / "notes.txt"
    text.write_text("not a raster\n" * 10)
    bad = tmp_path / "broken.tif"
    bad.write_bytes(b"II*\x00" + bytes(200))
    cases = [
        (text, r"notes\.txt: not an elevation raster GDAL can read"),
        (bad, r"broken\.tif: not an elevation raster GDAL can read"),
        (tmp_path / "none.tif", r"none\.tif: no such file"),
        (tmp_path, "is a folder"),
    ]
    for path, pattern in cases:
        for call in (el.info, el.load_ground, lambda q: el.heights_at(q, [36.6], [-121.9])):
            with pytest.raises(UserError, match=pattern) as exc:
                call(path)
            assert "\n" not in str(exc.value)


def test_an_unreadable_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    p = write_tif(tmp_path / "secret.tif", np.zeros((10, 10), np.float32))
    p.chmod(0)
    if hasattr(os, "geteuid") and os.geteuid() == 0:  # root reads anything: refuse as chmod would

        def refuse(*args: Any, **kw: Any) -> Any:
            raise PermissionError(13, "Permission denied", str(p))

        monkeypatch.setattr(el, "open", refuse, raising=False)
    try:
        with pytest.raises(UserError, match=r"secret\.tif: cannot read \(Permission denied\)"):
            el.info(p)
    finally:
        p.chmod(0o644)


def test_without_rasterio_the_extra_is_named(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in [m for m in sys.modules if m == "rasterio" or m.startswith("rasterio.")]:
        monkeypatch.setitem(sys.modules, name, None)
    with pytest.raises(UserError, match=r"pip install 'dynfx\[terrain\]'"):
        el.info(el.DEFAULT_DEM)


def test_rasterio_is_imported_lazily() -> None:
    tree = ast.parse(Path(el.__file__).read_text())
    top = [n for n in tree.body if isinstance(n, ast.Import | ast.ImportFrom)]
    names = [a.name for n in top if isinstance(n, ast.Import) for a in n.names]
    names += [n.module or "" for n in top if isinstance(n, ast.ImportFrom)]
    assert not [n for n in names if n.split(".")[0] == "rasterio"], names


def test_the_ground_makes_a_height_field(monterey: Path) -> None:
    pytest.importorskip("dynfx.terrain.heightfield")
    g = el.load_ground(el.DEFAULT_DEM, origin=NPS, extent=4000)
    hf = g.heightfield()
    assert hf.bounds == pytest.approx(g.box)
    assert float(hf.elevation(0.0, 0.0)) == pytest.approx(
        el.heights_at(monterey, [NPS[0]], [NPS[1]])[0], abs=0.05
    )
    assert float(hf.height(0.0, 0.0)) == pytest.approx(float(hf.elevation(0.0, 0.0)), abs=1e-3)
    assert math.isclose(
        float(hf.height(1500.0, 1500.0) - hf.elevation(1500.0, 1500.0)),
        float(-(1500**2) / 6_372_000),
        abs_tol=0.05,
    )
