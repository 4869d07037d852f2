"""``dynfx exercise-host PLAN --index I --summary PATH [--status PATH] [--restarted]`` (hidden): one
player process of ``dynfx exercise``. The orchestrator starts it; it runs until SIGTERM or SIGINT,
rewriting its status file (what its terrain is, for the exercise's stopping rule) as it goes, then
writes its summary JSON. ``--restarted``: started again after it was killed."""

from __future__ import annotations

import argparse
import os
import signal
import time
from pathlib import Path

from dynfx.errors import UserError
from dynfx.exercise.plan import ExercisePlan

HELP = "one player process of dynfx exercise (internal: the exercise starts it)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("plan", type=Path, help="the exercise plan (plan.json)")
    parser.add_argument("--index", type=int, required=True, help="which player, from 0")
    parser.add_argument("--summary", type=Path, required=True, help="summary JSON written at exit")
    parser.add_argument(
        "--status",
        type=Path,
        help="status JSON rewritten every 0.25 s (the exercise's side channel)",
    )
    parser.add_argument("--restarted", action="store_true", help="started again after being killed")


def run(args: argparse.Namespace) -> int:
    from dynfx.cli._common import StopFlag, load_forms, write_json
    from dynfx.exercise.host import ExerciseHost

    for flag, path in (("--summary", args.summary), ("--status", args.status)):
        if path is not None and not path.parent.is_dir():
            raise UserError(f"{flag} {path}: folder {path.parent} does not exist")
    plan = ExercisePlan.load(args.plan)
    if not 0 <= args.index < plan.players:
        raise UserError(
            f"--index must be 0..{plan.players - 1} (the plan's players), got {args.index}"
        )
    # the exercise's start on the wall clock, shared by every process for the explosion times
    t0 = float(os.environ.get("DYNFX_EXERCISE_T0", time.time()))
    host = ExerciseHost(
        plan,
        "player",
        args.index,
        load_forms(plan),
        epoch=t0,
        restarted=args.restarted,
        status=args.status,
        pid=os.getpid(),
    )
    stop = StopFlag(signal.SIGTERM, signal.SIGINT)
    try:
        while not stop():
            host.pump(0.05)  # at the plan's duration it stops firing and settles
    finally:
        write_json(args.summary, host.summary())
        host.close()
    return 0
