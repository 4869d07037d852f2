"""Real broadcast (the thesis's Ethernet) between network namespaces joined by a bridge."""

from __future__ import annotations

import json
import random
import shutil
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

pytestmark = pytest.mark.netns


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, timeout=10)


@pytest.fixture
def lan() -> Iterator[tuple[str, list[str]]]:
    """Namespaces <tag>-br (a bridge) and <tag>-0..3, hosts 10.77.<k>.1..4 on one segment."""
    if shutil.which("ip") is None:
        pytest.skip("iproute2 'ip' is not installed")
    tag = f"dfx{random.randrange(16**5):05x}"
    k = random.randrange(1, 250)
    names = [f"{tag}-{i}" for i in range(4)]
    made: list[str] = []
    try:
        _ip("netns", "add", f"{tag}-br")
        made.append(f"{tag}-br")
        _ip("-n", f"{tag}-br", "link", "add", "br0", "type", "bridge")
        _ip("-n", f"{tag}-br", "link", "set", "br0", "up")
        for i, ns in enumerate(names):
            _ip("netns", "add", ns)
            made.append(ns)
            _ip(
                "-n",
                ns,
                "link",
                "add",
                "eth0",
                "type",
                "veth",
                "peer",
                "name",
                f"p{i}",
                "netns",
                f"{tag}-br",
            )
            _ip("-n", f"{tag}-br", "link", "set", f"p{i}", "master", "br0")
            _ip("-n", f"{tag}-br", "link", "set", f"p{i}", "up")
            _ip(
                "-n",
                ns,
                "addr",
                "add",
                f"10.77.{k}.{i + 1}/24",
                "brd",
                f"10.77.{k}.255",
                "dev",
                "eth0",
            )
            _ip("-n", ns, "link", "set", "eth0", "up")
            _ip("-n", ns, "link", "set", "lo", "up")
    except (subprocess.CalledProcessError, OSError, subprocess.TimeoutExpired) as exc:
        for ns in made:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)
        err = getattr(exc, "stderr", b"") or b""
        pytest.skip(f"cannot create network namespaces here ({err.decode().strip() or exc})")
    try:
        yield f"10.77.{k}", names
    finally:
        for ns in made:
            subprocess.run(["ip", "netns", "del", ns], capture_output=True)


@pytest.mark.parametrize("transport", ["broadcast", "multicast"])
def test_four_namespaces_terrain_manager_and_three_players(
    lan: tuple[str, list[str]], tmp_path: Path, transport: str
) -> None:
    net, names = lan
    procs: list[subprocess.Popen[bytes]] = []

    def run(ns: str, name: str, *args: str) -> subprocess.Popen[bytes]:
        out = open(tmp_path / f"{name}.out", "wb")  # noqa: SIM115
        p = subprocess.Popen(
            ["ip", "netns", "exec", ns, sys.executable, "-m", "dynfx", *args],
            stdout=out, stderr=subprocess.STDOUT,
        )  # fmt: skip
        procs.append(p)
        return p

    common = [
        "--transport",
        transport,
        "--group",
        "239.255.30.7",
        "--broadcast",
        f"{net}.255",
        "--port",
        "3000",
        "--headless",
        "--terrain",  # these tests are about the network: the thesis's flat world, short flights
        "flat",
    ]
    try:
        tm = run(names[0], "tm", "terrain-manager", "--site", "1", "--host", "1", "--bind",
                 f"{net}.1:3000", "--dump-matrix", str(tmp_path / "tm.json"), *common)  # fmt: skip
        time.sleep(0.8)
        players = []
        for i in (1, 2, 3):
            extra = (
                ["--auto-fire", "--fire-interval", "0.2", "--max-missiles", "3"] if i < 3 else []
            )
            players.append(
                run(
                    names[i],
                    f"p{i}",
                    "player",
                    "--site",
                    "1",
                    "--host",
                    str(10 + i),
                    "--terrain-manager",
                    "1:1",
                    "--bind",
                    f"{net}.{i + 1}:3000",
                    "--reconcile-interval",
                    "0.5",
                    "--missile-speed",
                    "5000",
                    "--seed",
                    str(i),
                    "--dump-matrix",
                    str(tmp_path / f"p{i}.json"),
                    *common,
                    *extra,
                )  # fmt: skip
            )
            if i == 2:
                time.sleep(4.0)  # the third joins late
        time.sleep(6.0)
        for p in [*players, tm]:
            p.terminate()
            assert p.wait(20) == 0, (tmp_path / "tm.out").read_text()[-500:]
    finally:
        for p in procs:
            if p.poll() is None:
                p.kill()
                p.wait(10)
    ref: Any = json.loads((tmp_path / "tm.json").read_text())
    assert sum(len(h["records"]) for h in ref["hosts"]) >= 4  # two shooters, three missiles each
    for i in (1, 2, 3):
        assert json.loads((tmp_path / f"p{i}.json").read_text()) == ref
        summary = json.loads((tmp_path / f"p{i}.out").read_text().strip().splitlines()[-1])
        assert summary["terrain_manager_addr"] == [f"{net}.1", 3000]  # learnt, across the LAN
        assert summary["stats"]["drops"].get("not_terrain_manager", 0) == 0
    tm_summary = json.loads((tmp_path / "tm.out").read_text().strip().splitlines()[-1])
    assert tm_summary["stats"]["drops"].get("not_terrain_manager", 0) == 0  # own echoes suppressed
