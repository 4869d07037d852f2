"""A transport that loses, duplicates and reorders what it receives (receiver-side netem), and
that a partition cuts off both ways.

Wrapping a host's :class:`dynfx.net.udp.UdpTransport` keeps every datagram's true source address
(unlike the relay hub), so the terrain manager's source filter works unchanged while each receiver
sees its own seeded faults. ``on_send`` lets the host see its own datagrams (a host does not
receive what it sends to its peers). ``cut`` says when the host is partitioned away: then nothing
it sends leaves and everything that arrives is dropped, each counted.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable

from dynfx.net.udp import UdpTransport
from dynfx.netsim.faults import FaultInjector
from dynfx.sansio import Addr


class FaultyTransport:
    """``UdpTransport`` with :class:`FaultInjector` applied to incoming datagrams."""

    def __init__(
        self,
        inner: UdpTransport,
        faults: FaultInjector,
        clock: Callable[[], float],
        on_send: Callable[[bytes], None] | None = None,
        cut: Callable[[], bool] | None = None,
    ) -> None:
        self.inner = inner
        self.on_send = on_send
        self.faults = faults
        self.clock = clock
        self.cut = cut
        self.cut_in = 0  # datagrams that arrived while the host was cut off
        self.cut_out = 0  # datagrams it sent while cut off
        self._held: list[tuple[float, int, bytes, Addr]] = []
        self._n = 0

    @property
    def local(self) -> Addr:
        return self.inner.local

    def fileno(self) -> int:
        return self.inner.fileno()

    def send(self, data: bytes, dest: Addr | None = None) -> None:
        if self.on_send is not None:
            self.on_send(data)
        if self.cut is not None and self.cut():
            self.cut_out += 1
            return
        self.inner.send(data, dest)

    def receive(self, limit: int = 1024) -> list[tuple[bytes, Addr]]:
        """What is due now: datagrams that arrived (and were not lost), in their delivery order."""
        now = self.clock()
        if self.cut is not None and self.cut():
            got = self.inner.receive(limit)
            self.cut_in += len(got)
            return []
        if self.faults.spec.clean:
            return self.inner.receive(limit)
        for data, addr in self.inner.receive(limit):
            for at in self.faults.schedule(now):
                self._n += 1
                heapq.heappush(self._held, (at, self._n, data, addr))
        out = []
        while self._held and self._held[0][0] <= now:
            _, _, data, addr = heapq.heappop(self._held)
            out.append((data, addr))
        return out

    @property
    def held(self) -> int:
        return len(self._held)

    def fault_counts(self) -> dict[str, int]:
        """What the faults did so far: lost, duplicated, reordered; cut off in and out."""
        f = self.faults
        return {
            "lost": f.lost,
            "duplicated": f.duplicated,
            "reordered": f.reordered,
            "cut_off_in": self.cut_in,
            "cut_off_out": self.cut_out,
        }

    def close(self) -> None:
        self.inner.close()
