"""The host file (thesis ``readhostfile``): the exercise's hosts, one per line.

    # site host [ADDR:PORT]
    1 1 127.0.0.1:3000     the terrain manager
    1 10 127.0.0.10:3000
    1 11

Blank lines and ``#`` comments are ignored. An address, when given, is a unicast peer.
"""

from __future__ import annotations

import socket
from pathlib import Path

from dynfx.errors import UserError
from dynfx.sansio import Addr

HostKey = tuple[int, int]


def read_host_file(path: Path) -> tuple[list[HostKey], list[Addr]]:
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise UserError(f"--hosts {path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise UserError(f"--hosts {path}: not a text file") from None
    hosts: list[HostKey] = []
    peers: list[Addr] = []
    for n, raw in enumerate(text.splitlines(), 1):
        line = raw.split("#", 1)[0].split()
        if not line:
            continue
        where = f"--hosts {path} line {n}"
        if len(line) not in (2, 3):
            raise UserError(f"{where}: expected 'SITE HOST [ADDR:PORT]', got {raw.strip()!r}")
        try:
            site, host = int(line[0]), int(line[1])
        except ValueError:
            raise UserError(f"{where}: SITE and HOST must be whole numbers") from None
        if not (0 <= site <= 65535 and 0 <= host <= 65535):
            raise UserError(f"{where}: SITE and HOST must be 0..65535")
        hosts.append((site, host))
        if len(line) == 3:
            addr, _, port = line[2].rpartition(":")
            try:
                socket.inet_aton(addr)
                peers.append((addr, int(port)))
            except (OSError, ValueError):
                raise UserError(f"{where}: {line[2]!r} is not an IPv4 ADDR:PORT") from None
    return hosts, peers
