"""``dynfx relay`` (hidden): the fault-injecting UDP relay between real processes."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest


def test_help(help_of: Callable[..., str]) -> None:
    text = help_of("relay")
    for flag in ("--listen ADDR:PORT", "--member ADDR:PORT", "--loss", "--duplicate", "--reorder",
                 "--delay", "--jitter", "--seed", "--duration", "--stats PATH"):  # fmt: skip
        assert flag in text, flag


def _free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port: int = s.getsockname()[1]
        return port


def test_forwards_to_the_other_members_and_writes_its_counters(tmp_path: Path) -> None:
    member = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sender = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    member.bind(("127.0.0.1", 0))
    sender.bind(("127.0.0.1", 0))
    member.settimeout(0.1)
    relay_addr = ("127.0.0.1", _free_port())
    stats = tmp_path / "relay.json"
    members = [f"127.0.0.1:{member.getsockname()[1]}", f"127.0.0.1:{sender.getsockname()[1]}"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "dynfx", "relay", "--listen", "{}:{}".format(*relay_addr),
         "--member", members[0], "--member", members[1], "--duration", "60", "--stats", str(stats)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        got = None
        deadline = time.monotonic() + 30.0
        while got is None and time.monotonic() < deadline:  # until the relay has bound
            sender.sendto(b"hello", relay_addr)
            try:
                got = member.recvfrom(2048)
            except TimeoutError:
                continue
        time.sleep(0.3)  # the copies still in flight arrive
        proc.send_signal(signal.SIGTERM)  # it stops, and writes its counters on the way out
        out, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
        member.close()
        sender.close()
    assert got is not None and got[0] == b"hello" and got[1] == relay_addr
    assert proc.returncode == 0 and "Traceback" not in err, err
    counters = json.loads(stats.read_text())
    assert counters["received"] >= 1 and counters["forwarded"] >= 1 and counters["lost"] == 0
    # nothing goes back to the sender, who is a member too
    assert counters["forwarded"] == counters["received"]


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--loss", "2"], ("--loss must be a probability 0..1", "2")),
        (["--duplicate", "-0.1"], ("--duplicate",)),
        (["--reorder", "1.5"], ("--reorder",)),
        (["--delay", "-1"], ("--delay must be >= 0",)),
        (["--jitter", "-1"], ("--jitter must be >= 0",)),
        (["--duration", "-1"], ("--duration must be >= 0",)),
        (["--stats", "/no/such/dir/relay.json"], ("--stats", "does not exist")),
        (["--member", "bad"], ("--member 'bad'", "ADDR:PORT")),
    ],
)
def test_bad_flags_are_one_line_before_anything_runs(
    args: list[str],
    needles: tuple[str, ...],
    dynfx: Callable[..., Any],
    one_line_error: Callable[..., str],
) -> None:
    r = dynfx("relay", "--listen", "127.0.0.1:0", "--duration", "0", *args)
    one_line_error(r, *needles)


def test_bad_listen_address_is_one_line(
    cli: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    one_line_error(cli("relay", "--listen", "nonsense", "--duration", "0"), "--listen 'nonsense'")


def test_listen_is_required(cli: Callable[..., Any], usage_error: Callable[..., str]) -> None:
    usage_error(cli("relay"), "--listen")
    usage_error(cli("relay", "--listen", "127.0.0.1:0", "--loss", "lots"), "--loss")
