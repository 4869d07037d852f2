"""Process-test helpers: unique loopback addresses, dynfx processes, dumps."""

from __future__ import annotations

import json
import os
import random
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

Addr = tuple[str, int]


class Addrs:
    """Fresh loopback addresses: a random 127.a.b.0/24 per test, ports reserved by the kernel."""

    def __init__(self) -> None:
        r = random.SystemRandom()
        self.prefix = f"127.{r.randrange(1, 255)}.{r.randrange(1, 255)}"
        self.n = 0

    def new(self) -> Addr:
        self.n += 1
        ip = f"{self.prefix}.{self.n}"
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            s.bind((ip, 0))
            return (ip, s.getsockname()[1])


def fmt(a: Addr) -> str:
    return f"{a[0]}:{a[1]}"


class Procs:
    def __init__(self, tmp: Path) -> None:
        self.tmp = tmp
        self.procs: list[subprocess.Popen[bytes]] = []

    def dynfx(self, name: str, *args: str) -> subprocess.Popen[bytes]:
        out = open(self.tmp / f"{name}.out", "wb")  # noqa: SIM115 - closed with the process
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        p = subprocess.Popen(
            [sys.executable, "-m", "dynfx", *args], stdout=out, stderr=subprocess.STDOUT, env=env
        )
        self.procs.append(p)
        return p

    def stop(self, p: subprocess.Popen[bytes], timeout: float = 20.0) -> int:
        if p.poll() is None:
            p.send_signal(signal.SIGTERM)
        return p.wait(timeout)

    def close(self) -> None:
        for p in self.procs:
            if p.poll() is None:
                p.kill()
                p.wait(10)


@pytest.fixture
def addrs() -> Addrs:
    return Addrs()


@pytest.fixture
def procs(tmp_path: Path) -> Iterator[Procs]:
    ps = Procs(tmp_path)
    yield ps
    ps.close()


def load(path: Path) -> dict[str, Any]:
    doc: dict[str, Any] = json.loads(path.read_text())
    return doc


def wait_for(pred: Any, timeout: float, step: float = 0.1) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(step)
    return bool(pred())
