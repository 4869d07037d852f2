"""An in-memory network on a fake clock: engines exchange datagrams through it, with faults.

Tests (and in-process exercises) join a terrain manager and players exactly as UDP would: a
datagram to ``None`` reaches every other node, one to an address reaches that node. Each link
direction may have its own :class:`dynfx.netsim.faults.FaultSpec`, and each node one for all it
receives (:meth:`SimNet.set_inbound`: receiver-side faults, as :mod:`dynfx.net.faulty` applies them
to a real socket). Time only moves when :meth:`run` moves it, to the next delivery or timer, so a
run is exact and reproducible. :meth:`SimNet.crash` takes a node away as SIGKILL would: what it
had sent that is still on the way and what is on the way to it are lost with it.

Two hooks let a test or a benchmark watch or steer the wire without reaching inside: ``send_tap``
sees each datagram once, as its engine hands it over (``dst`` ``None`` for a broadcast); ``drop``
is asked once per destination (a broadcast: for each other node) and may lose the datagram there,
before the link's faults see it; ``tap`` sees each delivery.
"""

from __future__ import annotations

import heapq
from collections.abc import Callable

from dynfx.netsim.faults import FaultInjector, FaultSpec
from dynfx.sansio import Addr, Engine

#: ``(now, src, dst, data)``: one delivery (``tap``)
Tap = Callable[[float, Addr, Addr, bytes], None]
#: ``(now, src, dst, data)``: one datagram as its engine sends it, ``dst`` ``None`` for everyone
SendTap = Callable[[float, Addr, Addr | None, bytes], None]
#: ``(now, src, dst, data) -> lose it?``: one datagram posted to one destination
Drop = Callable[[float, Addr, Addr, bytes], bool]


class SimNet:
    def __init__(
        self,
        latency: float = 0.001,
        faults: FaultSpec | None = None,
        *,
        drop: Drop | None = None,
    ) -> None:
        self.now = 0.0
        self.latency = latency
        self.nodes: dict[Addr, Engine] = {}
        self.default = FaultInjector(faults or FaultSpec())
        self.links: dict[tuple[Addr, Addr], FaultInjector] = {}
        self.inbound: dict[Addr, FaultInjector] = {}
        self._queue: list[tuple[float, int, bytes, Addr, Addr]] = []
        self._n = 0
        self.delivered = 0
        self.wire_bytes = 0
        self.wire_datagrams = 0
        self.dropped = 0  # datagrams ``drop`` lost (the faults count their own losses)
        #: sees each delivery, just before the destination engine receives it
        self.tap: Tap | None = None
        #: sees each datagram an engine sends, once, before it is posted (``dst`` None: to all)
        self.send_tap: SendTap | None = None
        #: asked about each datagram posted to one destination; True loses it there. A lost one
        #: never reaches the link's faults, so it draws nothing from their seeded RNG.
        self.drop: Drop | None = drop
        self.down: set[Addr] = set()  # nodes that neither send nor receive (crashed, partitioned)

    def add(self, addr: Addr, engine: Engine) -> Engine:
        self.nodes[addr] = engine
        return engine

    def remove(self, addr: Addr) -> None:
        self.nodes.pop(addr, None)

    def crash(self, addr: Addr) -> None:
        """Remove ``addr`` at once, with every datagram still queued from it or to it."""
        self.nodes.pop(addr, None)
        kept = [q for q in self._queue if q[3] != addr and q[4] != addr]
        if len(kept) != len(self._queue):
            heapq.heapify(kept)
            self._queue = kept

    def set_link(self, src: Addr, dst: Addr, spec: FaultSpec) -> None:
        self.links[(src, dst)] = FaultInjector(spec)

    def set_inbound(self, dst: Addr, spec: FaultSpec) -> FaultInjector:
        """Faults on everything ``dst`` receives (a link's own faults come first); returns the
        injector, whose counters say what it did."""
        inj = self.inbound[dst] = FaultInjector(spec)
        return inj

    def _post(self, data: bytes, src: Addr, dst: Addr) -> None:
        if self.drop is not None and self.drop(self.now, src, dst, data):
            self.dropped += 1
            return
        inj = self.links.get((src, dst)) or self.inbound.get(dst) or self.default
        for t in inj.schedule(self.now):
            self._n += 1
            heapq.heappush(self._queue, (t + self.latency, self._n, data, src, dst))

    def _collect(self) -> None:
        for addr, eng in list(self.nodes.items()):
            if addr in self.down:
                continue
            for data, dest in eng.datagrams_to_send(self.now):
                self.wire_bytes += len(data)
                self.wire_datagrams += 1
                if self.send_tap is not None:
                    self.send_tap(self.now, addr, dest, data)
                if dest is None:
                    for other in self.nodes:
                        if other != addr:
                            self._post(data, addr, other)
                else:
                    self._post(data, addr, dest)

    def step(self, until: float) -> bool:
        """Advance to the next delivery or timer (not beyond ``until``); False when idle."""
        self._collect()
        t = until
        if self._queue:
            t = min(t, self._queue[0][0])
        for addr, eng in self.nodes.items():
            if addr in self.down:
                continue
            nt = eng.next_timer()
            if nt is not None:
                t = min(t, max(nt, self.now))
        if t > until:
            return False
        self.now = max(self.now, t)
        while self._queue and self._queue[0][0] <= self.now:
            _, _, data, src, dst = heapq.heappop(self._queue)
            target = self.nodes.get(dst)
            if target is None or dst in self.down:
                continue
            if self.tap is not None:
                self.tap(self.now, src, dst, data)
            target.receive_datagram(data, src, self.now)
            self.delivered += 1
        for addr, eng in self.nodes.items():
            if addr in self.down:
                continue
            nt = eng.next_timer()
            if nt is not None and nt <= self.now:
                eng.handle_timer(self.now)
        self._collect()
        return self.now < until

    def run(self, until: float, max_steps: int = 10_000_000) -> None:
        """Run until ``until`` (fake seconds)."""
        stuck = 0
        for _ in range(max_steps):
            before = (self.now, self.delivered)
            if not self.step(until):
                break
            stuck = stuck + 1 if (self.now, self.delivered) == before else 0
            if stuck > 1000:
                raise RuntimeError(f"SimNet: a timer at t={self.now} never advances")
        self.now = max(self.now, until)
        self._collect()

    def run_for(self, seconds: float) -> None:
        self.run(self.now + seconds)


