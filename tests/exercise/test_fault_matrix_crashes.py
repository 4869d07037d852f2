"""The fault matrix of docs/reliability.md, part 2: loss {0, 0.1, 0.3, 0.5} x duplication and
reordering off/on, with the terrain manager killed (and built again from its recorder 1 s later)
and with player 1 restarted afresh, at a time over the firing that varies with the seed. The rule
and the sizes are part 1's (test_fault_matrix.py)."""

from __future__ import annotations

import os

import pytest

from dynfx.exercise.simulated import Cell, cells, run_cell

SEEDS = range(1, (20 if os.environ.get("DYNFX_FULL") == "1" else 3) + 1)
EVENTS = ("kill-manager", "restart-player")


@pytest.mark.parametrize("cell", [c for c in cells() if c.event in EVENTS], ids=lambda c: c.label)
def test_every_run_converges(cell: Cell) -> None:
    result = run_cell(cell, SEEDS)
    failed = {
        r.seed: {"ended": r.ended, "waiting": r.waiting, "differences": r.differences}
        for r in result.failures
    }
    assert not failed, f"{cell.label}: {len(failed)} of {len(result.runs)} runs failed: {failed}"
    for r in result.runs:
        assert r.records > 0, "craters were made"
        assert r.ended_at >= r.settle_end
        assert r.late_catch_up is not None, f"seed {r.seed}: the late joiner never caught up"
