"""Dynamic-terrain benchmarks (thesis V.B.3 and beyond). Prints one JSON document.

1. The thesis's Ethernet tests: two hosts sending 30, then 60 Create/Modify PDUs/s each, a third
   sending Request ID every 10 s; percent of a 10 Mbit/s Ethernet from the bytes on the wire
   (PDU + UDP 8 + IPv4 20 + Ethernet 14 + FCS 4 + preamble 8 + inter-frame gap 12, frames padded
   to 64 bytes), beside the thesis's 1.5 % and 2.2 %. One PDU per datagram, as the thesis sent
   them (changes at 30 or 60 per second never share an instant, so bundling does not apply).
2. Sustained Create/Modify throughput through a terrain-manager process over loopback UDP with
   zero loss: Detonation PDUs in (64 firing hosts, as each owns at most 32,767 records),
   Create/Modify PDUs out, recorder on; baseline: the same traffic
   through a plain forwarding process (dynfx.net.relay, no faults) in the same run
   (``ratio_to_baseline``); CPU seconds of each process. ``in_process``: the same Detonations
   through the engine in this process, with the default battlefield's ground and without one,
   PDUs per CPU second (where the time per PDU goes).
3. A late joiner reconciling 65,535 entities (three owning hosts): seconds until its matrix
   equals the terrain manager's, by phase -- request, reply, decode, apply -- wall and CPU (in
   process, the engines joined directly on a fake clock; the reply rate limit sets the network
   time, reported too); baseline: only decoding the same Reply Object pages.
   late_joiner_udp: the same over loopback UDP between two processes.
4. dem_load: loading a real DEM as the exercise's ground -- dynfx.terrain.elevation.load_ground of
   the 1201 x 1201 DTED level 1 tile in ../shared/data (its whole footprint: crop, reprojection
   onto the ENU grid, datum) -- beside rasterio's plain read of the same file, best of 3 each, in
   the same run. Skipped (with the reason) without rasterio or ../shared.
5. heightfield: (a) HeightField.height over 10 M random points (1 M unless --full) of a
   1001 x 1001 grid, beside a plain numpy bilinear interpolation of the same grid (and scipy's
   RegularGridInterpolator when installed), best of 3, ratio reported; (b) applying one 20 m crater
   (rx = ry = 10 m, 2.5 m deep) on a 10 km x 10 km field of 10 m cells: median / p95 milliseconds
   over 200 random places (target: median <= 1 ms), beside numpy copying the affected base window
   and numpy computing the crater's offsets alone; (c) the memory 3,000 default craters (30,000
   with --full) hold on the default ground. "machine" gives the CPU model, cores and load.

    .venv/bin/python bench/bench_terrain.py [--full] [--only SECTION[,SECTION...]]
"""

from __future__ import annotations

import argparse
import json
import os
import random
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

from common import machine
from dynfx.dis import Detonation, Header, RequestId, decode_datagram, encode_pdu
from dynfx.netsim.simnet import SimNet
from dynfx.terrain.frame import Frame
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.player import Player, PlayerConfig

ETHERNET_BPS = 10e6
THESIS = {30: 1.5, 60: 2.2}


def wire_bytes(payload: int) -> int:
    frame = max(14 + 20 + 8 + payload + 4, 64)
    return frame + 8 + 12


def ethernet(rate: int, seconds: float = 60.0) -> dict[str, Any]:
    alone = _ethernet(rate, seconds, third=False)
    both = _ethernet(rate, seconds, third=True)
    both["percent_without_third_host"] = alone["percent_of_10mbit"]
    return both


