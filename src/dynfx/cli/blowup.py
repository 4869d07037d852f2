"""`dynfx blowup -p X Y Z -f MODEL [-p X Y Z -f MODEL ...]`: the explosions test harness."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from dynfx.errors import UserError

HELP = "shoot models and watch them explode (the thesis's explosions test harness)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from dynfx.viewer.shell import add_viewer_arguments

    parser.add_argument(
        "-p",
        dest="positions",
        action="append",
        nargs=3,
        type=float,
        metavar=("X", "Y", "Z"),
        help="where the next model stands (the eye starts at 0,0,0 looking along +y)",
    )
    parser.add_argument(
        "-f",
        dest="models",
        action="append",
        metavar="MODEL",
        help="model file: OpenFlight .flt, egg, bam, glTF or OBJ (or a name on Panda3D's model path)",
    )
    parser.add_argument(
        "--motion",
        choices=("physical", "thesis"),
        default="physical",
        help="physical (default: blast impulse, drag, ground, rest) or the thesis's equations",
    )
    parser.add_argument(
        "--triangles",
        action="store_true",
        help="explode the triangles Panda3D draws (default: egg/flt/obj polygons, quads kept)",
    )
    parser.add_argument(
        "--shadows",
        action="store_true",
        help="the sun casts shadows (a shadow map; per-pixel light, slower)",
    )
    parser.add_argument(
        "--no-effects",
        action="store_true",
        help="fragments only: no flash, fireball, smoke, dust or scorch mark",
    )
    parser.add_argument(
        "--dump-fragments",
        type=Path,
        metavar="PATH.npz",
        help="write every fragment's corner positions at the end (NumPy .npz)",
    )
    from dynfx.cli._common import FLAT, add_world_arguments

    add_world_arguments(parser, default=FLAT)
    add_viewer_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from dynfx.cli._common import world_from_args
    from dynfx.viewer.shell import options_from_args

    positions = args.positions or []
    models = args.models or []
    if not models:
        raise UserError("-f MODEL is required (with -p X Y Z before it)")
    if len(positions) != len(models):
        raise UserError(
            f"-p X Y Z and -f MODEL come in pairs: got {len(positions)} positions and {len(models)} models"
        )
    world = world_from_args(args)  # -p X Y: on this ground, Z above it (flat: Z is the height)
    options = options_from_args(args)
    from dynfx.viewer.blowup import BlowupTool
    from dynfx.viewer.models import load_explodable
    from dynfx.viewer.shell import run_tool

    def warn(text: str) -> None:
        print(f"dynfx blowup: warning: {text}", file=sys.stderr)

    loaded = [
        (m, load_explodable(m, on_warning=warn, keep_quads=not args.triangles), (p[0], p[1], p[2]))
        for m, p in zip(models, positions, strict=True)
    ]
    tool = BlowupTool(
        loaded,
        motion=args.motion,
        dump_fragments=args.dump_fragments,
        world=world,
        shadows=args.shadows,
        effects=not args.no_effects,
    )
    status = run_tool(tool, options)
    for event in tool.events:
        print(f"blowup: {event}")
    return status
