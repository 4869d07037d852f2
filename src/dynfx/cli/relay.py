"""``dynfx relay`` (hidden): the fault-injecting UDP relay of :mod:`dynfx.net.relay`, for tests
and benchmarks that need loss, duplication and reordering between real processes.

    dynfx relay --listen 127.0.0.50:4000 --member 127.0.0.1:3000 \
        --member 127.0.0.2:3000 --loss 0.3 --duplicate 0.1 --reorder 0.2 --seed 7
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

HELP = "a fault-injecting UDP relay between real processes (internal: for tests and benchmarks)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--listen", required=True, metavar="ADDR:PORT")
    parser.add_argument("--member", action="append", default=[], metavar="ADDR:PORT")
    parser.add_argument("--loss", type=float, default=0.0)
    parser.add_argument("--duplicate", type=float, default=0.0)
    parser.add_argument("--reorder", type=float, default=0.0)
    parser.add_argument("--delay", type=float, default=0.0)
    parser.add_argument("--jitter", type=float, default=0.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--duration", type=float, default=None)
    parser.add_argument("--stats", type=Path, metavar="PATH", help="write counters as JSON at exit")


def run(args: argparse.Namespace) -> int:
    from dynfx.cli._common import StopFlag, write_json
    from dynfx.errors import UserError
    from dynfx.net.relay import Relay
    from dynfx.net.udp import parse_addr
    from dynfx.netsim.faults import FaultSpec

    for flag, v in (
        ("--loss", args.loss),
        ("--duplicate", args.duplicate),
        ("--reorder", args.reorder),
    ):
        if not 0.0 <= v <= 1.0:
            raise UserError(f"{flag} must be a probability 0..1, got {v:g}")
    for flag, v in (("--delay", args.delay), ("--jitter", args.jitter)):
        if not v >= 0.0:
            raise UserError(f"{flag} must be >= 0 seconds, got {v:g}")
    if args.duration is not None and not args.duration >= 0.0:
        raise UserError(f"--duration must be >= 0 seconds, got {args.duration:g}")
    if args.stats is not None and not args.stats.parent.is_dir():
        raise UserError(f"--stats {args.stats}: folder {args.stats.parent} does not exist")
    # checked above in the flags' own words, so FaultSpec's own check cannot fail here
    spec = FaultSpec(
        args.loss, args.duplicate, args.reorder, args.delay, args.jitter, seed=args.seed
    )
    relay = Relay(
        parse_addr(args.listen, "--listen"), [parse_addr(m, "--member") for m in args.member], spec
    )
    stop = StopFlag()
    end = None if args.duration is None else time.monotonic() + args.duration
    try:
        while not stop() and (end is None or time.monotonic() < end):
            relay.poll(0.05)
    except KeyboardInterrupt:
        pass
    finally:
        relay.transport.close()
    if args.stats:
        write_json(args.stats, relay.stats(), indent=None)  # one line, as it always was
    return 0