def _ethernet(rate: int, seconds: float, third: bool, bundle: bool = False) -> dict[str, Any]:
    net = SimNet()
    on_wire = {"bytes": 0, "datagrams": 0}
    tms = []
    for host in (1, 2):
        tm = TerrainManager(ManagerConfig(1, host, bundle=bundle), wall=lambda: net.now)
        tms.append(net.add((f"10.0.0.{host}", 3000), tm))
    p = Player(PlayerConfig(1, 3, (1, 1), reconcile_interval=10.0), wall=lambda: net.now)
    if third:
        net.add(("10.0.0.3", 3000), p)

    def sent(now: float, src: tuple[str, int], dst: tuple[str, int] | None, data: bytes) -> None:
        on_wire["bytes"] += wire_bytes(len(data))  # one frame per datagram, broadcast or not
        on_wire["datagrams"] += 1

    net.send_tap = sent
    t = 0.0
    while t < seconds:
        t += 1.0 / rate
        for tm in tms:
            tm.create_random_object()
        net.run(t)
    pct = 100.0 * on_wire["bytes"] * 8 / seconds / ETHERNET_BPS
    return {
        "rate_per_host": rate,
        "bundled": bundle,
        "datagrams": on_wire["datagrams"],
        "percent_of_10mbit": round(pct, 3),
        "thesis_percent": THESIS[rate],
        "ratio_to_thesis": round(pct / THESIS[rate], 3),
        "request_id_sent": p.stats.pdus_out["request_id"],
    }


def _count_cm(data: bytes) -> int:
    n, off = 0, 0
    while off + 12 <= len(data):
        length = int.from_bytes(data[off + 8 : off + 10], "big")
        if length < 12:
            break
        n += data[off + 2] == 230
        off += length
    return n


def _drive(
    target: tuple[str, int],
    sink: socket.socket,
    dets: list[bytes],
    expect_cm: bool,
    window: int = 4000,
) -> dict[str, Any]:
    src = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    src.bind(("127.0.0.1", 0))
    sink.setblocking(False)
    per = 14
    bundles = [b"".join(dets[i : i + per]) for i in range(0, len(dets), per)]
    sent = got = 0
    i = 0
    t0 = time.perf_counter()
    deadline = t0 + 120
    idle_since = None
    while got < len(dets) and time.perf_counter() < deadline:
        while i < len(bundles) and sent - got < window:
            src.sendto(bundles[i], target)
            sent += len(dets[i * per : (i + 1) * per])
            i += 1
        progressed = False
        while True:
            try:
                data = sink.recv(65535)
            except BlockingIOError:
                break
            got += _count_cm(data) if expect_cm else len(data) // 104
            progressed = True
        if progressed:
            idle_since = None
        elif i >= len(bundles):
            idle_since = idle_since or time.perf_counter()
            if time.perf_counter() - idle_since > 2.0:
                break  # lost: nothing more is coming
            time.sleep(0.0005)
        else:
            time.sleep(0.0002)
    dt = time.perf_counter() - t0
    src.close()
    return {"pdus_in": len(dets), "pdus_out": got, "lost": len(dets) - got, "seconds": round(dt, 3),
            "pdus_per_s": round(got / dt)}  # fmt: skip


def _cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def throughput(n: int) -> dict[str, Any]:
    frame = Frame()
    rng = random.Random(3)
    h = Header()
    dets = [
        encode_pdu(Detonation(firing_entity_id=(1, 10 + i % 64, 1), event_id=(1, 10, i % 65536),
                              location=frame.point_to_ecef((rng.uniform(0, 1e4), rng.uniform(0, 1e4), 0.0))), h)
        for i in range(n)
    ]  # fmt: skip
    tmp = Path(tempfile.mkdtemp())
    results: dict[str, Any] = {}
    for name in ("relay_baseline", "terrain_manager"):
        sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        sink.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 8 << 20)
        sink.bind(("127.0.0.1", 0))
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
            probe.bind(("127.0.0.1", 0))
            port = probe.getsockname()[1]
        target = ("127.0.0.1", port)
        sink_s = f"127.0.0.1:{sink.getsockname()[1]}"
        if name == "terrain_manager":
            cmd = [sys.executable, "-m", "dynfx", "terrain-manager", "--site", "1", "--host", "1",
                   "--bind", f"127.0.0.1:{port}", "--peer", sink_s, "--db", str(tmp / "tp.db"), "--headless"]  # fmt: skip
        else:
            cmd = [
                sys.executable,
                "-m",
                "dynfx",
                "relay",
                "--listen",
                f"127.0.0.1:{port}",
                "--member",
                sink_s,
            ]
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            # wait until it answers (the terrain manager: a Reply ID; the relay: the datagram itself)
            ready = False
            sink.settimeout(0.2)
            for _ in range(100):
                with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                    if name == "terrain_manager":
                        s.bind(sink.getsockname()[0:1] + (0,))
                    s.sendto(encode_pdu(RequestId(), h), target)
                try:
                    sink.recv(65535)
                    ready = True
                    break
                except (TimeoutError, BlockingIOError, OSError):
                    continue
            if not ready and name == "terrain_manager":
                pass  # the Reply ID went to the prober's own address; carry on
            time.sleep(0.3)
            sink.settimeout(None)
            while True:
                sink.setblocking(False)
                try:
                    sink.recv(65535)
                except BlockingIOError:
                    break
            cpu0 = _cpu_seconds(proc.pid)
            results[name] = _drive(target, sink, dets, expect_cm=name == "terrain_manager")
            cpu = _cpu_seconds(proc.pid) - cpu0
            results[name]["process_cpu_seconds"] = round(cpu, 3)
            # what one core would sustain: PDUs per second of the process's own CPU time (the
            # wall-clock rate depends on what else the machine runs; see "load_average")
            results[name]["pdus_per_cpu_s"] = round(results[name]["pdus_out"] / max(cpu, 1e-9))
        finally:
            proc.terminate()
            proc.wait(30)
            sink.close()
    tmr, base = results["terrain_manager"], results["relay_baseline"]
    tmr["ratio_to_baseline"] = round(tmr["pdus_per_s"] / max(base["pdus_per_s"], 1), 3)
    tmr["target_pdus_per_s"] = 50_000
    tmr["target_ratio_to_baseline"] = 0.10
    results["in_process"] = {
        ground: _throughput_in_process(dets[: min(n, 10_000)], tmp, ground == "default_ground")
        for ground in ("default_ground", "no_ground")
    }
    results["load_average_1min"] = os.getloadavg()[0]
    results["cpus"] = os.cpu_count()
    return results


