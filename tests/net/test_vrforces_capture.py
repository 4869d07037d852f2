"""Issue 12's must-show: the VR-Forces capture replayed to a terrain manager and a stealth view.

docs/interop.md, "Bringing a recorded VR-Forces exercise to dynfx", runs the same commands.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from tests.net.conftest import Addr, Addrs, Procs, fmt, load

CAPTURE = "dis/kdis_vrforces310_log1_dis5.pcap"  # under ../shared/data
#: where that exercise took place, and a flat ground wide enough to hold it
WORLD = ("--terrain", "flat", "--origin", "36.002", "-122.994", "--extent", "20000")
EXERCISE = "1"  # the capture's exercise ID (dynfx pdu decode: header.exercise_id)
SPEED = "8"
DEACTIVATED = 1 << 23
DESTROYED = 3  # appearance damage bits 3-4
VEHICLE_HULK, APPEARANCE_DESTROYED = 10, 6
TOLERANCE_M = 3.0


def last_entity_states(capture: Path) -> dict[tuple[int, ...], dict[str, Any]]:
    """Each entity's last Entity State in ``capture``, as `dynfx pdu decode` prints it."""
    out = subprocess.run(
        [sys.executable, "-m", "dynfx", "pdu", "decode", str(capture)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    last: dict[tuple[int, ...], dict[str, Any]] = {}
    for line in out.splitlines():
        pdu = json.loads(line)
        if pdu["pdu_name"] == "entity_state":
            last[tuple(pdu["entity_id"])] = pdu
    return last


def dead_reckoned(es: dict[str, Any], dt: float) -> list[float]:
    """The Entity State's location ``dt`` s later: location + velocity dt (+ acceleration dt^2/2
    for the algorithms that use it: 4, 5, 8, 9), as IEEE 1278.1 Annex E states it."""
    alg = es["dead_reckoning"]["algorithm"]
    p, v = es["location"], es["linear_velocity"]
    a = es["dead_reckoning"]["linear_acceleration"] if alg in (4, 5, 8, 9) else [0.0] * 3
    if alg <= 1:
        return list(p)
    return [p[i] + v[i] * dt + 0.5 * a[i] * dt * dt for i in range(3)]


def bound(at: Addr) -> bool:
    """Whether a UDP socket is bound to ``at`` on this machine (its process is listening)."""
    a, b, c, d = (int(v) for v in at[0].split("."))
    want = f"{d:02X}{c:02X}{b:02X}{a:02X}:{at[1]:04X}"
    lines = Path("/proc/net/udp").read_text().splitlines()[1:]
    return any(line.split()[1] == want for line in lines)


def wait_bound(*ats: Addr, timeout: float = 60.0) -> None:
    """Until every address is bound, however long a loaded machine takes to start a process."""
    end = time.monotonic() + timeout
    while not all(bound(a) for a in ats):
        assert time.monotonic() < end, f"not listening after {timeout} s: {ats}"
        time.sleep(0.05)


def view(procs: Procs, name: str, at: Addr, tm: Addr, tmp: Path, *more: str) -> Any:
    return procs.dynfx(
        name, "view", "--headless", "--exercise", EXERCISE, "--bind", fmt(at), *WORLD, *more,
        "--terrain-manager", "1:1", "--terrain-manager-addr", fmt(tm),
        "--dump-entities", str(tmp / f"{name}-entities.json"),
        "--dump-matrix", str(tmp / f"{name}-matrix.json"),
    )  # fmt: skip


def replay(procs: Procs, name: str, capture: Path, to: Addr) -> Any:
    return procs.dynfx(name, "pdu", "replay", str(capture), "--to", fmt(to), "--speed", SPEED)


def wrecks(matrix: dict[str, Any]) -> list[dict[str, Any]]:
    return [
        r
        for h in matrix["hosts"]
        for r in h["records"]
        if r["object_type"] == VEHICLE_HULK and r["appearance"] == APPEARANCE_DESTROYED
    ]


def test_vrforces_capture_to_terrain_manager_and_views(
    addrs: Addrs, procs: Procs, tmp_path: Path, shared_data: Path
) -> None:
    capture = shared_data / CAPTURE
    expected = last_entity_states(capture)
    tm_a, view_a, late_a = addrs.new(), addrs.new(), addrs.new()
    tm = procs.dynfx(
        "tm", "terrain-manager", "--site", "1", "--host", "1", "--headless", "--exercise",
        EXERCISE, "--bind", fmt(tm_a), "--peer", fmt(view_a), *WORLD,
        "--dump-matrix", str(tmp_path / "tm.json"),
    )  # fmt: skip
    live = view(procs, "view", view_a, tm_a, tmp_path)
    wait_bound(tm_a, view_a)
    replays = [
        replay(procs, f"replay-{n}", capture, a) for n, a in (("tm", tm_a), ("view", view_a))
    ]
    for r in replays:
        assert r.wait(30) == 0, (tmp_path / "replay-tm.out").read_text()[-800:]
    # the late view joins and reconciles for 2.5 s of its own, however long it takes to start
    late = view(procs, "late", late_a, tm_a, tmp_path, "--duration", "2.5")
    assert late.wait(90) == 0, (tmp_path / "late.out").read_text()[-800:]
    assert procs.stop(live) == 0
    assert procs.stop(tm) == 0

    dump = load(tmp_path / "view-entities.json")
    seen = {tuple(e["entity_id"]): e for e in dump["entities"]}
    alive = {k: es for k, es in expected.items() if not es["appearance"] & DEACTIVATED}
    assert set(seen) == set(alive), (tmp_path / "view.out").read_text()[-800:]
    for eid, es in alive.items():
        e = seen[eid]
        assert e["reported_location"] == es["location"], eid  # its last Entity State was heard
        want = dead_reckoned(es, e["last_heard_s_ago"])
        off = sum((a - b) ** 2 for a, b in zip(e["location"], want, strict=True)) ** 0.5
        assert off < TOLERANCE_M, (eid, e["marking"], off)

    tank = next(k for k, es in alive.items() if es["marking"]["text"].startswith("M1A2"))
    assert (alive[tank]["appearance"] >> 3) & 3 == DESTROYED
    assert seen[tank]["damage"] == "destroyed"
    ref = load(tmp_path / "tm.json")
    hulks = wrecks(ref)
    assert len(hulks) == 1, (tmp_path / "tm.out").read_text()[-800:]
    owner = next(h for h in ref["hosts"] if hulks[0] in h["records"])
    assert (owner["site"], owner["host"]) == tank[:2]  # owned by the tank's own simulator
    # the live view (live Create/Modify) and the late one (reconciliation) hold the same terrain
    assert load(tmp_path / "view-matrix.json") == ref, (tmp_path / "view.out").read_text()[-800:]
    assert load(tmp_path / "late-matrix.json") == ref, (tmp_path / "late.out").read_text()[-800:]
    summary = json.loads((tmp_path / "late.out").read_text().splitlines()[-1])
    assert set(summary["pdus_out"]) <= {"request_id", "request_object"}  # passive
    assert summary["holes"] == 0
