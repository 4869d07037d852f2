"""Dynamic-terrain benchmarks (thesis V.B.3 and beyond). Prints one JSON document.

1. The thesis's Ethernet tests: two hosts sending 30, then 60 Create/Modify PDUs/s each, a third
   sending Request ID every 10 s; percent of a 10 Mbit/s Ethernet from the bytes on the wire
   (PDU + UDP 8 + IPv4 20 + Ethernet 14 + FCS 4 + preamble 8 + inter-frame gap 12, frames padded
   to 64 bytes), beside the thesis's 1.5 % and 2.2 %. One PDU per datagram, as the thesis sent
   them (changes at 30 or 60 per second never share an instant, so bundling does not apply).
2. Sustained Create/Modify throughput through a terrain-manager process over loopback UDP with
   zero loss: Detonation PDUs in (64 firing hosts, as each owns at most 32,767 records),
   Create/Modify PDUs out, recorder on; baseline: the same traffic
   through a plain forwarding process (dynfx.net.relay, no faults) in the same run.
3. A late joiner reconciling 65,535 entities (three owning hosts): wall-clock seconds until its
   matrix equals the terrain manager's (in process, fake network clock; the reply rate limit sets
   the network time, reported too); baseline: only decoding the same Reply Object pages.

    .venv/bin/python bench/bench_terrain.py [--full]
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
    tmr["target_pdus_per_s"] = 20_000
    results["load_average_1min"] = os.getloadavg()[0]
    results["cpus"] = os.cpu_count()
    return results


def late_joiner(n: int, hosts: int = 3) -> dict[str, Any]:
    net = SimNet()
    tm = TerrainManager(ManagerConfig(1, 1), wall=lambda: net.now)
    net.add(("10.0.0.1", 3000), tm)
    rng = random.Random(5)
    t_build = time.perf_counter()
    for i in range(n):
        tm.create_modify((1, 10 + i % hosts), location=(rng.uniform(0, 1e4), rng.uniform(0, 1e4), 0.0),
                         length=(-3.0, 3.0), width=(-3.0, 3.0), height=(-1.5, 0.0))  # fmt: skip
        if i % 4096 == 0:
            tm.datagrams_to_send(0.0)
    tm.datagrams_to_send(0.0)
    build_s = time.perf_counter() - t_build
    pages: list[bytes] = []
    net.tap = lambda now, src, dst, data: pages.append(data) if src == ("10.0.0.1", 3000) else None
    p = Player(PlayerConfig(1, 99, (1, 1)), wall=lambda: net.now)
    net.add(("10.0.0.99", 3000), p)
    t0 = time.perf_counter()
    c0 = time.process_time()
    start = net.now
    while True:
        net.run_for(0.05)
        if len(p.matrix) == n and not p.holes():
            break
        if net.now - start > 120:
            break
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    equal = p.matrix.digest() == tm.matrix.digest()
    t1 = time.perf_counter()
    decoded = sum(
        len(it.pdu.records)
        for d in pages
        for it in decode_datagram(d)
        if hasattr(getattr(it, "pdu", None), "records")
    )  # noqa: B009
    decode_s = time.perf_counter() - t1
    return {
        "entities": n,
        "owning_hosts": hosts,
        "converged": equal,
        "wall_seconds": round(wall, 3),
        "cpu_seconds": round(cpu, 3),
        "network_seconds": round(net.now - start, 3),
        "target_seconds": 2.0,
        "reply_datagrams": len(pages),
        "reply_bytes": sum(map(len, pages)),
        "baseline_decode_only_seconds": round(decode_s, 3),
        "records_decoded": decoded,
        "ratio_to_baseline": round(wall / max(decode_s, 1e-9), 2),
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
        "target_seconds": 2.0,
        "request_objects": summary["stats"]["pdus_out"].get("request_object", 0),
        "reply_objects": summary["stats"]["pdus_in"].get("reply_object", 0),
    }


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true", help="full sizes (DYNFX_FULL=1 does the same)")
    args = ap.parse_args()
    full = args.full or os.environ.get("DYNFX_FULL") == "1"
    doc = {
        "bench": "terrain",
        "full": full,
        "ethernet": [ethernet(r, 60.0 if full else 20.0) for r in (30, 60)],
        "throughput": throughput(200_000 if full else 30_000),
        "late_joiner": late_joiner(65_535 if full else 16_384),
        "late_joiner_udp": late_joiner_udp(65_535 if full else 16_384),
    }
    print(json.dumps(doc, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
