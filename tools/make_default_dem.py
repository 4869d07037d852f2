"""Cut the default battlefield DEM that dynfx ships (src/dynfx/terrain/data/).

From the NOAA Monterey DEM in ../shared/data/terrain (see ../shared/data/README.md), a window of
whole 80 m cells in the file's own Lambert Conformal Conic grid (no resampling), int16, deflate,
covering the ENU box [-1000, 11000] x [-1000, 11000] m about the Naval Postgraduate School
(36.5967, -121.8750, 0) with a margin of two cells:

    .venv/bin/python tools/make_default_dem.py [SOURCE] [OUTPUT]
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import rasterio
import rasterio.warp
from rasterio.windows import Window

REPO = Path(__file__).resolve().parents[1]
SOURCE = REPO.parent / "shared" / "data" / "terrain" / "monterey_80m_lcc.tif"
OUTPUT = REPO / "src" / "dynfx" / "terrain" / "data" / "monterey_fort_ord_80m.tif"
ORIGIN = (36.5967, -121.8750, 0.0)
BOX = (-1000.0, -1000.0, 11000.0, 11000.0)  # x0, y0, x1, y1: ENU metres
MARGIN = 2  # cells beyond the box on every side


def main(argv: list[str]) -> int:
    source = Path(argv[0]) if argv else SOURCE
    output = Path(argv[1]) if len(argv) > 1 else OUTPUT
    lat, lon, _ = ORIGIN
    ortho = f"+proj=ortho +lat_0={lat} +lon_0={lon} +ellps=WGS84 +units=m +no_defs"
    x0, y0, x1, y1 = BOX
    t = np.linspace(0.0, 1.0, 101)
    xs = np.concatenate(
        [x0 + (x1 - x0) * t, np.full_like(t, x1), x1 - (x1 - x0) * t, np.full_like(t, x0)]
    )
    ys = np.concatenate(
        [np.full_like(t, y0), y0 + (y1 - y0) * t, np.full_like(t, y1), y1 - (y1 - y0) * t]
    )
    with rasterio.open(source) as src:
        sx, sy = rasterio.warp.transform(ortho, src.crs, xs, ys)
        cols, rows = ~src.transform * (np.asarray(sx), np.asarray(sy))
        left = max(math.floor(cols.min()) - MARGIN, 0)
        top = max(math.floor(rows.min()) - MARGIN, 0)
        right = min(math.ceil(cols.max()) + MARGIN, src.width)
        bottom = min(math.ceil(rows.max()) + MARGIN, src.height)
        win = Window(left, top, right - left, bottom - top)
        data = src.read(1, window=win)
        profile = src.profile.copy()
        profile.update(
            driver="GTiff",
            width=win.width,
            height=win.height,
            transform=src.window_transform(win),
            compress="deflate",
            predictor=2,
            zlevel=9,
            tiled=False,
            blockysize=16,
        )
    output.parent.mkdir(parents=True, exist_ok=True)
    with rasterio.open(output, "w", **profile) as dst:
        dst.write(data, 1)
        dst.update_tags(
            SOURCE="NOAA NCEI Monterey 1/3 arc-second MHW coastal DEM (2012), 80 m LCC resampling "
            "by hypertidy/cartilage d476cde; cut by dynfx tools/make_default_dem.py",
            ORIGIN=f"{lat} {lon}",
        )
    print(
        f"{output}: {win.width} x {win.height} cells (col {left}, row {top} of {source.name}), "
        f"{output.stat().st_size} bytes, heights {int(data.min())}..{int(data.max())} m, "
        f"nodata {int((data == src.nodata).sum())}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
