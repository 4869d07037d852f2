"""`dynfx terrain-manager`: owns the terrain, turns detonations into craters, answers requests."""

from __future__ import annotations

import argparse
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


def run(args: argparse.Namespace) -> int:
    from dynfx.cli._common import (
        check_common,
        check_simulation_address,
        run_engine,
        transport_from_args,
        world_from_args,
    )
    from dynfx.errors import UserError
    from dynfx.net.udp import UdpTransport
    from dynfx.terrain.damage import DamageTable
    from dynfx.terrain.hostfile import read_host_file
    from dynfx.terrain.manager import ManagerConfig, TerrainManager
    from dynfx.terrain.recorder import Recorder

    check_common(args)
    check_simulation_address(args)
    world = world_from_args(args)  # a bad DEM fails here, before any socket or database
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
    transport = UdpTransport(tcfg)  # a port in use fails here, before the database is touched
    try:
        recorder = Recorder(args.db) if args.db else None
    except UserError:
        transport.close()
        raise
    engine = TerrainManager(
        config,
        wall=time.time,
        recorder=recorder,
        damage=damage,
        frame=world.frame,
        ground=world.ground,
    )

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
        }

    return run_engine(engine, transport, args, title="Terrain Manager", summary=summary)
