"""The thesis's behaviours (IV.D), checked on traces written by `dynfx winds --headless --trace`."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dynfx.cli import main
from dynfx.clouds import cloudfile
from dynfx.clouds.cloudfile import CloudDesign
from dynfx.clouds.distributions import Distribution
from dynfx.winds.trace import read_trace

LAG = 10.0  # the default time constant


@pytest.fixture
def cloud50(tmp_path: Path) -> Path:
    """A 50-puff cloud: the world holds 50 clouds of it."""
    return cloudfile.save(
        CloudDesign(puff_count=50, scale=40.0, distribution=Distribution.NORMAL, depth=5),
        tmp_path / "c50.json",
    )


def trace(
    cloud: Path,
    out: Path,
    duration: float,
    dt: float,
    *at: tuple[float, float, float],
    seed: int = 0,
) -> dict[str, np.ndarray]:
    argv = [
        "winds",
        "-r",
        str(cloud),
        "--headless",
        "--duration",
        str(duration),
        "--dt",
        repr(dt),
        "--seed",
        str(seed),
        "--trace",
        str(out),
    ]
    for p in at:
        argv += ["--at", *(str(c) for c in p)]
    assert main(argv) == 0
    return read_trace(out)


def one(tr: dict[str, np.ndarray], cloud: int) -> dict[str, np.ndarray]:
    sel = tr["cloud"] == cloud
    return {k: v[sel] for k, v in tr.items()}


def test_cloud_crossing_from_cell_9_into_cell_8_slows_smoothly_from_35_to_10(
    cloud50: Path, tmp_path: Path
) -> None:
    dt = 0.1
    c = one(trace(cloud50, tmp_path / "t.csv", 110.0, dt, (9500.0, 7500.0, 1500.0)), 0)
    speed = np.hypot(c["vx"], c["vy"])
    cells = c["cell"]
    assert cells[0] == 9 and cells[-1] == 8
    first8 = int(np.argmax(cells == 8))
    assert np.all(cells[:first8] == 9) and np.all(cells[first8:] == 8)  # one crossing, no flicker
    assert speed[:first8] == pytest.approx(35.0, abs=1e-3)  # full speed until the boundary
    assert speed[-1] == pytest.approx(10.0, abs=0.05)  # the new cell's speed ...
    heading = np.degrees(np.arctan2(c["vy"][-1], c["vx"][-1]))
    assert heading == pytest.approx(135.0, abs=0.5)  # ... and heading
    # smoothly: never speeds up, never undershoots, no step faster than the lag allows
    assert np.all(np.diff(speed) <= 1e-3)
    assert speed.min() >= 10.0 - 1e-3
    jump = np.hypot(-35.0 - 10 * np.cos(np.radians(135)), 10 * np.sin(np.radians(135)))
    dv = np.hypot(np.diff(c["vx"]), np.diff(c["vy"]))
    assert np.max(dv) <= jump * dt / LAG * 1.01
    # halfway (22.5 m/s) is not reached at once: it takes of the order of the time constant
    t = c["time"]
    t_half = t[np.argmax(speed < 22.5)] - t[first8]
    assert 0.3 * LAG < t_half < 2.0 * LAG


@pytest.mark.parametrize(
    ("start", "boundary_x", "cells"),
    [((5900.0, 1000.0, 1500.0), 6000.0, {2, 3}), ((3900.0, 6000.0, 1500.0), 4000.0, {6, 7})],
    ids=["2|3", "6|7"],
)
def test_clouds_at_opposing_boundaries_rise_to_the_ceiling_and_reappear_at_an_x_boundary(
    cloud50: Path,
    tmp_path: Path,
    start: tuple[float, float, float],
    boundary_x: float,
    cells: set[int],
) -> None:
    c = one(trace(cloud50, tmp_path / "t.csv", 900.0, 0.5, start), 0)
    x, z = c["x"], c["z"]
    # the respawn: the first step at an X boundary
    back = int(np.argmax((x == 0.0) | (x == 10_000.0)))
    assert back > 0, "the cloud never reappeared at an X boundary"
    before = slice(0, back)
    assert set(c["cell"][before].tolist()) == cells  # pushed back and forth across the boundary
    assert np.max(np.abs(x[before] - boundary_x)) < 150.0  # held at the boundary
    assert np.all(np.diff(z[before]) > 0)  # rising all the way
    assert z[back - 1] > 3950.0  # up to the 4000 m ceiling
    assert 1000.0 <= z[back] <= 3000.0  # and back at a random height


def test_the_cloud_count_never_changes(cloud50: Path, tmp_path: Path) -> None:
    tr = trace(cloud50, tmp_path / "t.csv", 600.0, 1.0)
    steps = np.unique(tr["step"])
    assert steps.tolist() == list(range(601))
    per_step = np.bincount(tr["step"])
    assert np.all(per_step == 50)
    for s in (0, 300, 600):
        assert sorted(tr["cloud"][tr["step"] == s].tolist()) == list(range(50))
    # and clouds did leave and come back meanwhile
    x = tr["x"].reshape(601, 50)
    assert np.count_nonzero((x[1:] == 0.0) | (x[1:] == 10_000.0)) >= 5


TOLERANCE_M = 5.0
"""The stated frame-rate tolerance: positions at dt 1/10, 1/30 and 1/60 s agree within 5 m."""
TOLERANCE_MS = 0.5
"""Velocities agree within 0.5 m/s for clouds crossing a boundary head-on (a cloud that grazes a
boundary may notice it seconds apart at different dt: its position still agrees within 5 m)."""


def test_the_same_trajectory_at_10_30_and_60_steps_per_second(
    cloud50: Path, tmp_path: Path
) -> None:
    runs = {}
    respawned = np.zeros(50, bool)
    for hz in (10, 30, 60):
        tr = trace(
            cloud50,
            tmp_path / f"t{hz}.csv",
            90.0,
            1.0 / hz,
            (9500.0, 7500.0, 1500.0),
            (1700.0, 2500.0, 2000.0),
        )
        n = int(tr["step"].max()) + 1
        at_x_edge = (tr["step"] > 0) & ((tr["x"] == 0.0) | (tr["x"] == 10_000.0))
        respawned[np.unique(tr["cloud"][at_x_edge])] = True
        # sample once a simulated second
        keep = np.isin(tr["step"], np.arange(0, n, hz))
        runs[hz] = {k: v[keep].reshape(-1, 50) for k, v in tr.items()}
    base = runs[60]
    assert not respawned[0] and not respawned[1]
    same = ~respawned  # respawn draws are keyed by step, so only clouds that stayed are comparable
    assert same.sum() >= 30
    for hz in (10, 30):
        r = runs[hz]
        assert np.allclose(r["time"], base["time"])
        for k in ("x", "y", "z"):
            assert np.max(np.abs(r[k][:, same] - base[k][:, same])) < TOLERANCE_M, (hz, k)
        for k in ("vx", "vy", "vz"):
            assert np.max(np.abs(r[k][:, :2] - base[k][:, :2])) < TOLERANCE_MS, (hz, k)
    # both placed clouds did cross a boundary: 9 -> 8 (slowing) and 0 -> 1 (speeding up)
    assert base["cell"][0, 0] == 9 and base["cell"][-1, 0] == 8
    assert base["cell"][0, 1] == 0 and base["cell"][-1, 1] == 1
