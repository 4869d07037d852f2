"""Benchmark of dynfx.winds: the population step at scale, and frames/s of the thesis's scenes.

Prints one JSON document. Two parts:

1. ``step``: for 100 to 100,000 clouds of 10 puffs (1,000 to 1,000,000 puffs) and the thesis's
   200 x 5, consecutive frames of what :class:`dynfx.viewer.puffs.PuffField` does per frame, each
   phase timed on its own: ``step``, the population step (:func:`dynfx.winds.population.step`,
   thesis cells with convergence, into a spare state); ``order``, the clouds far to near from the
   eye, repaired from the last frame's order (:class:`dynfx.winds.instances.CloudOrder`; a full
   sort is timed beside it); ``upload``, handing the instance buffer over (Panda3D's buffer-texture
   RAM image opened for writing, which marks it for the draw's upload; a numpy array without
   Panda3D); ``pack``, every puff's row written straight into that buffer as its cloud's position
   plus its offset (:meth:`dynfx.winds.instances.PuffInstances.write`). The baseline, measured in
   the same run, is ``numpy.copyto`` of the same bytes: the cost of touching that much memory
   once. Target: 1e6 puffs stepped, ordered, packed and uploaded in <= 16 ms.
2. ``scenes``: frames/s of `dynfx winds --offscreen` in the thesis's three scenes (1000, 2500 and
   2000 puffs), with at most a few cells in view (``f2``) and from the air (``b``), beside the thesis's
   numbers (SGI Reality Engine, 1994). Offscreen here means Mesa llvmpipe, i.e. software rendering.

Usage: ``.venv/bin/python bench/bench_winds.py [--full] [--no-scenes]``. The default is small (CI);
``--full`` measures more repeats and frames, and adds 1,000,000 puffs as 1,000 clouds of 1,000.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from common import machine
from dynfx.winds.instances import CloudOrder, PuffInstances, far_to_near
from dynfx.winds.population import MotionParams, copy_state, initial_state, step

THESIS = {
    "1000 puffs (200 default clouds)": {"cells_in_view": 6.7, "aerial": 4.0},
    "2500 puffs (50 clouds of 50, normal depth 5)": {"cells_in_view": 4.0, "aerial": 1.4},
    "2000 puffs (50 clouds of 40, symmetrical normal depth 3)": {
        "cells_in_view": 5.0,
        "aerial": 1.85,
    },
}


def best_ms(fn: Callable[[], Any], repeats: int) -> float:
    fn()  # warm
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best * 1000.0


def instance_buffer(n: int) -> tuple[str, Callable[[], np.ndarray]]:
    """Where packed puffs go: Panda3D's buffer texture RAM image when available."""
    try:
        from panda3d.core import GeomEnums, Texture
    except ImportError:
        rows = np.empty((n, 4), np.float32)
        return "numpy array", lambda: rows
    tex = Texture("bench")
    tex.setupBufferTexture(n, Texture.T_float, Texture.F_rgba32, GeomEnums.UH_dynamic)

    def open_for_writing() -> np.ndarray:  # as PuffField does each frame
        ram = np.frombuffer(memoryview(tex.modifyRamImage()), dtype=np.float32)
        return ram[: 4 * n].reshape(n, 4)

    return "Panda3D buffer texture RAM image", open_for_writing


PHASES = ("step", "order", "upload", "pack")


