"""A transport that loses, duplicates and reorders what it receives (receiver-side netem).

Wrapping a host's :class:`dynfx.net.udp.UdpTransport` keeps every datagram's true source address
(unlike the relay hub), so the terrain manager's source filter works unchanged while each receiver
sees its own seeded faults. ``on_send`` lets the host see its own datagrams (a host does not
receive what it sends to its peers).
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
    ) -> None:
        self.inner = inner
        self.on_send = on_send
        self.faults = faults
        self.clock = clock
        self._held: list[tuple[float, int, bytes, Addr]] = []
        self._n = 0

    def fileno(self) -> int:
        return self.inner.fileno()

    def send(self, data: bytes, dest: Addr | None = None) -> None:
        if self.on_send is not None:
            self.on_send(data)
        self.inner.send(data, dest)

    def receive(self, limit: int = 1024) -> list[tuple[bytes, Addr]]:
        """What is due now: datagrams that arrived (and were not lost), in their delivery order."""
        now = self.clock()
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

    def close(self) -> None:
        self.inner.close()
