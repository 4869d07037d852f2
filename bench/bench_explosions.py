"""Explosions benchmark: conversion and motion, with baselines measured in the same run.

- conversion of indexed triangle strips to the explodable form (``dynfx.explosions.convert``)
  against Panda3D's ``Geom.decompose()`` + ``make_nonindexed()`` on the same geometry
  (Panda3D's result has no per-polygon normals; ours has them and colours), 1,000 to 1,000,000
  triangles;
- physical and thesis step time per fragment (all of them in flight) up to one million, against the thesis's
  motion equations written per polygon (a Python loop, as the thesis's C loop) for the smallest size;
- 100 simultaneous explosions of the thesis's 230-triangle building part (127 strips of one or two
  triangles): simulation plus fragment vertices for one 30 frames/s frame, beside the thesis's 15
  frames/s for one such explosion.

Usage: ``python bench/bench_explosions.py [--full]`` (default sizes are small; ``--full`` goes to a
million). Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from dynfx.explosions.batch import ExplosionBatch
from dynfx.explosions.form import GeoSet, Primitive, convert
from dynfx.explosions.physical import (
    EventId,
    PhysicalParams,
    advance_to,
    detonate,
    step,
)
from dynfx.explosions.pose import all_vertices
from dynfx.explosions.thesis import ThesisParams, thesis_start, thesis_step

THESIS_BUILDING_PART_FPS = 15.0  # thesis VI.C: 230 triangles from 127 strips


def best_of(fn: Callable[[], Any], repeat: int) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def strips_geoset(triangles: int, per_strip: int = 10, seed: int = 1) -> GeoSet:
    """Indexed strips over a jittered grid: ``triangles`` triangles, ``per_strip`` per strip."""
    rng = np.random.default_rng(seed)
    n_strips = max(1, triangles // per_strip)
    length = per_strip + 2
    cols = length // 2 + 1
    coords = np.zeros((n_strips, 2, cols, 3))
    coords[..., 0] = np.arange(cols)[None, None, :]
    coords[..., 1] = np.arange(2)[None, :, None] + 3.0 * np.arange(n_strips)[:, None, None]
    coords[..., 2] = rng.uniform(-0.2, 0.2, coords.shape[:-1])
    coords = coords.reshape(-1, 3)
    base = np.arange(n_strips)[:, None] * (2 * cols)
    k = np.arange(length)
    index = (base + (k % 2) * cols + k // 2).reshape(-1)
    return GeoSet(
        Primitive.TRISTRIPS,
        coords,
        index=index,
        lengths=np.full(n_strips, length),
        colors=np.array([0.6, 0.6, 0.6, 1.0]),
        color_binding=_overall(),
    )


def debris_cloud(triangles: int, seed: int = 2) -> GeoSet:
    """Small triangles (10 cm) scattered within 2 m of the origin: every one breaks free."""
    rng = np.random.default_rng(seed)
    centres = rng.uniform(-2.0, 2.0, (triangles, 1, 3))
    corners = centres + rng.uniform(-0.05, 0.05, (triangles, 3, 3))
    return GeoSet(Primitive.TRIANGLES, corners.reshape(-1, 3))


def _overall() -> Any:
    from dynfx.explosions.form import Binding

    return Binding.OVERALL


def panda_geom(g: GeoSet) -> Any:
    from panda3d.core import Geom, GeomEnums, GeomTristrips, GeomVertexData, GeomVertexFormat

    vdata = GeomVertexData("bench", GeomVertexFormat.getV3(), Geom.UHStatic)
    vdata.setNumRows(len(g.coords))
    vdata.modifyArray(0).modifyHandle().copyDataFrom(g.coords.astype(np.float32))
    prim = GeomTristrips(Geom.UHStatic)
    prim.setIndexType(GeomEnums.NT_uint32)
    assert g.index is not None and g.lengths is not None
    pos = 0
    for n in g.lengths:
        prim.addVertices(*[int(i) for i in g.index[pos : pos + 3]])  # addVertices takes up to 4
        for i in g.index[pos + 3 : pos + n]:
            prim.addVertex(int(i))
        prim.closePrimitive()
        pos += n
    geom = Geom(vdata)
    geom.addPrimitive(prim)
    return geom


def bench_conversion(sizes: list[int]) -> list[dict[str, Any]]:
    rows = []
    for n in sizes:
        g = strips_geoset(n)
        repeat = 5 if n <= 100_000 else 2
        ours = best_of(lambda g=g: convert([g]), repeat)
        row: dict[str, Any] = {"triangles": convert([g]).num_triangles, "dynfx_s": ours}
        try:
            geom = panda_geom(g)

            def panda(geom: Any = geom) -> None:
                d = geom.decompose()
                d.makeNonindexed(False)

            base = best_of(panda, repeat)
            row.update(panda_decompose_nonindexed_s=base, speedup_vs_panda=base / ours)
        except ImportError:
            row["panda_decompose_nonindexed_s"] = None
        rows.append(row)
    return rows


def thesis_loop(centres: np.ndarray, normals: np.ndarray, dt: float, calls: int) -> np.ndarray:
    """The thesis's motion equations polygon by polygon (Figures 22-23, Cromer-Euler)."""
    p = ThesisParams()
    out = centres.copy()
    for i in range(len(centres)):
        x = [float(v) for v in centres[i]]
        d = math.dist(x, (0.0, 0.0, 0.0))
        f = [x[0] / d, x[1] / d, x[2] / d]
        v0 = dt * (p.force / (1 + d)) - p.mass * p.k
        v = [f[0] * v0, f[1] * v0, f[2] * v0]
        for _ in range(calls):
            a = [
                -p.air_friction * v[0] / p.mass,
                -p.air_friction * v[1] / p.mass,
                (-p.mass * p.gravity - p.air_friction * v[2]) / p.mass,
            ]
            v = [v[0] + a[0] * dt, v[1] + a[1] * dt, v[2] + a[2] * dt]
            x = [x[0] + v[0] * dt, x[1] + v[1] * dt, x[2] + v[2] * dt]
        out[i] = x
    return out


