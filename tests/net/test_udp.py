"""UDP adapters: peers, echoes, errors; the fault injector."""

from __future__ import annotations

import socket
import subprocess
import sys
import time
from typing import Any

import pytest

from dynfx.errors import UserError
from dynfx.net.udp import TransportConfig, UdpTransport, parse_addr
from dynfx.netsim.faults import FaultInjector, FaultSpec


def _recv(t: UdpTransport, timeout: float = 1.0) -> list[tuple[bytes, tuple[str, int]]]:
    end = time.monotonic() + timeout
    out: list[tuple[bytes, tuple[str, int]]] = []
    while time.monotonic() < end and not out:
        out = t.receive()
        time.sleep(0.01)
    return out


def test_unicast_sends_to_every_peer_but_itself(addrs: Any) -> None:
    a, b, c = addrs.new(), addrs.new(), addrs.new()
    ta = UdpTransport(TransportConfig("unicast", a, (a, b, c)))
    tb = UdpTransport(TransportConfig("unicast", b, (a, b, c)))
    tc = UdpTransport(TransportConfig("unicast", c, (a, b, c)))
    try:
        ta.send(b"hello")
        assert _recv(tb) == [(b"hello", a)]
        assert _recv(tc) == [(b"hello", a)]
        assert _recv(ta, 0.2) == []
        tb.send(b"just you", a)
        assert _recv(ta) == [(b"just you", b)]
        assert _recv(tc, 0.2) == []
    finally:
        for t in (ta, tb, tc):
            t.close()


def test_multicast_loops_back_and_own_echoes_are_suppressed(addrs: Any) -> None:
    port = addrs.new()[1]
    cfg = TransportConfig("multicast", ("127.0.0.1", port), group="239.255.77.1")
    try:
        ta = UdpTransport(cfg)
        tb = UdpTransport(cfg)
    except UserError as exc:
        pytest.skip(f"multicast on loopback is not available here: {exc}")
    try:
        ta.send(b"from a")
        got = _recv(tb)
        if not got:
            pytest.skip("this kernel does not loop multicast back on 127.0.0.1")
        assert got[0][0] == b"from a"
        assert _recv(ta, 0.3) == []  # a's own copy came back and was dropped
        assert ta.echoes >= 1
    finally:
        ta.close()
        tb.close()


def test_address_in_use_is_one_clear_user_error(addrs: Any) -> None:
    a = addrs.new()
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(a)
    try:
        with pytest.raises(UserError, match=r"--bind .*: address already in use"):
            UdpTransport(TransportConfig("unicast", a, (a,)))
        r = subprocess.run(
            [sys.executable, "-m", "dynfx", "terrain-manager", "--site", "1", "--host", "1",
             "--bind", f"{a[0]}:{a[1]}", "--peer", "127.0.0.1:9", "--headless", "--duration", "0"],
            capture_output=True, text=True, timeout=30,
        )  # fmt: skip
        assert r.returncode == 2
        assert r.stderr.strip().count("\n") == 0 and "address already in use" in r.stderr
        assert "Traceback" not in r.stderr
    finally:
        s.close()


def test_bad_addresses_name_the_flag() -> None:
    with pytest.raises(UserError, match="--peer"):
        parse_addr("localhost:x", "--peer")
    with pytest.raises(UserError, match="--transport"):
        TransportConfig("carrier-pigeon")


def test_fault_injector_rates_are_what_was_asked() -> None:
    inj = FaultInjector(FaultSpec(loss=0.3, duplicate=0.1, reorder=0.2, seed=4))
    copies = [len(inj.schedule(0.0)) for _ in range(20_000)]
    assert abs(copies.count(0) / 20_000 - 0.3) < 0.02
    kept = 20_000 - copies.count(0)
    assert abs(copies.count(2) / kept - 0.1) < 0.02
    again = FaultInjector(FaultSpec(loss=0.3, duplicate=0.1, reorder=0.2, seed=4))
    assert [len(again.schedule(0.0)) for _ in range(20_000)] == copies  # seeded: replayable
    with pytest.raises(ValueError):
        FaultSpec(loss=1.5)
