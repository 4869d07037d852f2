"""`dynfx player`: fires missiles, keeps its terrain in step with the terrain manager."""

from __future__ import annotations

import argparse
import time
from typing import Any

HELP = "a player: fires missiles one at a time, keeps its terrain in step (Request ID / Object)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from dynfx.cli._common import (
        add_grid_view_arguments,
        add_simulation_address,
        add_transport_arguments,
        add_world_arguments,
    )

    add_simulation_address(parser)
    parser.add_argument(
        "--terrain-manager", required=True, metavar="S:H", help="its simulation address"
    )
    parser.add_argument(
        "--terrain-manager-addr",
        metavar="ADDR:PORT",
        help="accept terrain PDUs only from this source (default: learnt from its Reply ID)",
    )
    parser.add_argument("--fire-interval", type=float, default=10.0, metavar="SECONDS")
    parser.add_argument(
        "--auto-fire", action="store_true", help="start firing at once (as key 'end')"
    )
    parser.add_argument(
        "--max-missiles", type=int, metavar="N", help="stop firing after N missiles"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the targets")
    parser.add_argument(
        "--missile-speed", type=float, default=300.0, metavar="M/S", help="horizontal speed"
    )
    parser.add_argument("--reconcile-interval", type=float, default=60.0, metavar="SECONDS")
    add_transport_arguments(parser)
    add_world_arguments(parser)
    add_grid_view_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from dynfx.cli._common import (
        check_common,
        check_simulation_address,
        parse_host_key,
        run_engine,
        transport_from_args,
        world_from_args,
    )
    from dynfx.errors import UserError
    from dynfx.net.udp import UdpTransport, parse_addr
    from dynfx.terrain.player import Player, PlayerConfig

    check_common(args)
    check_simulation_address(args)
    world = args.world = world_from_args(args)  # a bad DEM fails here, before a socket or file
    if not args.fire_interval > 0:
        raise UserError(f"--fire-interval must be > 0 seconds, got {args.fire_interval}")
    if not args.reconcile_interval > 0:
        raise UserError(f"--reconcile-interval must be > 0 seconds, got {args.reconcile_interval}")
    if not args.missile_speed > 0:
        raise UserError(f"--missile-speed must be > 0 m/s, got {args.missile_speed}")
    if args.max_missiles is not None and args.max_missiles < 0:
        raise UserError(f"--max-missiles must be >= 0, got {args.max_missiles}")
    tm = parse_host_key(args.terrain_manager, "--terrain-manager")
    tm_addr = (
        parse_addr(args.terrain_manager_addr, "--terrain-manager-addr", args.port)
        if args.terrain_manager_addr
        else None
    )
    tcfg = transport_from_args(args)
    config = PlayerConfig(
        args.site,
        args.host,
        tm,
        exercise_id=args.exercise,
        protocol_version=args.protocol_version,
        max_datagram=args.max_datagram,
        terrain_manager_addr=tm_addr,
        reconcile_interval=args.reconcile_interval,
        fire_interval=args.fire_interval,
        auto_fire=args.auto_fire,
        max_missiles=args.max_missiles,
        seed=args.seed,
        speed=args.missile_speed,
    )
    transport = UdpTransport(tcfg)
    engine = Player(config, wall=time.time, frame=world.frame, ground=world.ground)

    def summary() -> dict[str, Any]:
        return {
            "role": "player",
            "host": [args.site, args.host],
            "address": list(transport.local),
            "records": len(engine.matrix),
            "missiles_fired": engine.fired,
            "holes": sum(len(h) for h in engine.holes().values()),
            "terrain_manager_addr": list(engine.tm_addr) if engine.tm_addr else None,
            "joined_at": engine.joined_at,
            "last_reconciled": engine.last_reconciled,
            "digest": engine.matrix.digest(),
            "heightfield_digest": world.ground.digest(),
            "world": world.to_json(),
            "stats": engine.stats.to_json(),
        }

    return run_engine(engine, transport, args, title="Player", summary=summary)
