"""The fault matrix (docs/reliability.md): does the exercise converge in every run, and how soon?

Runs every cell -- receivers' loss {0, 0.1, 0.3, 0.5} x duplication and reordering (0.1 each) off
and on x {no other fault, one host partitioned away for 5 s, the terrain manager killed and built
again from its recorder, player 1 restarted afresh} -- over many seeds, each run the default
exercise (3 players, the last joining at 12 s, 30 s of firing, 8 s settle) simulated in one process
on the fake-clock network (dynfx.exercise.simulated: the same engines and the same stopping rule
as ``dynfx exercise``). Per cell: runs, failures (the pass is zero), the seconds from the terrain
manager's last change until the slowest host held it (median / p95 / worst over the runs), the
late joiner's catch-up, and how long the exercise waited past its settle time. The same-run
baseline is the first cell: the same exercise without faults.

Prints one JSON document (with the CPU model, cores and load) and, with --write, puts the table
into docs/reliability.md between its markers. Exit status 1 when any run failed.

    .venv/bin/python bench/bench_faults.py [--full | --seeds N] [--jobs N] [--write]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from datetime import date
from pathlib import Path
from typing import Any

from common import machine
from dynfx.exercise.simulated import Cell, CellResult, cells, markdown_table, run_cell

DOC = Path(__file__).resolve().parents[1] / "docs" / "reliability.md"
BEGIN, END = "<!-- bench_faults: begin -->", "<!-- bench_faults: end -->"


def _cell(args: tuple[Cell, list[int]]) -> tuple[CellResult, float]:
    cell, seeds = args
    c0 = time.process_time()
    result = run_cell(cell, seeds)
    return result, time.process_time() - c0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    size = ap.add_mutually_exclusive_group()
    size.add_argument("--full", action="store_true", help="20 seeds a cell (default: 3, as CI)")
    size.add_argument("--seeds", type=int, metavar="N", help="N seeds a cell")
    ap.add_argument("--jobs", type=int, default=1, metavar="N", help="cells run in N processes")
    ap.add_argument("--write", action="store_true", help="put the table into docs/reliability.md")
    args = ap.parse_args()
    if args.seeds is not None and args.seeds < 1:
        ap.error(f"--seeds must be 1 or more, got {args.seeds}")
    if args.jobs < 1:
        ap.error(f"--jobs must be 1 or more, got {args.jobs}")
    n = args.seeds or (20 if args.full else 3)
    seeds = list(range(1, n + 1))
    before = machine()
    t0 = time.perf_counter()
    work = [(c, seeds) for c in cells()]
    if args.jobs == 1:
        done = [_cell(w) for w in work]
    else:
        with ProcessPoolExecutor(args.jobs) as pool:
            done = list(pool.map(_cell, work))
    wall = time.perf_counter() - t0
    results = [r for r, _ in done]
    failures = sum(len(r.failures) for r in results)
    doc: dict[str, Any] = {
        "bench": "faults",
        "seeds_per_cell": n,
        "cells": len(results),
        "runs": sum(len(r.runs) for r in results),
        "failures": failures,
        "wall_seconds": round(wall, 1),
        "cpu_seconds": round(sum(c for _, c in done), 1),
        "machine": before,
        "load_average_after": [round(v, 2) for v in os.getloadavg()],
        "baseline": results[0].stats(),
        "matrix": [r.stats() for r in results],
    }
    print(json.dumps(doc, indent=1))
    if args.write:
        write_doc(results, doc)
    return 1 if failures else 0


def write_doc(results: list[CellResult], doc: dict[str, Any]) -> None:
    m = doc["machine"]
    cmd = "bench/bench_faults.py " + ("--full" if doc["seeds_per_cell"] == 20 else
                                      f"--seeds {doc['seeds_per_cell']}")  # fmt: skip
    block = "\n".join(
        [
            BEGIN,
            f"`{cmd}` on {date.today().isoformat()}: {doc['cells']} cells x "
            f"{doc['seeds_per_cell']} seeds = {doc['runs']} runs, **{doc['failures']} failed**; "
            f"{doc['cpu_seconds']:.0f} CPU seconds ({m['cpu_model']}, {m['cpus_usable']} usable "
            f"cores, load {m['load_average_1_5_15min'][0]:g}). The first row is the same-run "
            "baseline: the same exercise without faults.",
            "",
            markdown_table(results).rstrip("\n"),
            END,
        ]
    )
    text = DOC.read_text()
    if BEGIN not in text or END not in text:
        raise SystemExit(f"{DOC}: the markers {BEGIN} / {END} are missing")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    DOC.write_text(head + block + tail)
    print(f"wrote the table into {DOC}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(main())
