"""A fault-injecting UDP relay: a hub that forwards every datagram to every other member with
seeded loss, duplication, reordering and delay (``tc netem`` is not available here).

Members send to the relay (list it as their only ``--peer``); the relay forwards what it hears
from one member to all the others. Members therefore see the relay's address as every datagram's
source: run the terrain manager's source-address filter without a configured address behind it.

    dynfx relay --listen 127.0.0.50:4000 --member 127.0.0.1:3000 \
        --member 127.0.0.2:3000 --loss 0.3 --duplicate 0.1 --reorder 0.2 --seed 7
"""

from __future__ import annotations

import heapq
import select
import time
from collections.abc import Sequence
from typing import Any

from dynfx.net.udp import TransportConfig, UdpTransport
from dynfx.netsim.faults import FaultInjector, FaultSpec
from dynfx.sansio import Addr


class Relay:
    def __init__(self, listen: Addr, members: Sequence[Addr], faults: FaultSpec) -> None:
        self.transport = UdpTransport(TransportConfig("unicast", listen))
        self.members = tuple(members)
        self.faults = FaultInjector(faults)
        self._held: list[tuple[float, int, bytes, Addr]] = []
        self._n = 0
        self.received = 0
        self.forwarded = 0

    @property
    def address(self) -> Addr:
        return self.transport.local

    def poll(self, timeout: float) -> None:
        now = time.monotonic()
        if self._held:
            timeout = max(0.0, min(timeout, self._held[0][0] - now))
        ready, _, _ = select.select([self.transport.fileno()], [], [], timeout)
        now = time.monotonic()
        if ready:
            for data, src in self.transport.receive():
                self.received += 1
                for dst in self.members:
                    if dst == src:
                        continue
                    for t in self.faults.schedule(now):
                        self._n += 1
                        heapq.heappush(self._held, (t, self._n, data, dst))
        now = time.monotonic()
        while self._held and self._held[0][0] <= now:
            _, _, data, dst = heapq.heappop(self._held)
            self.transport.send(data, dst)
            self.forwarded += 1

    def stats(self) -> dict[str, Any]:
        f = self.faults
        return {
            "received": self.received,
            "forwarded": self.forwarded,
            "lost": f.lost,
            "duplicated": f.duplicated,
            "reordered": f.reordered,
        }
