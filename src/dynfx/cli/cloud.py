"""``dynfx cloud puffs FILE``: a designed cloud's puff centres and sizes as JSON, for other simulators.

``dynfx cloud preset NAME -o FILE [--seed N]`` writes a natural-cloud preset (cumulus humilis,
cumulus congestus, stratocumulus, a fair-weather field; :mod:`dynfx.clouds.presets`) as a cloud
file that the modeler, ``dynfx winds -r`` and ``dynfx exercise --cloud-file`` read.

``dynfx cloud texture [PATH]`` (hidden, for maintainers) rewrites the generated puff texture, by
default the PNG the viewers ship (``src/dynfx/viewer/assets/puff.png``)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from dynfx.clouds.cloudfile import load
from dynfx.clouds.distributions import puff_spacing
from dynfx.errors import UserError

HELP = "a designed cloud's puffs as JSON (cloud puffs FILE); natural presets (cloud preset NAME -o FILE)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    p = sub.add_parser(
        "puffs", help="print the puff centres (metres, from the cloud's centre) and sizes"
    )
    p.add_argument("file", metavar="FILE", help="a cloud file written by the Cloud Modeler")
    p.add_argument("--indent", type=int, default=None, help="pretty-print with this indent")
    from dynfx.clouds.presets import NAMES, SUMMARY

    q = sub.add_parser(
        "preset",
        help="write a natural cloud as a cloud file: " + ", ".join(NAMES),
        description="; ".join(f"{n}: {SUMMARY[n]}" for n in NAMES),
    )
    q.add_argument("name", choices=NAMES, metavar="NAME", help=", ".join(NAMES))
    q.add_argument("-o", "--out", type=Path, required=True, metavar="FILE", help="write it here")
    q.add_argument(
        "--seed", type=int, default=0, metavar="N", help="which cloud of its kind (default 0)"
    )
    t = sub.add_parser("texture")  # no help text: hidden from the listing
    t.add_argument("path", type=Path, nargs="?", default=None, metavar="PATH")


def run(args: argparse.Namespace) -> int:
    if args.action == "texture":
        return _texture(args.path)
    if args.action == "preset":
        return _preset(args.name, args.out, args.seed)
    design = load(args.file)
    centres, sizes = design.puffs()
    doc = {
        "file": str(args.file),
        "puff_count": design.puff_count,
        "distribution": design.distribution.value,
        "rows": design.rows,
        "depth": design.depth,
        "seed": design.seed,
        "form": design.form,
        "units": "metres; centres relative to the cloud's centre, X right, Y depth, Z up; size = radius",
        "spacing": puff_spacing(design.scale),
        "material": {
            "ambient": list(design.material.ambient),
            "diffuse": list(design.material.diffuse),
            "alpha": design.material.alpha,
        },
        "puffs": [
            {"center": [round(float(c), 6) for c in centre], "size": float(size)}
            for centre, size in zip(centres, sizes, strict=True)
        ],
    }
    json.dump(doc, sys.stdout, indent=args.indent)
    sys.stdout.write("\n")
    return 0


def _preset(name: str, out: Path, seed: int) -> int:
    from dynfx.clouds.cloudfile import MAX_SEED, save
    from dynfx.clouds.presets import preset

    if not 0 <= seed <= MAX_SEED:
        raise UserError(f"--seed must be 0..{MAX_SEED}, got {seed}")
    if out.is_dir():
        raise UserError(f"-o {out}: is a folder, expected a cloud file name")
    try:
        written = save(preset(name, seed), out)
    except OSError as exc:
        raise UserError(f"-o {out}: cannot write ({exc.strerror})") from None
    print(written)
    return 0


def _texture(path: Path | None) -> int:
    from dynfx.clouds.texture import puff_texture, write_png

    if path is None:
        import dynfx

        path = Path(dynfx.__file__).resolve().parent / "viewer" / "assets" / "puff.png"
    if path.is_dir():
        raise UserError(f"{path}: is a folder, expected a PNG file name")
    try:
        written = write_png(puff_texture(), path)
    except OSError as exc:
        raise UserError(f"{path}: cannot write ({exc.strerror})") from None
    print(written)
    return 0
