"""`dynfx winds -r FILE`: clouds of FILE drift through the wind world (thesis appendix B).

With ``--headless`` nothing is drawn: the population is stepped for ``--duration`` seconds and
every cloud at every step can be written to ``--trace PATH.csv``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from dynfx.errors import UserError

if TYPE_CHECKING:
    from dynfx.clouds.cloudfile import CloudDesign
    from dynfx.winds.scenario import Scenario

HELP = (
    "clouds of a cloud file drift through the wind world (thesis's ten cells or a NetCDF/GRIB file)"
)


def _positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v > 0.0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def _non_negative(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v >= 0.0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a number >= 0, got {text!r}")
    return v


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "-r",
        dest="file",
        type=Path,
        required=True,
        metavar="FILE",
        help="cloud file written by the Cloud Modeler",
    )
    parser.add_argument(
        "--wind",
        type=Path,
        metavar="PATH",
        help="NetCDF or GRIB file with u/v winds (default: the thesis's ten cells)",
    )
    parser.add_argument(
        "--wind-scale",
        type=_positive,
        default=1.0,
        metavar="S",
        help="data metres per world metre (default 1)",
    )
    parser.add_argument(
        "--wind-origin",
        type=float,
        nargs=2,
        metavar=("X", "Y"),
        help="data coordinates (m) of the world's (0, 0) (default: world centre on the data's centre)",
    )
    parser.add_argument(
        "--seed",
        type=int,
        default=0,
        metavar="N",
        help="seed of cloud placement and respawns (default 0)",
    )
    parser.add_argument(
        "--lag",
        type=_positive,
        default=10.0,
        metavar="SECONDS",
        help="time constant of the change to a new cell's wind (default 10)",
    )
    parser.add_argument(
        "--at",
        type=float,
        nargs=3,
        action="append",
        default=[],
        metavar=("X", "Y", "Z"),
        help="place a cloud's middle puff here (repeatable; the rest are random)",
    )
    g = parser.add_argument_group("headless")
    g.add_argument("--headless", action="store_true", help="run the simulation without drawing")
    g.add_argument(
        "--duration", type=_non_negative, metavar="SECONDS", help="simulated seconds (headless)"
    )
    g.add_argument(
        "--dt",
        type=_positive,
        default=1.0 / 30.0,
        metavar="SECONDS",
        help="step (headless; default 1/30)",
    )
    g.add_argument(
        "--trace",
        type=Path,
        metavar="PATH.csv",
        help="write step,time,cloud,x,y,z,vx,vy,vz,cell per cloud per step",
    )
    from dynfx.cli._common import FLAT, add_world_arguments
    from dynfx.viewer.shell import add_viewer_arguments

    add_world_arguments(parser, default=FLAT)
    add_viewer_arguments(parser)


def build_scenario(args: argparse.Namespace) -> tuple[CloudDesign, Scenario]:
    """The cloud file, the wind field and the initial population the arguments ask for."""
    from dynfx.clouds import cloudfile
    from dynfx.winds.scenario import scenario_for

    design = cloudfile.load(args.file)
    field = None
    if args.wind is not None:
        from dynfx.winds.weather import WorldMapping, load_wind

        origin = tuple(args.wind_origin) if args.wind_origin else None
        field = load_wind(args.wind, mapping=WorldMapping(scale=args.wind_scale, origin=origin))
    try:
        scenario = scenario_for(
            design, field, seed=args.seed, lag=args.lag, at=[tuple(a) for a in args.at]
        )
    except ValueError as exc:
        raise UserError(f"--at: {exc}") from None
    return design, scenario


def _headless(args: argparse.Namespace) -> int:
    from dynfx.winds.trace import steps_for, write_trace

    if args.duration is None:
        raise UserError("--headless needs --duration SECONDS")
    if args.trace is not None and args.trace.suffix.lower() != ".csv":
        raise UserError(f"--trace {args.trace}: expected a .csv path")
    if args.trace is not None and not args.trace.parent.is_dir():
        raise UserError(f"--trace {args.trace}: folder {args.trace.parent} does not exist")
    _, sc = build_scenario(args)
    if args.trace is not None:
        summary = write_trace(args.trace, sc.params, sc.state, args.dt, args.duration)
        steps, respawns, end = summary.steps, summary.respawns, summary.end_time
    else:
        from dynfx.winds.population import run

        steps = steps_for(args.duration, args.dt)
        final = run(sc.params, sc.state, args.dt, steps)
        respawns, end = final.respawns, final.time
    print(
        json.dumps(
            {
                "clouds": sc.layout.clouds,
                "puffs_per_cloud": sc.layout.puffs_per_cloud,
                "default_cloud": sc.layout.default_used,
                "steps": steps,
                "time": round(end, 6),
                "respawns": respawns,
                "trace": str(args.trace) if args.trace else None,
            }
        ),
        file=sys.stdout,
    )
    return 0


def run(args: argparse.Namespace) -> int:
    from dynfx.cli._common import world_from_args

    world = world_from_args(args)  # clouds keep their heights above sea level over any ground
    if args.headless:
        return _headless(args)
    from dynfx.viewer.shell import options_from_args, run_tool
    from dynfx.viewer.winds import WindsTool

    design, sc = build_scenario(args)
    return run_tool(WindsTool(design, sc, world=world), options_from_args(args))
