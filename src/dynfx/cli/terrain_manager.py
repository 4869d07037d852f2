"""`dynfx terrain-manager`: owns the terrain, turns detonations into craters, answers requests."""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path
from typing import Any

HELP = "the terrain manager: owns the terrain state, answers Request ID / Request Object"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from dynfx.cli._common import (
        add_grid_view_arguments,
        add_simulation_address,
        add_transport_arguments,
        add_world_arguments,
    )

    add_simulation_address(parser)
    parser.add_argument(
        "--hosts", type=Path, metavar="FILE", help="host file: 'SITE HOST [ADDR:PORT]' lines"
    )
    parser.add_argument("--db", type=Path, metavar="PATH", help="recorder database (SQLite, WAL)")
    parser.add_argument("--damage", type=Path, metavar="FILE", help="extra damage rules (JSON)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the test objects (key a)")
    parser.add_argument(
        "--point-objects",
        action="store_true",
        help="announce craters as DIS 7 Point Object State PDUs too (for other simulators)",
    )
    add_transport_arguments(parser)
    add_world_arguments(parser)
    add_grid_view_arguments(parser)
    # dynfx exercise's faults where the terrain manager receives, and its status file (hidden)
    hidden = argparse.SUPPRESS
    parser.add_argument("--loss", type=float, default=0.0, help=hidden)
    parser.add_argument("--duplication", type=float, default=0.0, help=hidden)
    parser.add_argument("--reorder", type=float, default=0.0, help=hidden)
    parser.add_argument("--fault-seed", type=int, default=0, help=hidden)
    parser.add_argument("--partition", metavar="START:SECONDS", help=hidden)
    parser.add_argument("--status", type=Path, metavar="PATH", help=hidden)


def _faults(args: argparse.Namespace) -> tuple[Any, tuple[float, float] | None]:
    """The receive-side fault spec and the partition window (seconds since the exercise's start)
    of the hidden fault options; a bad one is one UserError line."""
    from dynfx.errors import UserError
    from dynfx.exercise.plan import REORDER_DELAY_S
    from dynfx.netsim.faults import FaultSpec

    for flag in ("loss", "duplication", "reorder"):
        v = getattr(args, flag)
        if not 0.0 <= v < 1.0:
            raise UserError(f"--{flag} must be a fraction in [0, 1), got {v:g}")
    spec = FaultSpec(
        loss=args.loss,
        duplicate=args.duplication,
        reorder=args.reorder,
        reorder_delay=REORDER_DELAY_S,
        seed=args.fault_seed,
    )
    window = None
    if args.partition is not None:
        try:
            start, seconds = (float(v) for v in args.partition.split(":"))
        except ValueError:
            raise UserError(
                f"--partition {args.partition!r}: expected START:SECONDS such as 10:5"
            ) from None
        if not (start >= 0 and seconds > 0):
            raise UserError(f"--partition {args.partition}: START >= 0 and SECONDS > 0")
        window = (start, start + seconds)
    if args.status is not None and not args.status.parent.is_dir():
        raise UserError(f"--status {args.status}: folder {args.status.parent} does not exist")
    return spec, window


def run(args: argparse.Namespace) -> int:
    from dynfx.cli._common import (
        check_common,
        check_simulation_address,
        run_engine,
        transport_from_args,
        world_from_args,
    )
    from dynfx.errors import UserError
    from dynfx.exercise.convergence import StatusReporter, StatusTracker
    from dynfx.net.faulty import FaultyTransport
    from dynfx.net.udp import UdpTransport
    from dynfx.netsim.faults import FaultInjector
    from dynfx.terrain.damage import DamageTable
    from dynfx.terrain.hostfile import read_host_file
    from dynfx.terrain.manager import ManagerConfig, TerrainManager
    from dynfx.terrain.recorder import Recorder

    check_common(args)
    check_simulation_address(args)
    spec, window = _faults(args)
    world = args.world = world_from_args(args)  # a bad DEM fails here, before a socket or file
    hosts, host_peers = read_host_file(args.hosts) if args.hosts else ([], [])
    tcfg = transport_from_args(args, host_peers)
    damage = DamageTable.load(args.damage) if args.damage else None
    config = ManagerConfig(
        args.site,
        args.host,
        exercise_id=args.exercise,
        protocol_version=args.protocol_version,
        hosts=tuple(hosts),
        max_datagram=args.max_datagram,
        seed=args.seed,
        point_objects=args.point_objects,
    )
    udp = UdpTransport(tcfg)  # a port in use fails here, before the database is touched
    try:
        recorder = Recorder(args.db) if args.db else None
    except UserError:
        udp.close()
        raise
    # the exercise's start on the wall clock (its status times and the partition count from it)
    t0 = float(os.environ.get("DYNFX_EXERCISE_T0", time.time()))

    def since_start() -> float:
        return time.time() - t0

    transport: Any = udp
    if not spec.clean or window is not None:
        cut = None if window is None else (lambda: window[0] <= since_start() < window[1])
        transport = FaultyTransport(udp, FaultInjector(spec), time.monotonic, cut=cut)
    engine = TerrainManager(
        config,
        wall=time.time,
        recorder=recorder,
        damage=damage,
        frame=world.frame,
        ground=world.ground,
    )

    driven: Any = engine
    tracker = None
    if args.status is not None:  # a restart that loaded records counts as a change
        tracker = StatusTracker(
            "terrain-manager", engine.matrix, since_start, changed_at_start=True, pid=os.getpid()
        )
        driven = StatusReporter(engine, tracker, args.status)

    def summary() -> dict[str, Any]:
        return {
            "role": "terrain-manager",
            "host": [args.site, args.host],
            "address": list(transport.local),
            "records": len(engine.matrix),
            "craters": engine.craters,
            "digest": engine.matrix.digest(),
            "heightfield_digest": world.ground.digest(),
            "world": world.to_json(),
            "stats": engine.stats.to_json(),
            "faults": transport.fault_counts() if isinstance(transport, FaultyTransport) else {},
            "last_change_s": None if tracker is None else tracker.last_change,
        }

    return run_engine(driven, transport, args, title="Terrain Manager", summary=summary)
