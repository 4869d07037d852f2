"""`dynfx terrain ACTION`: the recorded terrain database and elevation files.

- ``dump --db PATH``: the recorded host matrix as JSON (the thesis's printMatrix);
- ``pcap --db PATH -o PCAP``: the recorded PDU log as a pcap file;
- ``info FILE [--json]``: what an elevation file (GeoTIFF, DTED ...) holds: CRS, lat/lon bounds,
  size, cell size, elevation range, nodata;
- ``height FILE LAT LON [LAT LON ...] [--json]``: the file's elevation at points, bilinear, one
  value in metres per line.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

HELP = (
    "the recorded host matrix as JSON (dump) or PDU log as pcap (pcap); "
    "an elevation file's extent (info) and heights (height)"
)


class _Pairs(argparse.Action):
    """LAT LON [LAT LON ...]: an even number of numbers, or argparse's usage error."""

    def __call__(
        self,
        parser: argparse.ArgumentParser,
        namespace: argparse.Namespace,
        values: str | Sequence[Any] | None,
        option_string: str | None = None,
    ) -> None:
        vals = list(values) if isinstance(values, Sequence) else []
        if len(vals) % 2:
            parser.error(f"LAT LON: expected pairs of coordinates, got {len(vals)} numbers")
        setattr(namespace, self.dest, [(vals[k], vals[k + 1]) for k in range(0, len(vals), 2)])


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    d = sub.add_parser("dump", help="print the recorded host matrix as JSON")
    d.add_argument("--db", type=Path, required=True, metavar="PATH")
    p = sub.add_parser("pcap", help="write the recorded PDU log as a pcap file")
    p.add_argument("--db", type=Path, required=True, metavar="PATH")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="PCAP")
    i = sub.add_parser("info", help="what an elevation file holds (CRS, bounds, cells, heights)")
    i.add_argument("file", type=Path, metavar="FILE", help="GeoTIFF, DTED or any GDAL raster")
    i.add_argument("--json", action="store_true", help="one JSON document")
    h = sub.add_parser("height", help="an elevation file's heights at points (metres)")
    h.add_argument("file", type=Path, metavar="FILE", help="GeoTIFF, DTED or any GDAL raster")
    h.add_argument(
        "points",
        nargs="+",
        type=float,
        action=_Pairs,
        metavar="LAT LON",
        help="degrees north and east (west negative), pairs",
    )
    h.add_argument("--json", action="store_true", help="one JSON document")


def run(args: argparse.Namespace) -> int:
    from dynfx.errors import UserError

    if args.action == "info":
        return _info(args)
    if args.action == "height":
        return _height(args)

    from dynfx.terrain.recorder import export_pcap, read_matrix

    if args.action == "dump":
        json.dump(read_matrix(args.db).to_json(), sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    try:
        with open(args.output, "wb") as fh:
            n = export_pcap(args.db, fh)
    except OSError as exc:
        raise UserError(f"-o {args.output}: cannot write ({exc.strerror})") from None
    print(f"{n} datagrams written to {args.output}", file=sys.stderr)
    return 0


def _info(args: argparse.Namespace) -> int:
    from dynfx.terrain.elevation import info

    i = info(args.file)
    if args.json:
        json.dump(i.to_json(), sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    w, s, e, n = i.bounds
    lo = "-" if i.elevation_min is None else f"{i.elevation_min:g}"
    hi = "-" if i.elevation_max is None else f"{i.elevation_max:g}"
    nodata = "none" if i.nodata is None else f"{i.nodata:g}"
    rows = [
        ("file", i.path),
        ("driver", i.driver),
        ("CRS", i.crs_name),
        ("bounds", f"lat {s:.5f} .. {n:.5f}, lon {w:.5f} .. {e:.5f}"),
        ("size", f"{i.width} x {i.height} cells, {i.dtype}"),
        (
            "cell",
            f"{i.cell[0]:.6g} x {i.cell[1]:.6g} {i.cell_units}"
            f" (about {i.cell_m[0]:.1f} x {i.cell_m[1]:.1f} m)",
        ),
        ("elevation", f"{lo} .. {hi} m"),
        ("nodata", f"{nodata}, {100.0 * i.nodata_fraction:.2f} % of the cells"),
    ]
    for k, v in rows:
        print(f"{k:<10} {v}")
    return 0


def _height(args: argparse.Namespace) -> int:
    from dynfx.terrain.elevation import heights_at

    lats = [p[0] for p in args.points]
    lons = [p[1] for p in args.points]
    z = heights_at(args.file, lats, lons)
    if args.json:
        doc = {
            "file": str(args.file),
            "points": [
                {"lat": la, "lon": lo, "height_m": float(v)}
                for la, lo, v in zip(lats, lons, z, strict=True)
            ],
        }
        json.dump(doc, sys.stdout, indent=1)
        sys.stdout.write("\n")
        return 0
    for v in z:
        print(f"{v:.2f}")
    return 0
