"""Explosions benchmark: conversion, motion and drawing, with baselines measured in the same run.

- conversion of indexed triangle strips to the explodable form (``dynfx.explosions.convert``)
  against Panda3D's ``Geom.decompose()`` + ``make_nonindexed()`` on the same geometry
  (Panda3D's result has no per-polygon normals; ours has them and colours), 1,000 to 1,000,000
  triangles;
- physical and thesis step time per fragment (all of them in flight) up to one million: the pure
  ``step`` (new arrays each step) and an ``ExplosionBatch`` stepping its arrays in place, against
  the thesis's motion equations written per polygon (a Python loop, as the thesis's C loop) for the
  smallest size;
- fragments stepped and drawn, one 30 frames/s frame at a time (4 internal steps at 120 Hz, the
  poses to the GPU, a real offscreen draw and its read-back): the ``FragmentNode`` (poses in a
  buffer texture, corners placed by the vertex shader) against the old path in the same window
  (every corner and normal computed on the CPU, the vertex buffer rewritten each frame);
- 100 simultaneous explosions of the thesis's 230-triangle building part (127 strips of one or two
  triangles): simulation plus what each frame hands the renderer, beside the thesis's 15 frames/s
  for one such explosion.

Usage: ``python bench/bench_explosions.py [--full]`` (default sizes are small; ``--full`` goes to a
million). Prints one JSON object.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from common import machine, open_offscreen
from dynfx.explosions.batch import ExplosionBatch
from dynfx.explosions.form import GeoSet, Primitive, convert
from dynfx.explosions.physical import (
    EventId,
    PhysicalParams,
    advance_to,
    detonate,
    step,
)
from dynfx.explosions.pose import all_vertices, fragment_normals, fragment_vertices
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
        batch = ExplosionBatch(p)
        batch.add(s1)
        in_place = best_of(lambda batch=batch: batch.advance_steps(1), repeat)
        t0 = thesis_step(tp, thesis_start(form, np.zeros(3), tp), 1 / 30)
        thes = best_of(lambda t0=t0: thesis_step(tp, t0, 1 / 30), repeat)
        verts = best_of(lambda s1=s1, form=form: all_vertices(form, s1), repeat)
        steps_per_frame = p.step_hz / 30.0
        rows.append(
            {
                "fragments": form.num_fragments,
                "physical_step_s": phys,
                "physical_ns_per_fragment_step": phys / form.num_fragments * 1e9,
                "batch_in_place_step_s": in_place,
                "batch_in_place_ns_per_fragment_step": in_place / form.num_fragments * 1e9,
                "thesis_call_s": thes,
                "thesis_ns_per_fragment_call": thes / form.num_fragments * 1e9,
                "fragment_vertices_s": verts,
                "cpu_corners_frame_ms_at_30fps": (phys * steps_per_frame + verts) * 1e3,
                "in_place_steps_ms_at_30fps": in_place * steps_per_frame * 1e3,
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


class CpuCornersNode:
    """The old way to draw fragments, the baseline: every corner and normal placed on the CPU
    (``fragment_vertices``, ``fragment_normals``) and the vertex buffer rewritten each frame,
    drawn by the fixed-function pipeline under the same lights."""

    def __init__(self, parent: Any, form: Any) -> None:
        from panda3d.core import (
            ColorAttrib,
            Geom,
            GeomEnums,
            GeomNode,
            GeomTriangles,
            GeomVertexArrayFormat,
            GeomVertexData,
            GeomVertexFormat,
            InternalName,
            RenderState,
        )

        from dynfx.viewer.fragments import display_colours

        dynamic = GeomVertexArrayFormat()
        dynamic.addColumn(InternalName.getVertex(), 3, Geom.NTFloat32, Geom.CPoint)
        dynamic.addColumn(InternalName.getNormal(), 3, Geom.NTFloat32, Geom.CNormal)
        static = GeomVertexArrayFormat()
        static.addColumn(InternalName.getColor(), 4, Geom.NTFloat32, Geom.CColor)
        fmt = GeomVertexFormat()
        fmt.addArray(dynamic)
        fmt.addArray(static)
        fmt = GeomVertexFormat.registerFormat(fmt)
        self.form = form
        self.node = GeomNode("cpu-corners")
        self.path = parent.attachNewNode(self.node)
        self.path.setTwoSided(True)
        self._vdata = []
        for s in form.sets:
            assert s.corners == 3, "the benchmark's forms are triangles"
            vdata = GeomVertexData("cpu-corners", fmt, Geom.UHDynamic)
            vdata.setNumRows(len(s) * 3)
            colours = np.ascontiguousarray(display_colours(s))
            vdata.modifyArray(1).modifyHandle().copyDataFrom(colours)
            prim = GeomTriangles(Geom.UHStatic)
            prim.setIndexType(GeomEnums.NT_uint32)
            prim.addConsecutiveVertices(0, len(s) * 3)
            geom = Geom(vdata)
            geom.addPrimitive(prim)
            self.node.addGeom(geom, RenderState.make(ColorAttrib.makeVertex()))
            self._vdata.append(vdata)

    def update(self, pose: Any) -> None:
        verts = fragment_vertices(self.form, pose)
        normals = fragment_normals(self.form, pose)
        for vdata, v, nrm in zip(self._vdata, verts, normals, strict=True):
            block = np.empty((v.shape[0], v.shape[1], 6), dtype=np.float32)
            block[..., 0:3] = v
            block[..., 3:6] = nrm[:, None, :]
            vdata.modifyArray(0).modifyHandle().copyDataFrom(block)


class DrawnScene:
    """An offscreen window, lit by the blowup harness's lights, looking at fragments 12 m away;
    :meth:`draw` renders a frame and reads it back (so that the frame was really drawn)."""

    def __init__(self, size: tuple[int, int] = (960, 540)) -> None:
        from dynfx.viewer.lighting import Lighting, LightRig

        self.base = open_offscreen(size, near=0.1, far=10_000.0)
        self.base.camera.setPos(0.0, -12.0, 1.0)
        self.lit = self.base.render.attachNewNode("lit")
        LightRig(self.base.render, Lighting(sun_hpr=(-30.0, -50.0, 0.0))).light(self.lit)

    def draw(self) -> None:
        self.base.graphicsEngine.renderFrame()
        self.base.win.getScreenshot()  # into a texture's RAM: waits until the frame is drawn

    def close(self) -> None:
        self.base.destroy()


def bench_drawn(sizes: list[int], frames: int) -> list[dict[str, Any]]:
    """Fragments stepped and drawn, frame by frame at 30 frames/s (4 internal steps each), the
    shader's way (poses to a buffer texture) and the old way (corners on the CPU), alternating
    in one window; each the mean of ``frames`` frames of the first second after the blast."""
    try:
        from dynfx.viewer.fragments import FragmentNode
    except ImportError:
        return []
    p = PhysicalParams()
    scene = DrawnScene()
    rows = []
    for n in sizes:
        form = convert([debris_cloud(n)])
        s0 = detonate(form, (0.0, 0.0, 0.0), EventId(1, 1, 1), p, ground_z=-100.0)
        gpu, cpu = FragmentNode(scene.lit, form), CpuCornersNode(scene.lit, form)
        batch = ExplosionBatch(p)
        handle = batch.add(s0)
        state = s0
        for shown, hidden in ((gpu.path, cpu.path), (cpu.path, gpu.path)):  # compile, upload
            shown.show()
            hidden.hide()
            scene.draw()
        split: dict[str, list[float]] = {k: [] for k in ("step", "poses", "draw", "old")}
        t = 0.0
        for _ in range(frames):
            t += 1.0 / 30.0
            gpu.path.show()
            cpu.path.hide()
            t0 = time.perf_counter()
            batch.advance_to(t)
            t1 = time.perf_counter()
            gpu.update(batch.pose(handle))
            t2 = time.perf_counter()
            scene.draw()
            t3 = time.perf_counter()
            split["step"].append(t1 - t0)
            split["poses"].append(t2 - t1)
            split["draw"].append(t3 - t2)
            gpu.path.hide()
            cpu.path.show()
            t0 = time.perf_counter()
            state = advance_to(p, state, t)
            cpu.update(state)
            scene.draw()
            split["old"].append(time.perf_counter() - t0)
        gpu.remove()
        cpu.path.removeNode()
        ms = {k: 1e3 * sum(v) / len(v) for k, v in split.items()}
        new = ms["step"] + ms["poses"] + ms["draw"]
        rows.append(
            {
                "fragments": form.num_fragments,
                "frames": frames,
                "steps_per_frame": p.step_hz // 30,
                "step_ms": ms["step"],
                "poses_to_gpu_ms": ms["poses"],
                "draw_and_read_back_ms": ms["draw"],
                "frame_ms": new,
                "old_cpu_corners_frame_ms": ms["old"],
                "speedup_vs_old": ms["old"] / new,
            }
        )
    scene.close()
    return rows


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
    simulation and what each frame hands the renderer -- every fragment's corners (the old way),
    or each explosion's poses into its ``FragmentNode`` -- stepped one by one or as one batch;
    and the batch's frames drawn and read back, both ways, in an offscreen window."""
    p = PhysicalParams()
    form = convert([building_part()])
    assert form.num_triangles == 230
    frame = 1.0 / 30.0

    def run(way: str, scene: DrawnScene | None = None) -> list[float]:
        states = [detonate(form, (8.0, -1.0, 2.0), EventId(1, 1, k), p) for k in range(count)]
        batch = ExplosionBatch(p)
        handles = [batch.add(s) for s in states] if way != "one_by_one" else []
        nodes: list[Any] = []
        if way == "batch_poses":
            from dynfx.viewer.fragments import FragmentNode

            nodes = [FragmentNode(_site(scene, k), form) for k in range(len(handles))]
        elif scene is not None:
            nodes = [CpuCornersNode(_site(scene, k), form) for k in range(len(handles))]
        if scene is not None:
            scene.draw()  # the shaders compiled and the geometry uploaded before the clock
        times, t = [], 0.0
        for _ in range(30):
            t += frame
            t0 = time.perf_counter()
            if way == "one_by_one":
                states = [advance_to(p, s, t) for s in states]
            else:
                batch.advance_to(t)
            if way == "batch_poses":
                for node, h in zip(nodes, handles, strict=True):
                    node.update(batch.pose(h))
            else:
                if way == "batch_cpu_corners":
                    states = [batch.state(h) for h in handles]
                if nodes:
                    for node, st in zip(nodes, states, strict=True):
                        node.update(st)
                else:
                    for st in states:
                        all_vertices(form, st)
            if scene is not None:
                scene.draw()
            times.append(time.perf_counter() - t0)
        for node in nodes:
            node.path.getParent().removeNode()
        return times

    out: dict[str, Any] = {
        "explosions": count,
        "triangles_each": 230,
        "thesis_frames_per_s_for_one": THESIS_BUILDING_PART_FPS,
        "step_hz": p.step_hz,
    }
    ways: list[tuple[str, str, bool]] = [
        ("one_by_one", "one_by_one", False),
        ("batch_cpu_corners", "batch_cpu_corners", False),
    ]
    try:
        import panda3d  # noqa: F401

        ways += [
            ("batch_poses", "batch_poses", False),
            ("batch_cpu_corners_drawn", "batch_cpu_corners", True),
            ("batch_poses_drawn", "batch_poses", True),
        ]
    except ImportError:
        pass
    scene = DrawnScene() if len(ways) > 2 else None
    for name, way, drawn in ways:
        times = run(way, scene if drawn else None)
        mean = sum(times) / len(times)
        out[name] = {
            "mean_frame_s": mean,
            "worst_frame_s": max(times),
            "frames_per_s_if_only_explosions": 1.0 / mean,
            "ratio_explosion_frames_per_s_vs_thesis": count
            * (1.0 / mean)
            / THESIS_BUILDING_PART_FPS,
        }
    if scene is not None:
        scene.close()
    return out


def _site(scene: DrawnScene | None, k: int) -> Any:
    """Where the ``k``-th building stands: a 10 x 10 grid, 20 m apart, in view of the scene's
    eye (which looks at the grid from 100 m away); a bare node without a scene."""
    from panda3d.core import NodePath

    if scene is None:
        return NodePath(f"building-{k}")
    scene.base.camera.setPos(90.0, -40.0, 45.0)
    scene.base.camera.lookAt(90.0, 90.0, 0.0)
    site = scene.lit.attachNewNode(f"building-{k}")
    site.setPos(20.0 * (k % 10), 20.0 * (k // 10), 0.0)
    return site


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full", action="store_true", help="sizes up to one million")
    args = ap.parse_args()
    sizes = [1_000, 10_000, 100_000, 1_000_000] if args.full else [1_000, 10_000, 100_000]
    drawn = [10_000, 100_000, 1_000_000] if args.full else [10_000]
    result = {
        "bench": "explosions",
        "full": args.full,
        "machine": machine(),
        "conversion": bench_conversion(sizes),
        "motion": bench_steps(sizes),
        "drawn": bench_drawn(drawn, frames=6 if args.full else 4),
        "simultaneous": bench_simultaneous(100),
        "machine_at_end": machine(),
    }
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