def _throughput_in_process(dets: list[bytes], tmp: Path, ground: bool) -> dict[str, Any]:
    """The same Detonations through a terrain-manager engine in this process (recorder on,
    rounds of 64 datagrams as the pump hands them over), with the default battlefield's ground
    deformed by every crater or with no ground kept: where the CPU time per PDU goes."""
    from dynfx.terrain import elevation
    from dynfx.terrain.frame import ORIGIN
    from dynfx.terrain.recorder import Recorder

    hf = elevation.load_ground(elevation.DEFAULT_DEM, origin=ORIGIN).heightfield()
    db = tmp / f"in_process_{ground}.db"
    tm = TerrainManager(
        ManagerConfig(1, 1), wall=time.time, recorder=Recorder(db), ground=hf if ground else None
    )
    bundles = [(b"".join(dets[i : i + 14]), ("127.0.0.1", 9)) for i in range(0, len(dets), 14)]
    c = time.process_time()
    for k in range(0, len(bundles), 64):
        _receive(tm, bundles[k : k + 64], 0.0)
        tm.datagrams_to_send(0.0)
    cpu = time.process_time() - c
    return {"pdus": len(dets), "craters": tm.craters, "cpu_seconds": round(cpu, 3),
            "pdus_per_cpu_s": round(len(dets) / max(cpu, 1e-9))}  # fmt: skip


def _receive(engine: Any, datagrams: list[tuple[bytes, tuple[str, int]]], now: float) -> None:
    """A receive round, in batch where the engine takes rounds (so the code before it runs too)."""
    receive_all = getattr(engine, "receive_datagrams", None)
    if receive_all is not None:
        receive_all(datagrams, now)
    else:
        for data, addr in datagrams:
            engine.receive_datagram(data, addr, now)


def _decode_pages(pages: list[bytes]) -> int:
    """Records in the pages, decoded as the player decodes them (the batch decoder where the
    player has it, else the object decoder)."""
    from dynfx.dis import batch

    if hasattr(Player, "receive_datagrams") and hasattr(batch, "decode_reply_object_pages"):
        arrays, _ = batch.decode_reply_object_pages(pages)
        return len(arrays)
    return sum(
        len(it.pdu.records) for d in pages for it in decode_datagram(d) if hasattr(it, "pdu")
    )


