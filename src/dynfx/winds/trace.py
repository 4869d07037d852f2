"""Headless runs: step a population for a duration and write every cloud at every step as CSV.

Columns (the command-line contract): ``step, time, cloud, x, y, z, vx, vy, vz, cell``. Row 0 of each
cloud is the initial state (step 0).
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TextIO

import numpy as np

from dynfx.winds.population import CloudState, MotionParams, step

TRACE_COLUMNS = ("step", "time", "cloud", "x", "y", "z", "vx", "vy", "vz", "cell")


def steps_for(duration: float, dt: float) -> int:
    """Whole steps of ``dt`` covering ``duration`` (the last step may end just past it)."""
    if duration < 0.0 or dt <= 0.0:
        raise ValueError(f"need duration >= 0 and dt > 0, got {duration}, {dt}")
    return math.ceil(duration / dt - 1e-9)


def simulate(
    params: MotionParams, state: CloudState, dt: float, steps: int
) -> Iterator[CloudState]:
    """Yield the initial state and the state after each of ``steps`` steps."""
    yield state
    for _ in range(steps):
        state = step(params, state, dt)
        yield state


def write_rows(stream: TextIO, state: CloudState) -> None:
    """Append ``state``'s rows to a trace."""
    m = state.count
    if m == 0:
        return
    block = np.empty((m, 10), dtype=np.float64)
    block[:, 0] = state.step
    block[:, 1] = state.time
    block[:, 2] = np.arange(m)
    block[:, 3:6] = state.position
    block[:, 6:9] = state.velocity
    block[:, 9] = state.cell
    np.savetxt(stream, block, fmt=("%d", "%.6f", "%d") + ("%.4f",) * 6 + ("%d",), delimiter=",")


@dataclass(frozen=True, slots=True)
class TraceSummary:
    steps: int
    clouds: int
    respawns: int
    rows: int
    end_time: float


def write_trace(
    path: Path, params: MotionParams, state: CloudState, dt: float, duration: float
) -> TraceSummary:
    """Run ``duration`` seconds in steps of ``dt`` and write the trace CSV to ``path``."""
    n = steps_for(duration, dt)
    rows = 0
    last = state
    with path.open("w", encoding="ascii", newline="") as f:
        f.write(",".join(TRACE_COLUMNS) + "\n")
        for s in simulate(params, state, dt, n):
            write_rows(f, s)
            rows += s.count
            last = s
    return TraceSummary(n, last.count, last.respawns, rows, last.time)


def read_trace(path: Path) -> dict[str, np.ndarray]:
    """A trace back as columns (for tests and analysis)."""
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    cols = {name: data[:, i] for i, name in enumerate(TRACE_COLUMNS)}
    for name in ("step", "cloud", "cell"):
        cols[name] = cols[name].astype(np.int64)
    return cols
