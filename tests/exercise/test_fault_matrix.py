"""The fault matrix of docs/reliability.md, part 1: loss {0, 0.1, 0.3, 0.5} x duplication and
reordering off/on, with no other fault and with one host partitioned away for 5 s.

Each run is the default exercise (3 players, the last joining late, 30 s of firing) simulated in
one process on the fake-clock network (:mod:`dynfx.exercise.simulated`: the same engines, the same
stopping rule as ``dynfx exercise``). Zero failures is the only pass: every run must end on
evidence that every host -- the late joiner included -- holds the terrain manager's terrain, with
the same ground. 3 seeds a cell in CI, 20 with DYNFX_FULL=1. Part 2 (a terrain-manager kill and a
player restart) is test_fault_matrix_crashes.py, so that the two halves run side by side.
"""

from __future__ import annotations

import os

import pytest

from dynfx.exercise.simulated import Cell, cells, run_cell

SEEDS = range(1, (20 if os.environ.get("DYNFX_FULL") == "1" else 3) + 1)
EVENTS = ("none", "partition")


def check_cell(cell: Cell) -> None:
    result = run_cell(cell, SEEDS)
    failed = {
        r.seed: {"ended": r.ended, "waiting": r.waiting, "differences": r.differences}
        for r in result.failures
    }
    assert not failed, f"{cell.label}: {len(failed)} of {len(result.runs)} runs failed: {failed}"
    for r in result.runs:
        assert r.records > 0, "craters were made"
        assert r.late_catch_up is not None, f"seed {r.seed}: the late joiner never caught up"
        assert r.ended_at >= r.settle_end
    if cell.loss:
        assert sum(r.faults["lost"] for r in result.runs) > 0, "the receivers really lost some"


@pytest.mark.parametrize("cell", [c for c in cells() if c.event in EVENTS], ids=lambda c: c.label)
def test_every_run_converges(cell: Cell) -> None:
    check_cell(cell)