def late_joiner(n: int, hosts: int = 3) -> dict[str, Any]:
    """A late joiner catching up with ``n`` entities in one process, the two engines joined
    directly on a fake clock (the reply rate limit sets that clock: ``network_seconds``).
    Phases, wall and CPU seconds of this process: request (the player's Request ID and Request
    Objects, the terrain manager's Reply ID and its reply jobs), reply (the terrain manager
    releasing the pages), decode (the pages decoded alone, the player's decoder; also the
    baseline) and apply (the player taking the pages in, less their decoding)."""
    tm_addr, me = ("10.0.0.1", 3000), ("10.0.0.99", 3000)
    tm = TerrainManager(ManagerConfig(1, 1), wall=lambda: 1.7e9)
    rng = random.Random(5)
    t_build = time.perf_counter()
    for i in range(n):
        tm.create_modify((1, 10 + i % hosts), location=(rng.uniform(0, 1e4), rng.uniform(0, 1e4), 0.0),
                         length=(-3.0, 3.0), width=(-3.0, 3.0), height=(-1.5, 0.0))  # fmt: skip
        if i % 4096 == 0:
            tm.datagrams_to_send(0.0)
    tm.datagrams_to_send(0.0)
    build_s = time.perf_counter() - t_build
    p = Player(PlayerConfig(1, 99, (1, 1), terrain_manager_addr=tm_addr), wall=lambda: 1.7e9)
    wall = {"request": 0.0, "reply": 0.0, "apply": 0.0}
    cpu = dict(wall)
    pages: list[bytes] = []

    def timed(phase: str, fn: Any) -> Any:
        w, c = time.perf_counter(), time.process_time()
        out = fn()
        wall[phase] += time.perf_counter() - w
        cpu[phase] += time.process_time() - c
        return out

    now = 0.0
    while now < 120.0:
        p.handle_timer(now)
        requests = [(d, me) for d, _ in p.datagrams_to_send(now)]
        timed("request", lambda: _receive(tm, requests, now))  # noqa: B023
        out = timed("reply", lambda: tm.datagrams_to_send(now))  # noqa: B023
        got = [d for d, dest in out if dest == me]
        replies = [d for d in got if d[2] == 235]  # Reply Object pages
        pages += replies
        phase = "apply" if replies else "request"
        timed(phase, lambda: _receive(p, [(d, tm_addr) for d in got], now))  # noqa: B023
        if p.sync and not p.holes():
            break
        nxt = [t for t in (tm.next_timer(), p.next_timer()) if t is not None]
        now = max(now + 1e-3, min(nxt) if nxt else now + 1e-3)
    equal = p.matrix.digest() == tm.matrix.digest()
    w, c = time.perf_counter(), time.process_time()
    decoded = _decode_pages(pages)
    wall["decode"], cpu["decode"] = time.perf_counter() - w, time.process_time() - c
    wall["apply"] = max(0.0, wall["apply"] - wall["decode"])
    cpu["apply"] = max(0.0, cpu["apply"] - cpu["decode"])
    total = sum(wall.values())
    return {
        "entities": n,
        "owning_hosts": hosts,
        "converged": equal,
        "wall_seconds": round(total, 3),
        "cpu_seconds": round(sum(cpu.values()), 3),
        "phases_wall_seconds": {k: round(v, 3) for k, v in wall.items()},
        "phases_cpu_seconds": {k: round(v, 3) for k, v in cpu.items()},
        "network_seconds": round(now, 3),
        "target_seconds": 0.5,
        "request_objects": p.stats.pdus_out["request_object"],
        "reply_datagrams": len(pages),
        "reply_bytes": sum(map(len, pages)),
        "baseline_decode_only_seconds": round(wall["decode"], 3),
        "records_decoded": decoded,
        "ratio_to_baseline": round(total / max(wall["decode"], 1e-9), 2),
        "setup_seconds": round(build_s, 2),
    }


