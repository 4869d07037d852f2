"""The thin loop between a sans-IO engine and a transport: receive, timers, send, wait."""

from __future__ import annotations

import select
import time
from collections.abc import Callable

from dynfx.sansio import Addr, Engine, Transport


class Pump:
    def __init__(
        self,
        engine: Engine,
        transport: Transport,
        clock: Callable[[], float] = time.monotonic,
        on_datagram: Callable[[bytes, Addr, float], None] | None = None,
    ) -> None:
        self.engine = engine
        self.transport = transport
        self.clock = clock
        self.on_datagram = on_datagram

    def poll(self, timeout: float = 0.0) -> int:
        """One round: wait at most ``timeout`` (less when a timer is due), receive everything
        waiting, run due timers, send what the engine has. Returns datagrams received."""
        now = self.clock()
        nt = self.engine.next_timer()
        wait = timeout if nt is None else max(0.0, min(timeout, nt - now))
        n = 0
        if wait > 0:
            ready, _, _ = select.select([self.transport.fileno()], [], [], wait)
        else:
            ready = [True]
        if ready:
            batch = self.transport.receive()
            now = self.clock()
            if self.on_datagram is not None:
                for data, addr in batch:
                    self.on_datagram(data, addr, now)
            receive_all = getattr(self.engine, "receive_datagrams", None)
            if receive_all is not None:  # an engine that takes a round at once (in batch)
                receive_all(batch, now)
            else:
                for data, addr in batch:
                    self.engine.receive_datagram(data, addr, now)
            n = len(batch)
        now = self.clock()
        nt = self.engine.next_timer()
        if nt is not None and nt <= now:
            self.engine.handle_timer(now)
        for data, dest in self.engine.datagrams_to_send(now):
            self.transport.send(data, dest)
        return n

    def run(self, duration: float | None = None, stop: Callable[[], bool] = lambda: False) -> None:
        end = None if duration is None else self.clock() + duration
        while not stop():
            now = self.clock()
            if end is not None and now >= end:
                break
            self.poll(0.05 if end is None else max(0.0, min(0.05, end - now)))
