"""The capture tap: a passive host in every peer list that keeps each datagram it hears.

On one machine with unicast peer lists there is no shared wire to sniff without privileges, so every
host also sends to the tap — exactly what a DIS logger on a LAN sees. The tap never sends. It keeps
the datagrams in memory (an exercise of minutes is a few megabytes) and writes them as pcap at the end.
"""

from __future__ import annotations

import selectors
import socket
import time
from pathlib import Path

from dynfx.errors import UserError
from dynfx.exercise.report import Datagram
from dynfx.sansio import Addr


class CaptureTap:
    """Bind ``address`` and record every datagram received, stamped relative to ``t0``."""

    def __init__(self, address: Addr, t0: float) -> None:
        self.address = address
        self.t0 = t0
        self.datagrams: list[Datagram] = []
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
        try:
            self.sock.bind(address)
        except OSError as exc:
            self.sock.close()
            raise UserError(
                f"the capture tap cannot bind {address[0]}:{address[1]} ({exc.strerror}): is another "
                "exercise running there? Use --address-base to move this one"
            ) from None
        self.sock.setblocking(False)

    def poll(self, timeout: float = 0.0) -> int:
        """Read what has arrived (waiting up to ``timeout`` seconds for the first); returns the count."""
        n = 0
        sel = selectors.DefaultSelector()
        sel.register(self.sock, selectors.EVENT_READ)
        try:
            if not sel.select(timeout):
                return 0
        finally:
            sel.close()
        while True:
            try:
                data, src = self.sock.recvfrom(65535)
            except BlockingIOError:
                return n
            self.datagrams.append(Datagram(time.monotonic() - self.t0, src, self.address, data))
            n += 1

    def close(self) -> None:
        self.sock.close()


def write_pcap(datagrams: list[Datagram], path: Path, epoch: float) -> Path:
    """Write ``datagrams`` as a classic pcap (Ethernet/IPv4/UDP), timestamps from ``epoch``."""
    from dynfx.dis.pcap import write_pcap as write

    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("wb") as f:
        write(f, [(epoch + d.t, d.payload, d.src, d.dst) for d in datagrams])
    return path


def pdu_type_names(payload: bytes) -> list[str]:
    """Names of the PDUs a datagram carries, by walking the length fields (a bad one ends the walk)."""
    from dynfx.dis import Decoded, decode_datagram

    names = []
    for item in decode_datagram(payload):
        if isinstance(item, Decoded):
            names.append(type(item.pdu).__name__)
        else:
            names.append("decode_error")
    return names
