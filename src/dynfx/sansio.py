"""The sans-IO contract, in one place: what an engine is, what a transport is, what an address is.

Engines (the terrain manager, the player, the fault hub) never touch a socket or a clock; adapters
(:mod:`dynfx.net.pump`, :class:`dynfx.netsim.simnet.SimNet`) move their datagrams and pass them the
time. Everything that speaks of either names these types, so there is one definition of each.
"""

from __future__ import annotations

from typing import Protocol

#: an IPv4 socket address, ``("127.0.0.1", 3000)``
Addr = tuple[str, int]
#: a datagram and where it goes; ``None``: to everyone in the exercise
Outgoing = tuple[bytes, Addr | None]


class Engine(Protocol):
    """A sans-IO protocol engine (the aioquic habit): feed datagrams and time, take datagrams."""

    def receive_datagram(self, data: bytes, addr: Addr, now: float) -> None: ...
    def datagrams_to_send(self, now: float) -> list[Outgoing]: ...
    def next_timer(self) -> float | None: ...
    def handle_timer(self, now: float) -> None: ...


class Transport(Protocol):
    """What moves datagrams for an engine: a UDP socket, or a wrapper of one."""

    def fileno(self) -> int: ...
    def send(self, data: bytes, dest: Addr | None = None) -> None: ...
    def receive(self, limit: int = 1024) -> list[tuple[bytes, Addr]]: ...