def bench_steps(sizes: list[int]) -> dict[str, Any]:
    rows = []
    p = PhysicalParams()
    tp = ThesisParams()
    for n in sizes:
        form = convert([debris_cloud(n)])
        s0 = detonate(form, (0.0, 0.0, 0.0), EventId(1, 1, 1), p, ground_z=-100.0)
        assert s0.free.mean() > 0.99  # every fragment is in flight: the cost measured is real
        s1 = step(p, s0)
        repeat = 5 if n <= 100_000 else 2
        phys = best_of(lambda s1=s1: step(p, s1), repeat)
        t0 = thesis_step(tp, thesis_start(form, np.zeros(3), tp), 1 / 30)
        thes = best_of(lambda t0=t0: thesis_step(tp, t0, 1 / 30), repeat)
        verts = best_of(lambda s1=s1, form=form: all_vertices(form, s1), repeat)
        steps_per_frame = p.step_hz / 30.0
        rows.append(
            {
                "fragments": form.num_fragments,
                "physical_step_s": phys,
                "physical_ns_per_fragment_step": phys / form.num_fragments * 1e9,
                "thesis_call_s": thes,
                "thesis_ns_per_fragment_call": thes / form.num_fragments * 1e9,
                "fragment_vertices_s": verts,
                "physical_frame_ms_at_30fps": (phys * steps_per_frame + verts) * 1e3,
            }
        )
    # the baseline: the thesis's equations polygon by polygon, at the smallest size
    n0 = rows[0]["fragments"]
    form = convert([debris_cloud(sizes[0])])
    loop = best_of(lambda: thesis_loop(form.centroids(), form.normals(), 1 / 30, 1), 3)
    return {
        "sizes": rows,
        "baseline_per_polygon_loop": {
            "fragments": n0,
            "s_per_call": loop,
            "ns_per_fragment_call": loop / n0 * 1e9,
            "numpy_thesis_speedup": loop / rows[0]["thesis_call_s"],
        },
    }


def building_part() -> GeoSet:
    """The thesis's building part: 127 strips of one or two triangles, 230 triangles."""
    lengths = np.array([4] * 103 + [3] * 24)  # 103 x 2 + 24 x 1 = 230 triangles
    coords = []
    for k, n in enumerate(lengths):
        x, z = (k % 16) * 1.0, (k // 16) * 1.0
        pts = [[x, 0, z], [x, 0, z + 1], [x + 1, 0, z], [x + 1, 0, z + 1]][:n]
        coords += pts
    return GeoSet(Primitive.TRISTRIPS, np.array(coords, float), lengths=lengths)


def bench_simultaneous(count: int) -> dict[str, Any]:
    """``count`` explosions of the building part over their first second at 30 frames/s: the
    simulation and every fragment's corners per frame, stepped one by one and as one batch."""
    p = PhysicalParams()
    form = convert([building_part()])
    assert form.num_triangles == 230
    frame = 1.0 / 30.0

    def run(batched: bool) -> list[float]:
        states = [detonate(form, (8.0, -1.0, 2.0), EventId(1, 1, k), p) for k in range(count)]
        batch = ExplosionBatch(p)
        handles = [batch.add(s) for s in states] if batched else []
        times, t = [], 0.0
        for _ in range(30):
            t += frame
            t0 = time.perf_counter()
            if batched:
                batch.advance_to(t)
                states = [batch.state(h) for h in handles]
            else:
                states = [advance_to(p, s, t) for s in states]
            for s in states:
                all_vertices(form, s)
            times.append(time.perf_counter() - t0)
        return times

    out: dict[str, Any] = {
        "explosions": count,
        "triangles_each": 230,
        "thesis_frames_per_s_for_one": THESIS_BUILDING_PART_FPS,
        "step_hz": p.step_hz,
    }
    for name, batched in (("one_by_one", False), ("batch", True)):
        times = run(batched)
        mean = sum(times) / len(times)
        out[name] = {
            "mean_frame_s": mean,
            "worst_frame_s": max(times),
            "frames_per_s_if_only_explosions": 1.0 / mean,
            "ratio_explosion_frames_per_s_vs_thesis": count
            * (1.0 / mean)
            / THESIS_BUILDING_PART_FPS,
        }
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="sizes up to one million")
    args = ap.parse_args()
    sizes = [1_000, 10_000, 100_000, 1_000_000] if args.full else [1_000, 10_000, 100_000]
    result = {
        "bench": "explosions",
        "full": args.full,
        "machine": {
            "python": platform.python_version(),
            "numpy": np.__version__,
            "cpu": platform.processor() or platform.machine(),
        },
        "conversion": bench_conversion(sizes),
        "motion": bench_steps(sizes),
        "simultaneous": bench_simultaneous(100),
    }
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