def bench_step(clouds: int, puffs: int, frames: int) -> dict[str, Any]:
    """``frames`` consecutive frames of ``clouds`` clouds of ``puffs`` puffs seen from the air."""
    params = MotionParams(seed=1)
    state = initial_state(params, clouds)
    spare = copy_state(state)
    offsets = np.random.default_rng(0).normal(0.0, 60.0, (puffs, 3))
    layout = PuffInstances.copies(offsets, np.full(puffs, 30.0), clouds)
    eye = np.array([5000.0, -3500.0, 12500.0])  # the aerial view: every cloud in sight
    n = clouds * puffs
    where, open_rows = instance_buffer(n)
    order = CloudOrder()
    dt = 1 / 30
    times: dict[str, list[float]] = {k: [] for k in PHASES}
    resorted = 0
    for frame in range(5 + frames):  # 5 to warm up (and to move clouds off their start)
        t0 = time.perf_counter()
        state, spare = step(params, state, dt, out=spare), state
        t1 = time.perf_counter()
        o = order.update(state.position, eye)
        t2 = time.perf_counter()
        rows = open_rows()
        t3 = time.perf_counter()
        layout.write(state.position, o, rows)
        t4 = time.perf_counter()
        if frame >= 5:
            for k, a, b in zip(PHASES, (t0, t1, t2, t3), (t1, t2, t3, t4), strict=True):
                times[k].append((b - a) * 1000.0)
            resorted += order.changed
    total = np.sum([times[k] for k in PHASES], axis=0)
    full_sort_ms = best_ms(lambda: far_to_near(state.position, eye), max(3, frames // 3))
    src = np.random.default_rng(1).random((n, 4), dtype=np.float32)
    dst = np.empty_like(src)
    copy_ms = best_ms(lambda: np.copyto(dst, src), frames)
    out: dict[str, Any] = {
        "clouds": clouds,
        "puffs_per_cloud": puffs,
        "puffs": n,
        "bytes": n * 16,
        "frames": frames,
        "frames_resorted": resorted,
        "upload_to": where,
    }
    for k in PHASES:
        out[f"{k}_ms"] = round(float(np.min(times[k])), 3)
        out[f"{k}_median_ms"] = round(float(np.median(times[k])), 3)
    out["order_full_sort_ms"] = round(full_sort_ms, 3)
    out["total_ms"] = round(float(total.min()), 3)
    out["total_median_ms"] = round(float(np.median(total)), 3)
    out["baseline_numpy_copy_ms"] = round(copy_ms, 3)
    out["total_vs_copy"] = round(float(total.min()) / copy_ms, 2) if copy_ms > 0 else None
    out["meets_16ms"] = bool(total.min() <= 16.0)
    return out


def bench_scene(cloud: dict[str, Any], keys: str, frames: int, size: str) -> dict[str, Any]:
    with tempfile.TemporaryDirectory() as tmp:
        cfile = Path(tmp) / "cloud.json"
        doc = {"format": "dynfx-cloud", "version": 1, **cloud}
        cfile.write_text(json.dumps(doc))
        stats = Path(tmp) / "stats.json"
        cmd = [
            sys.executable,
            "-m",
            "dynfx",
            "winds",
            "-r",
            str(cfile),
            "--offscreen",
            "--frames",
            str(frames),
            "--size",
            size,
            "--keys",
            keys,
            "--stats",
            str(stats),
        ]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env={**os.environ})
        if r.returncode != 0:
            return {"error": r.stderr.strip().splitlines()[-1:]}
        doc = json.loads(stats.read_text())
        summ = doc["summary"]
        return {
            "mean_fps": round(summ["mean_fps"], 1),
            "worst_fps": round(summ["worst_fps"], 1),
            "mean_frame_ms": round(summ["mean_frame_ms"], 2),
            "mean_simulate_ms": round(summ["mean_simulate_ms"], 3),
            "mean_sync_ms": round(summ["mean_sync_ms"], 3),
            "mean_draw_ms": round(summ["mean_draw_ms"], 2),
            "renderer": doc.get("renderer"),
        }


SCENES = {
    "1000 puffs (200 default clouds)": {"puffs": {"count": 100, "scale": 90.0}},
    "2500 puffs (50 clouds of 50, normal depth 5)": {
        "puffs": {"count": 50, "scale": 45.0},
        "distribution": {"kind": "normal", "rows": 1, "depth": 5},
    },
    "2000 puffs (50 clouds of 40, symmetrical normal depth 3)": {
        "puffs": {"count": 40, "scale": 45.0},
        "distribution": {"kind": "symmetrical_normal", "rows": 1, "depth": 3},
    },
}


def plot_behaviours(path: Path) -> dict[str, Any]:
    """Plot the thesis's behaviours from headless traces (speed across 9 -> 8, rise at 2|3 and 6|7)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from dynfx.clouds.cloudfile import CloudDesign
    from dynfx.winds.scenario import make_scenario
    from dynfx.winds.trace import simulate

    c, s = CloudDesign(puff_count=50, scale=40.0).puffs()
    starts = [(9500.0, 7500.0, 1500.0), (5900.0, 1000.0, 1500.0), (3900.0, 6000.0, 1500.0)]
    sc = make_scenario(c, s, at=starts)
    rows = [
        (st.time, st.position[:3].copy(), st.velocity[:3].copy())
        for st in simulate(sc.params, sc.state, 0.5, 1800)
    ]
    t = np.array([r[0] for r in rows])
    pos = np.array([r[1] for r in rows])
    vel = np.array([r[2] for r in rows])
    fig, (a, b) = plt.subplots(1, 2, figsize=(9.6, 3.6), dpi=100)
    k = t <= 120
    a.plot(t[k], np.hypot(vel[k, 0, 0], vel[k, 0, 1]), color="tab:red")
    a.axhline(35, ls=":", color="grey")
    a.axhline(10, ls=":", color="grey")
    a.set(title="cell 9 -> 8: speed (m/s)", xlabel="time (s)")
    for i, name in ((1, "2|3"), (2, "6|7")):
        b.plot(t, pos[:, i, 2], label=f"cloud at {name}")
    b.axhline(4000, ls=":", color="grey")
    b.set(title="opposing winds: height (m)", xlabel="time (s)")
    b.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(path)
    return {"plot": str(path)}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--full",
        action="store_true",
        help="full size: more repeats and frames, 1000 x 1000 puffs too",
    )
    ap.add_argument("--no-scenes", action="store_true", help="skip the rendered scenes")
    ap.add_argument(
        "--plot", type=Path, metavar="PNG", help="also plot the thesis's behaviours from traces"
    )
    args = ap.parse_args()
    frames = 15 if args.full else 5
    sizes = [(200, 5), (100, 10), (1000, 10), (10_000, 10), (100_000, 10)]
    if args.full:
        sizes.append((1000, 1000))
    out: dict[str, Any] = {"benchmark": "winds", "full": args.full, "machine": machine()}
    out["step"] = [bench_step(c, p, frames) for c, p in sizes]
    if not args.no_scenes:
        frames = 120 if args.full else 40
        size = "960x540"
        scenes = {}
        for name, cloud in SCENES.items():
            ours = {
                view: bench_scene(cloud, keys, frames, size)
                for view, keys in (("cells_in_view", "f2"), ("aerial", "b"))
            }
            scenes[name] = {
                view: {
                    **ours[view],
                    "thesis_fps": THESIS[name][view],
                    "ratio_vs_thesis": round(ours[view]["mean_fps"] / THESIS[name][view], 1)
                    if "mean_fps" in ours[view]
                    else None,
                }
                for view in ours
            }
        out["scenes"] = {"size": size, "frames": frames, "results": scenes}
    if args.plot is not None:
        out.update(plot_behaviours(args.plot))
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
