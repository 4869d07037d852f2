"""`dynfx terrain dump --db PATH` (the thesis's printMatrix) and `dynfx terrain pcap`."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

HELP = "the recorded host matrix as JSON (dump), or the recorded PDU log as pcap (pcap)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    d = sub.add_parser("dump", help="print the recorded host matrix as JSON")
    d.add_argument("--db", type=Path, required=True, metavar="PATH")
    p = sub.add_parser("pcap", help="write the recorded PDU log as a pcap file")
    p.add_argument("--db", type=Path, required=True, metavar="PATH")
    p.add_argument("-o", "--output", type=Path, required=True, metavar="PCAP")


def run(args: argparse.Namespace) -> int:
    from dynfx.errors import UserError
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
