"""The map of the ground for the 2D grid views: hillshade, elevation tints and contours (numpy).

:func:`relief_image` renders a :class:`~dynfx.terrain.heightfield.HeightField`'s base grid into an
RGB image (rows from south to north, as a texture's RAM image wants them): the classic Lambertian
hillshade (light from the north-west, azimuth 315 degrees, 45 degrees up; the relief exaggerated
twice) computed on the base grid and mixed with an elevation tint, the sea (elevation below zero)
in blues by depth, the coast, and contour lines at an interval chosen from the relief
(:func:`contour_interval`), every fifth one darker. Contours are drawn raster-wise: a pixel is on
a line where the contour band changes between it and its neighbour to the east or north, which
gives one-pixel lines at any interval without a marching-squares pass.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from dynfx.terrain.heightfield import HeightField

F64 = npt.NDArray[np.float64]
U8 = npt.NDArray[np.uint8]

#: intervals (metres) a map's contours may have; the one giving 8 to 25 lines over the relief wins
INTERVALS = (1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 1000.0)
#: most pixels along the image's longer side
MAX_PIXELS = 1024
#: the map's vertical exaggeration of the shading (a few hundred metres over 10 km shade faintly)
EXAGGERATION = 2.0

# elevation tints (m above the datum, RGB): muted so that the icons stand out on them
_TINTS = (
    (0.0, (0.30, 0.38, 0.22)),
    (100.0, (0.34, 0.42, 0.24)),
    (300.0, (0.45, 0.44, 0.28)),
    (700.0, (0.50, 0.42, 0.32)),
    (1500.0, (0.58, 0.55, 0.52)),
    (3000.0, (0.80, 0.80, 0.82)),
)
_SHALLOW = (0.20, 0.34, 0.46)
_DEEP = (0.06, 0.13, 0.26)
_CONTOUR = (0.16, 0.12, 0.07)
_COAST = (0.08, 0.12, 0.20)


def hillshade(
    z: npt.ArrayLike,
    cell: float,
    azimuth: float = 315.0,
    altitude: float = 45.0,
    exaggeration: float = 1.0,
) -> F64:
    """Lambertian shade in [0, 1] of a height grid (rows run north) lit from ``azimuth`` degrees
    (clockwise from north) and ``altitude`` degrees above the horizon, heights multiplied by
    ``exaggeration``; flat ground is ``sin(altitude)``."""
    za = np.asarray(z, np.float64) * exaggeration
    dzdy, dzdx = np.gradient(za, cell)
    az, alt = math.radians(azimuth), math.radians(altitude)
    light = (math.sin(az) * math.cos(alt), math.cos(az) * math.cos(alt), math.sin(alt))
    norm = np.sqrt(dzdx * dzdx + dzdy * dzdy + 1.0)
    out: F64 = np.clip((-dzdx * light[0] - dzdy * light[1] + light[2]) / norm, 0.0, 1.0)
    return out


def contour_interval(elevation: npt.ArrayLike) -> float:
    """A round interval giving 8 to 25 contour lines over the relief (the nearest to 12)."""
    e = np.asarray(elevation, np.float64)
    relief = float(e.max() - e.min()) if e.size else 0.0
    if relief <= 0.0:
        return INTERVALS[0]
    return min(INTERVALS, key=lambda step: abs(math.log(relief / step / 12.0)))


def _upsample(grid: F64, factor: int) -> F64:
    """Bilinear resampling of a node grid to ``(n - 1) * factor + 1`` samples along each axis."""
    ny, nx = grid.shape
    fy = np.linspace(0.0, ny - 1, (ny - 1) * factor + 1)
    fx = np.linspace(0.0, nx - 1, (nx - 1) * factor + 1)
    j = np.minimum(fy.astype(np.intp), ny - 2)
    i = np.minimum(fx.astype(np.intp), nx - 2)
    v = (fy - j)[:, None]
    u = (fx - i)[None, :]
    g00, g10 = grid[np.ix_(j, i)], grid[np.ix_(j, i + 1)]
    g01, g11 = grid[np.ix_(j + 1, i)], grid[np.ix_(j + 1, i + 1)]
    out: F64 = (g00 * (1 - u) + g10 * u) * (1 - v) + (g01 * (1 - u) + g11 * u) * v
    return out


def tint(elevation: F64) -> F64:
    """Elevation tints (..., 3) of land."""
    xs = np.array([t[0] for t in _TINTS])
    cs = np.array([t[1] for t in _TINTS])
    out: F64 = np.stack([np.interp(elevation, xs, cs[:, k]) for k in range(3)], axis=-1)
    return out


def relief_image(ground: HeightField, max_pixels: int = MAX_PIXELS) -> tuple[U8, float]:
    """The map (h, w, 3) uint8, rows south to north, and its contour interval (metres)."""
    z = ground.z.astype(np.float64)
    elev = z - ground.datum.astype(np.float64)
    factor = max(1, min(8, max_pixels // max(ground.nx, ground.ny)))
    e = _upsample(elev, factor)
    shade = _upsample(hillshade(z, ground.cell, exaggeration=EXAGGERATION), factor)
    flat = math.sin(math.radians(45.0))
    lift = np.clip(0.35 + 0.65 * shade / flat, 0.0, 1.35)[..., None]
    land = np.clip(tint(np.maximum(e, 0.0)) * lift, 0.0, 1.0)
    depth = np.clip(-e / 50.0, 0.0, 1.0)[..., None]
    sea = np.asarray(_SHALLOW) + (np.asarray(_DEEP) - np.asarray(_SHALLOW)) * depth
    wet = (e < 0.0)[..., None]
    rgb = np.where(wet, sea, land)
    step = contour_interval(elev)
    band = np.floor(e / step).astype(np.int64)
    edge = np.zeros(band.shape, bool)
    east = band[:, 1:] != band[:, :-1]
    north = band[1:, :] != band[:-1, :]
    edge[:, 1:] |= east
    edge[1:, :] |= north
    index = np.zeros(band.shape, bool)  # every fifth line, by the upper band of the two
    index[:, 1:] |= east & (np.maximum(band[:, 1:], band[:, :-1]) % 5 == 0)
    index[1:, :] |= north & (np.maximum(band[1:, :], band[:-1, :]) % 5 == 0)
    coast = np.zeros(band.shape, bool)
    sign = e < 0.0
    coast[:, 1:] |= sign[:, 1:] != sign[:, :-1]
    coast[1:, :] |= sign[1:, :] != sign[:-1, :]
    line = (edge & ~wet[..., 0])[..., None]
    rgb = np.where(line, rgb + (np.asarray(_CONTOUR) - rgb) * 0.45, rgb)
    rgb = np.where(index[..., None] & line, rgb + (np.asarray(_CONTOUR) - rgb) * 0.6, rgb)
    rgb = np.where(coast[..., None], np.asarray(_COAST), rgb)
    out: U8 = np.ascontiguousarray(np.rint(rgb * 255.0).clip(0, 255).astype(np.uint8))
    return out, step


__all__ = ["INTERVALS", "contour_interval", "hillshade", "relief_image", "tint"]
