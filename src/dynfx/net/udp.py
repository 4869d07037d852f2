"""UDP adapters: unicast peer lists, broadcast (the thesis's Ethernet), multicast.

A transport only moves datagrams; the sans-IO engines decide what they mean. Each one:

- suppresses its own echoes (broadcast and multicast loop back to the sender): a datagram from our
  own address, or from our port with the exact bytes we sent a moment ago, is dropped;
- sends "to everyone" as the mode says: every peer of the list (never itself), the broadcast
  address, or the multicast group; replies to one host go to that host only;
- turns every local mistake (an address in use, a bad address) into one :class:`UserError` line.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import socket
import struct
from collections import deque
from dataclasses import dataclass

from dynfx.errors import UserError
from dynfx.sansio import Addr

MODES = ("unicast", "broadcast", "multicast")
RCVBUF = 8 << 20
ECHO_MEMORY = 512


def parse_addr(text: str, flag: str, default_port: int = 3000) -> Addr:
    """``ADDR:PORT`` (or ``ADDR``) as a socket address; UserError naming ``flag`` otherwise."""
    host, sep, port = text.rpartition(":")
    if not sep:
        host, port = text, str(default_port)
    try:
        p = int(port)
        socket.inet_aton(host)
    except (ValueError, OSError):
        raise UserError(
            f"{flag} {text!r}: expected an IPv4 ADDR:PORT such as 127.0.0.2:3000"
        ) from None
    if not 0 <= p <= 65535:
        raise UserError(f"{flag} {text!r}: port must be 0..65535")
    return (host, p)


#: the default broadcast address and multicast group of every tool (``--broadcast``, ``--group``)
BROADCAST = "255.255.255.255"
GROUP = "239.255.30.0"


@dataclass(frozen=True)
class TransportConfig:
    mode: str = "unicast"
    bind: Addr = ("0.0.0.0", 3000)
    peers: tuple[Addr, ...] = ()
    broadcast: str = BROADCAST
    group: str = GROUP
    ttl: int = 1
    rcvbuf: int = RCVBUF
    tap: Addr | None = None  # a logger that also gets every datagram sent to one peer (a reply)

    def __post_init__(self) -> None:
        if self.mode not in MODES:
            raise UserError(f"--transport {self.mode!r}: expected one of {', '.join(MODES)}")


class UdpTransport:
    def __init__(self, config: TransportConfig) -> None:
        self.config = config
        self._sent: deque[bytes] = deque(maxlen=ECHO_MEMORY)
        self._sent_set: dict[bytes, int] = {}
        self.echoes = 0
        self.send_errors = 0
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self._setup(sock)
        except OSError as exc:
            sock.close()
            what = "address already in use" if exc.errno == errno.EADDRINUSE else exc.strerror
            raise UserError(f"--bind {config.bind[0]}:{config.bind[1]}: {what}") from None
        self.sock = sock
        self.local: Addr = sock.getsockname()
        self.own_ip = config.bind[0] if config.bind[0] not in ("0.0.0.0", "") else None
        self.peers = tuple(p for p in config.peers if p != self.local)

    def _setup(self, sock: socket.socket) -> None:
        c = self.config
        for size in (c.rcvbuf, 1 << 20):
            try:
                sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, size)
                break
            except OSError:
                continue
        with contextlib.suppress(OSError):  # root may go past rmem_max (replies come in bursts)
            sock.setsockopt(socket.SOL_SOCKET, 33, c.rcvbuf)  # SO_RCVBUFFORCE
        if c.mode == "unicast":
            sock.bind(c.bind)
        elif c.mode == "broadcast":
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_BROADCAST, 1)
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.bind(("", c.bind[1]))  # broadcasts reach only a socket bound to any address
        else:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.bind(("", c.bind[1]))
            iface = c.bind[0] if c.bind[0] not in ("", "0.0.0.0") else "0.0.0.0"
            mreq = struct.pack("4s4s", socket.inet_aton(c.group), socket.inet_aton(iface))
            sock.setsockopt(socket.IPPROTO_IP, socket.IP_ADD_MEMBERSHIP, mreq)
            sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, c.ttl)
            sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_LOOP, 1)
            if iface != "0.0.0.0":
                sock.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton(iface))
        sock.setblocking(False)

    def fileno(self) -> int:
        return self.sock.fileno()

    def _remember(self, data: bytes) -> None:
        if self.config.mode == "unicast":
            return
        key = hashlib.blake2b(data, digest_size=12).digest()
        if len(self._sent) == self._sent.maxlen:
            old = self._sent[0]
            n = self._sent_set.get(old, 0) - 1
            if n <= 0:
                self._sent_set.pop(old, None)
            else:
                self._sent_set[old] = n
        self._sent.append(key)
        self._sent_set[key] = self._sent_set.get(key, 0) + 1

    def _is_echo(self, data: bytes, addr: Addr) -> bool:
        if addr == self.local or (self.own_ip is not None and addr == (self.own_ip, self.local[1])):
            return True
        if self.config.mode == "unicast" or addr[1] != self.local[1]:
            return False
        return hashlib.blake2b(data, digest_size=12).digest() in self._sent_set

    def send(self, data: bytes, dest: Addr | None = None) -> None:
        c = self.config
        if dest is not None:
            targets: tuple[Addr, ...] = (dest,)
        elif c.mode == "unicast":
            targets = self.peers
        elif c.mode == "broadcast":
            targets = ((c.broadcast, c.bind[1]),)
        else:
            targets = ((c.group, c.bind[1]),)
        self._remember(data)
        if dest is not None and c.tap is not None and dest != c.tap:
            targets = (dest, c.tap)  # on a shared wire a logger would see the reply too
        for t in targets:
            try:
                self.sock.sendto(data, t)
            except OSError:  # a peer that is not there yet (ECONNREFUSED), a full buffer ...
                self.send_errors += 1

    def receive(self, limit: int = 1024) -> list[tuple[bytes, Addr]]:
        """Every datagram waiting (up to ``limit``), own echoes left out."""
        out: list[tuple[bytes, Addr]] = []
        for _ in range(limit):
            try:
                data, addr = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # ICMP port unreachable reported on a later recvfrom, and the like
                continue
            if self._is_echo(data, addr):
                self.echoes += 1
                continue
            out.append((data, addr))
        return out

    def close(self) -> None:
        self.sock.close()