class Hub:
    """The fault-injecting relay (:mod:`dynfx.net.relay`) as a node of the in-memory network:
    what one member sends to the hub goes to every other member, each copy through the faults.
    Members send everything to the hub (wrap them with :func:`via`)."""

    def __init__(self, members: list[Addr], faults: FaultSpec) -> None:
        self.members = members
        self.faults = FaultInjector(faults)
        self._held: list[tuple[float, int, bytes, Addr]] = []
        self._n = 0

    def receive_datagram(self, data: bytes, addr: Addr, now: float) -> None:
        for m in self.members:
            if m != addr:
                for t in self.faults.schedule(now):
                    self._n += 1
                    heapq.heappush(self._held, (t, self._n, data, m))

    def datagrams_to_send(self, now: float) -> list[tuple[bytes, Addr | None]]:
        out: list[tuple[bytes, Addr | None]] = []
        while self._held and self._held[0][0] <= now:
            _, _, data, m = heapq.heappop(self._held)
            out.append((data, m))
        return out

    def next_timer(self) -> float | None:
        return self._held[0][0] if self._held else None

    def handle_timer(self, now: float) -> None:
        pass


class _Via:
    def __init__(self, engine: Engine, hub: Addr) -> None:
        self.engine = engine
        self.hub = hub

    def receive_datagram(self, data: bytes, addr: Addr, now: float) -> None:
        self.engine.receive_datagram(data, addr, now)

    def datagrams_to_send(self, now: float) -> list[tuple[bytes, Addr | None]]:
        return [(d, self.hub) for d, _ in self.engine.datagrams_to_send(now)]

    def next_timer(self) -> float | None:
        return self.engine.next_timer()

    def handle_timer(self, now: float) -> None:
        self.engine.handle_timer(now)


def via(engine: Engine, hub: Addr) -> Engine:
    """``engine`` with everything it sends addressed to ``hub`` (its only peer)."""
    return _Via(engine, hub)
