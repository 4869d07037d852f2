"""``dynfx cloudmodeler -w FILE``: design a cloud interactively; ``w`` writes FILE (appendix A)."""

from __future__ import annotations

import argparse
from pathlib import Path

from dynfx.errors import UserError

HELP = "design a cloud from puffs (keys of the thesis's appendix A); w writes FILE"


def _eye(text: str) -> tuple[float, float, float, float, float]:
    try:
        parts = [float(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected X,Y,Z,HEADING,PITCH numbers, got {text!r}"
        ) from None
    if len(parts) == 3:
        parts += [0.0, 0.0]
    if len(parts) != 5:
        raise argparse.ArgumentTypeError(f"expected X,Y,Z[,HEADING,PITCH], got {text!r}")
    return parts[0], parts[1], parts[2], parts[3], parts[4]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from dynfx.viewer.shell import add_viewer_arguments

    parser.add_argument(
        "-w",
        "--write",
        dest="file",
        type=Path,
        required=True,
        metavar="FILE",
        help="the cloud file that w writes (an existing valid one is loaded first)",
    )
    parser.add_argument(
        "--new", action="store_true", help="start from the default cloud even if FILE exists"
    )
    from dynfx.clouds.presets import NAMES

    parser.add_argument(
        "--preset",
        choices=NAMES,
        metavar="NAME",
        help="start from a natural cloud even if FILE exists: " + ", ".join(NAMES),
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        metavar="N",
        help="with --preset: which cloud of its kind (default 0)",
    )
    parser.add_argument(
        "--eye",
        type=_eye,
        metavar="X,Y,Z[,H,P]",
        help="start the eye here (metres; heading and pitch in degrees)",
    )
    parser.add_argument(
        "--panel", choices=("on", "off"), help="show the mouse panel (default: on in a window)"
    )
    parser.add_argument(
        "--cloud-resolution",
        type=float,
        default=0.5,
        metavar="R",
        help="draw the puffs at R times the window's resolution, 0.05..1"
        " (default 0.5: a quarter of the pixels, the same picture)",
    )
    add_viewer_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from dynfx.clouds.cloudfile import load
    from dynfx.viewer.cloudmodeler import CloudModelerTool
    from dynfx.viewer.eye import EyeState
    from dynfx.viewer.shell import options_from_args, run_tool

    path: Path = args.file
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise UserError(f"-w {path}: folder {folder} does not exist")
    if path.is_dir():
        raise UserError(f"-w {path}: is a folder, expected a cloud file name")
    design = None
    if args.preset is not None:
        from dynfx.clouds.cloudfile import MAX_SEED
        from dynfx.clouds.presets import preset

        if not 0 <= args.seed <= MAX_SEED:
            raise UserError(f"--seed must be 0..{MAX_SEED}, got {args.seed}")
        design = preset(args.preset, args.seed)
    elif path.exists() and not args.new:
        try:
            design = load(path)
        except UserError as exc:
            raise UserError(
                f"{exc} (fix it, move it away, or pass --new to start afresh)"
            ) from None
    eye = None
    if args.eye is not None:
        x, y, z, h, p = args.eye
        eye = EyeState(pos=(x, y, z), heading=h, pitch=p)
    panel = None if args.panel is None else args.panel == "on"
    if not 0.05 <= args.cloud_resolution <= 1.0:
        raise UserError(f"--cloud-resolution must be 0.05..1, got {args.cloud_resolution:g}")
    tool = CloudModelerTool(path, design, eye=eye, panel=panel, resolution=args.cloud_resolution)
    return run_tool(tool, options_from_args(args))