def late_joiner_udp(n: int, hosts: int = 3) -> dict[str, Any]:
    """The same over loopback UDP: a terrain-manager process restarted from a recorder holding
    ``n`` entities, a player process joining; seconds from its first Request ID until its matrix
    is complete (monotonic clocks are shared by the processes of one machine)."""
    from dynfx.terrain.recorder import Recorder

    tmp = Path(tempfile.mkdtemp())
    tm = TerrainManager(ManagerConfig(1, 1), wall=time.time, recorder=Recorder(tmp / "lj.db"))
    rng = random.Random(6)
    for i in range(n):
        tm.create_modify(
            (1, 10 + i % hosts), location=(rng.uniform(0, 1e4), rng.uniform(0, 1e4), 0.0)
        )
        if i % 4096 == 0:
            tm.datagrams_to_send(0.0)
    tm.datagrams_to_send(0.0)
    tm.recorder.close()  # type: ignore[union-attr]
    addrs = []
    for _ in range(2):
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.bind(("127.0.0.1", 0))
            addrs.append(f"127.0.0.1:{s.getsockname()[1]}")
    tm_p = subprocess.Popen(
        [sys.executable, "-m", "dynfx", "terrain-manager", "--site", "1", "--host", "1", "--bind", addrs[0],
         "--peer", addrs[1], "--db", str(tmp / "lj.db"), "--headless"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    time.sleep(2.0)  # loading the recorder
    pl = subprocess.Popen(
        [sys.executable, "-m", "dynfx", "player", "--site", "1", "--host", "99", "--terrain-manager", "1:1",
         "--bind", addrs[1], "--peer", addrs[0], "--headless", "--duration", "8", "--dump-matrix", str(tmp / "p.json")],
        stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    out, _ = pl.communicate(timeout=60)
    tm_p.terminate()
    tm_p.wait(30)
    summary = json.loads(out.decode().strip().splitlines()[-1])
    joined, done = summary["joined_at"], summary["last_reconciled"]
    return {
        "entities": n,
        "converged": summary["records"] == n
        and summary["holes"] == 0
        and summary["digest"] == tm.matrix.digest(),
        "seconds_from_request_id_to_complete": None if done is None else round(done - joined, 3),
        "target_seconds": 0.5,
        "request_objects": summary["stats"]["pdus_out"].get("request_object", 0),
        "reply_objects": summary["stats"]["pdus_in"].get("reply_object", 0),
    }


DTED = Path(__file__).resolve().parents[2] / "shared" / "data" / "terrain" / "n33_w116_3arc_v2.dt1"


def dem_load(repeats: int = 3) -> dict[str, Any]:
    """load_ground of the DTED tile (whole footprint) against rasterio's plain read of it."""
    try:
        import rasterio
    except ImportError:
        return {"skipped": "rasterio is not installed (the 'terrain' extra)"}
    if not DTED.is_file():
        return {"skipped": f"{DTED} not found (../shared is absent)"}
    from dynfx.terrain.elevation import load_ground

    def plain() -> Any:
        with rasterio.open(DTED) as ds:
            return ds.read(1)

    def best(fn: Any) -> tuple[float, Any]:
        times, out = [], None
        for _ in range(repeats):
            t = time.perf_counter()
            out = fn()
            times.append(time.perf_counter() - t)
        return min(times), out

    t_read, a = best(plain)
    t_load, g = best(lambda: load_ground(DTED))
    return {
        "file": DTED.name,
        "source_cells": list(a.shape),
        "grid_nodes": list(g.z.shape),
        "cell_m": g.cell,
        "box_m": [round(v, 1) for v in g.box],
        "seconds_load_ground": round(t_load, 4),
        "seconds_rasterio_read": round(t_read, 4),
        "ratio": round(t_load / t_read, 1),
        "repeats": repeats,
    }


def _bilinear_reference(z: Any, x0: float, y0: float, cell: float, x: Any, y: Any) -> Any:
    """Plain numpy bilinear interpolation of grid ``z`` (float64) at points, edges clamped."""
    ny, nx = z.shape[0] - 1, z.shape[1] - 1
    fx = np.clip((x - x0) / cell, 0.0, nx)
    fy = np.clip((y - y0) / cell, 0.0, ny)
    i = np.minimum(fx.astype(np.intp), nx - 1)
    j = np.minimum(fy.astype(np.intp), ny - 1)
    u, v = fx - i, fy - j
    return (z[j, i] * (1 - u) + z[j, i + 1] * u) * (1 - v) + (
        z[j + 1, i] * (1 - u) + z[j + 1, i + 1] * u
    ) * v


def heightfield(
    points: int, craters: int = 200, repeats: int = 3, memory_craters: int = 3_000
) -> dict[str, Any]:
    """(a) HeightField.height over ``points`` random points of a 1001 x 1001 grid (10 m cells),
    beside a plain numpy bilinear interpolation (scipy's RegularGridInterpolator too, if
    installed), best of ``repeats``; (b) one 20 m crater (rx = ry = 10 m, 2.5 m deep) applied on
    the 10 km x 10 km field: per-crater milliseconds over ``craters`` random places, beside
    copying the affected base window with numpy and computing the crater's millimetre offsets
    alone (numpy, no deformation blocks); (c) the memory ``memory_craters`` default craters hold
    on the default ground (:func:`_crater_memory`)."""
    from dynfx.terrain.craters import CraterShape
    from dynfx.terrain.heightfield import HeightField

    rng = np.random.default_rng(17)
    g = np.arange(1001) * 10.0
    z = 300.0 + 120.0 * np.sin(g[None, :] / 900.0) * np.cos(g[:, None] / 1300.0)
    z = (z + rng.normal(0.0, 2.0, z.shape)).astype(np.float32)
    hf = HeightField(z, 0.0, 0.0, 10.0)
    x = rng.uniform(0.0, 10_000.0, points)
    y = rng.uniform(0.0, 10_000.0, points)
    z64 = z.astype(np.float64)

    def best(fn: Any) -> tuple[float, Any]:
        times, out = [], None
        for _ in range(repeats):
            t = time.perf_counter()
            out = fn()
            times.append(time.perf_counter() - t)
        return min(times), out

    t_hf, h_hf = best(lambda: hf.height(x, y))
    t_ref, h_ref = best(lambda: _bilinear_reference(z64, 0.0, 0.0, 10.0, x, y))
    query: dict[str, Any] = {
        "grid_nodes": [1001, 1001],
        "cell_m": 10.0,
        "points": points,
        "repeats": repeats,
        "seconds_heightfield": round(t_hf, 4),
        "points_per_s_heightfield": round(points / t_hf),
        "seconds_numpy_reference": round(t_ref, 4),
        "points_per_s_numpy_reference": round(points / t_ref),
        "ratio_to_numpy_reference": round(t_hf / t_ref, 3),
        "max_abs_difference_m": float(np.abs(h_hf - h_ref).max()),
    }
    try:
        from scipy.interpolate import RegularGridInterpolator
    except ImportError:
        query["scipy"] = "not installed"
    else:
        rgi = RegularGridInterpolator((g, g), z64)
        t_sp, _ = best(lambda: rgi(np.stack([y, x], axis=-1)))
        query["seconds_scipy_rgi"] = round(t_sp, 4)
        query["ratio_to_scipy_rgi"] = round(t_hf / t_sp, 3)
    del h_hf, h_ref

    # (b) craters on the same field; the same places for the crater and the baselines
    centres = rng.uniform(100.0, 9900.0, (craters, 2))
    shapes = [CraterShape(float(cx), float(cy), 10.0, 10.0, 2.5) for cx, cy in centres]
    for n, s in enumerate(shapes[:20]):  # warm up (first tiles, caches), then forget them
        hf.set_crater((9, 9, n), s)
    for n in range(20):
        hf.set_crater((9, 9, n), None)
    add_ms, remove_ms, copy_ms, offsets_ms, cells = [], [], [], [], []
    for n, s in enumerate(shapes):
        t = time.perf_counter()
        w = hf.set_crater((1, 10, n + 1), s)
        add_ms.append((time.perf_counter() - t) * 1e3)
        assert w is not None
        cells.append((w.i1 - w.i0) * (w.j1 - w.j0))
        t = time.perf_counter()
        _ = hf.z[w.j0 : w.j1 + 1, w.i0 : w.i1 + 1].copy()
        copy_ms.append((time.perf_counter() - t) * 1e3)
        t = time.perf_counter()
        xs = np.asarray(hf.x0 + np.arange(w.i0 * hf.k, w.i1 * hf.k + 1) * hf.fine, np.float64)
        ys = np.asarray(hf.y0 + np.arange(w.j0 * hf.k, w.j1 * hf.k + 1) * hf.fine, np.float64)
        _ = np.rint(s.offsets(xs[None, :], ys[:, None]) * 1000.0).astype(np.int32)
        offsets_ms.append((time.perf_counter() - t) * 1e3)
    t_q, _ = best(lambda: hf.height(x, y))
    for n in range(len(shapes)):
        t = time.perf_counter()
        hf.set_crater((1, 10, n + 1), None)
        remove_ms.append((time.perf_counter() - t) * 1e3)

    def stats(ms: list[float]) -> dict[str, float]:
        a = np.asarray(ms)
        return {"median_ms": round(float(np.median(a)), 4), "p95_ms": round(float(np.percentile(a, 95)), 4),
                "max_ms": round(float(a.max()), 4)}  # fmt: skip

    crater = {
        "field_m": [10_000.0, 10_000.0],
        "cell_m": 10.0,
        "fine_cell_m": hf.fine,
        "crater": {"rx_m": 10.0, "ry_m": 10.0, "depth_m": 2.5},
        "craters": craters,
        "base_cells_per_crater_median": float(np.median(cells)),
        "apply": stats(add_ms),
        "remove": stats(remove_ms),
        "target_median_ms": 1.0,
        "baseline_numpy_copy_of_window": stats(copy_ms),
        "baseline_numpy_offsets_only": stats(offsets_ms),
        "ratio_median_to_copy": round(float(np.median(add_ms) / np.median(copy_ms)), 1),
        "ratio_median_to_offsets_only": round(float(np.median(add_ms) / np.median(offsets_ms)), 2),
        "height_points_per_s_with_craters": round(points / t_q),
        "back_to_pristine": hf.digest() == HeightField(z, 0.0, 0.0, 10.0).digest(),
    }
    return {"query": query, "crater": crater, "memory": _crater_memory(memory_craters)}


def _crater_memory(craters: int) -> dict[str, Any]:
    """(c) ``craters`` default craters (4 m across, 1 m deep, as the throughput section's
    Detonations make) at random places of the default Monterey ground (80 m cells): the memory
    the deformation holds (tracemalloc, which numpy reports to) and the CPU time per crater."""
    import tracemalloc

    from dynfx.terrain import elevation
    from dynfx.terrain.craters import CraterShape
    from dynfx.terrain.frame import ORIGIN

    hf = elevation.load_ground(elevation.DEFAULT_DEM, origin=ORIGIN).heightfield()
    rng = random.Random(3)
    shapes = [CraterShape(rng.uniform(0, 1e4), rng.uniform(0, 1e4), 2.0, 2.0, 1.0) for _ in range(craters)]  # fmt: skip
    tracemalloc.start()
    try:
        t = time.process_time()
        for n, s in enumerate(shapes):
            hf.set_crater((1, 1, n), s)
        cpu = time.process_time() - t
        held, _ = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    d = hf.describe()
    return {"cell_m": hf.cell, "fine_cell_m": hf.fine, "craters": craters,
            "deformed_cells": d["deformed_cells"], "deformation_blocks": d.get("deformation_blocks"),
            "megabytes_held": round(held / 1e6, 1),
            "cpu_us_per_crater_traced": round(cpu / max(craters, 1) * 1e6, 1)}  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true", help="full sizes (DYNFX_FULL=1 does the same)")
    ap.add_argument(
        "--only",
        metavar="SECTION[,SECTION...]",
        help="run only these sections (ethernet, throughput, late_joiner, late_joiner_udp, dem_load, heightfield)",
    )
    args = ap.parse_args()
    full = args.full or os.environ.get("DYNFX_FULL") == "1"
    sections: dict[str, Any] = {
        "ethernet": lambda: [ethernet(r, 60.0 if full else 20.0) for r in (30, 60)],
        "throughput": lambda: throughput(200_000 if full else 30_000),
        "late_joiner": lambda: late_joiner(65_535 if full else 16_384),
        "late_joiner_udp": lambda: late_joiner_udp(65_535 if full else 16_384),
        "dem_load": lambda: dem_load(5 if full else 3),  # about 2 s
        "heightfield": lambda: heightfield(  # about 4 s (CI)
            10_000_000 if full else 1_000_000, memory_craters=30_000 if full else 3_000
        ),
    }
    chosen = list(sections) if args.only is None else args.only.split(",")
    unknown = [c for c in chosen if c not in sections]
    if unknown:
        ap.error(
            f"--only: unknown section(s) {', '.join(unknown)} (choose from {', '.join(sections)})"
        )
    doc: dict[str, Any] = {"bench": "terrain", "full": full, "machine": machine()}
    for name in chosen:
        doc[name] = sections[name]()
    print(json.dumps(doc, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
