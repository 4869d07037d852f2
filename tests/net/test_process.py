"""A terrain manager and three players, each its own process, over real UDP on loopback."""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

Addrs = Procs = Any  # fixtures from tests/net/conftest.py


def fmt(a: tuple[str, int]) -> str:
    return f"{a[0]}:{a[1]}"


def load(path: Path) -> Any:
    return json.loads(path.read_text())


# these tests are about the network: the thesis's flat world (level ground, short flights)
def _player_args(
    i: int, me: tuple[str, int], peers: list[str], dump: Path, *extra: str
) -> list[str]:
    args = ["player", "--site", "1", "--host", str(10 + i), "--terrain-manager", "1:1",
            "--bind", fmt(me), "--headless", "--dump-matrix", str(dump), "--seed", str(i),
            "--reconcile-interval", "0.5", "--missile-speed", "5000",
            "--terrain", "flat"]  # fmt: skip
    for p in peers:
        args += ["--peer", p]
    return args + list(extra)


def _exercise(tmp: Path, addrs: Addrs, procs: Procs, relay: bool) -> None:
    tm_a = addrs.new()
    ps_a = [addrs.new() for _ in range(3)]
    everyone = [tm_a, *ps_a]
    if relay:
        hub = addrs.new()
        import subprocess
        import sys

        r = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "dynfx",
                "relay",
                "--listen",
                fmt(hub),
                "--loss",
                "0.3",
                "--duplicate",
                "0.1",
                "--reorder",
                "0.3",
                "--seed",
                "5",
                "--stats",
                str(tmp / "relay.json"),
                *[x for a in everyone for x in ("--member", fmt(a))],
            ]  # fmt: skip
        )
        procs.procs.append(r)
        peers_of = {a: [fmt(hub)] for a in everyone}
    else:
        peers_of = {a: [fmt(b) for b in everyone if b != a] for a in everyone}
    tm = procs.dynfx(
        "tm", "terrain-manager", "--site", "1", "--host", "1", "--bind", fmt(tm_a), "--headless",
        "--db", str(tmp / "tm.db"), "--dump-matrix", str(tmp / "tm.json"), "--terrain", "flat",
        *[x for p in peers_of[tm_a] for x in ("--peer", p)],
    )  # fmt: skip
    time.sleep(0.8)
    fire = ["--auto-fire", "--fire-interval", "0.2", "--max-missiles", "4"]
    players = [
        procs.dynfx(
            f"p{i}", *_player_args(i, ps_a[i], peers_of[ps_a[i]], tmp / f"p{i}.json", *fire)
        )
        for i in range(2)
    ]
    time.sleep(4.0)  # the third player joins late, after craters exist
    players.append(procs.dynfx("p2", *_player_args(2, ps_a[2], peers_of[ps_a[2]], tmp / "p2.json")))
    time.sleep(12.0 if relay else 9.0)  # slack for a loaded 2-core machine
    for p in players:
        assert procs.stop(p) == 0
    assert procs.stop(tm) == 0
    if relay:
        assert procs.stop(r) == 0
        counters = load(tmp / "relay.json")
        assert counters["lost"] > 0 and counters["duplicated"] > 0 and counters["reordered"] > 0
    ref = load(tmp / "tm.json")
    craters = [r for h in ref["hosts"] for r in h["records"] if r["object_type"] == 1]
    # 8 detonations; through the relay each reaches the terrain manager with probability 0.7
    assert len(craters) >= (1 if relay else 8), (tmp / "tm.out").read_text()[-1500:]
    for i in range(3):
        summary = (tmp / f"p{i}.out").read_text()[-1500:]
        assert load(tmp / f"p{i}.json") == ref, (
            f"player {i} differs from the terrain manager: {summary}"
        )
    late = (tmp / "p2.out").read_text()
    assert '"holes": 0' in late and '"request_object"' in late


def test_terrain_manager_and_three_players_one_late_converge(
    tmp_path: Path, addrs: Addrs, procs: Procs
) -> None:
    _exercise(tmp_path, addrs, procs, relay=False)


def test_converge_through_a_relay_dropping_duplicating_and_reordering(
    tmp_path: Path, addrs: Addrs, procs: Procs
) -> None:
    _exercise(tmp_path, addrs, procs, relay=True)
