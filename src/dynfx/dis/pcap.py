"""Captures in and out: the UDP payloads of pcap and pcapng files, and pcap files of our own.

A thin adapter (dpkt, imported lazily, parses the link, IP and UDP layers and pcapng blocks; the
classic pcap record framing is read here so that a truncated file is reported precisely). Reading
never raises for a damaged capture: what cannot be read becomes a ``problems`` line and reading
stops or goes on with the next frame. Only a file that is no capture at all raises
:class:`NotACapture`.

Frames we write follow the convention of the shared test captures (Ethernet with zero MAC
addresses, IPv4 with ID 0 and TTL 64, UDP checksum 0, snap length 65535, microsecond times), so a
capture made that way is reproduced byte for byte by decode then encode.
"""

from __future__ import annotations

import io
import struct
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import IO, Any

from dynfx.sansio import Addr

PCAP_MAGICS = {
    b"\xd4\xc3\xb2\xa1": ("<", 1e-6),
    b"\xa1\xb2\xc3\xd4": (">", 1e-6),
    b"\x4d\x3c\xb2\xa1": ("<", 1e-9),
    b"\xa1\xb2\x3c\x4d": (">", 1e-9),
}
PCAPNG_MAGIC = b"\x0a\x0d\x0d\x0a"
DLT_NULL, DLT_EN10MB, DLT_RAW, DLT_LOOP, DLT_LINUX_SLL, DLT_IPV4, DLT_IPV6 = (
    0,
    1,
    101,
    108,
    113,
    228,
    229,
)
DLT_LINUX_SLL2 = 276
DEFAULT_PORT = 3000


class NotACapture(ValueError):
    """The bytes start with neither a pcap nor a pcapng magic number."""


@dataclass(frozen=True, slots=True)
class CapturedDatagram:
    """One UDP payload of a capture, with its frame number (1-based) and capture time (s)."""

    frame: int
    time: float
    payload: bytes
    src: Addr | None = None
    dst: Addr | None = None


@dataclass
class Capture:
    datagrams: list[CapturedDatagram] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)
    frames: int = 0
    skipped: int = 0  # frames that carry no UDP payload (ARP, TCP ...)
    linktype: int = DLT_EN10MB


def is_capture(data: bytes) -> bool:
    return data[:4] in PCAP_MAGICS or data[:4] == PCAPNG_MAGIC


def read_capture(data: bytes) -> Capture:
    """Every UDP payload of a pcap or pcapng file, in capture order (any port)."""
    magic = data[:4]
    if magic in PCAP_MAGICS:
        return _read_pcap(data)
    if magic == PCAPNG_MAGIC:
        return _read_pcapng(data)
    raise NotACapture("not a pcap or pcapng file (unknown magic number)")


def _read_pcap(data: bytes) -> Capture:
    endian, unit = PCAP_MAGICS[data[:4]]
    cap = Capture()
    if len(data) < 24:
        cap.problems.append(f"truncated pcap: global header has {len(data)} of 24 bytes")
        return cap
    cap.linktype = struct.unpack_from(endian + "I", data, 20)[0] & 0x0FFFFFFF
    rec = struct.Struct(endian + "IIII")
    off = 24
    while off < len(data):
        frame = cap.frames + 1
        if len(data) - off < rec.size:
            cap.problems.append(
                f"truncated pcap: frame {frame} record header has {len(data) - off} of 16 bytes at byte {off}"
            )
            break
        sec, frac, incl, _orig = rec.unpack_from(data, off)
        off += rec.size
        if off + incl > len(data):
            cap.problems.append(
                f"truncated pcap: frame {frame} needs {incl} bytes at byte {off}, {len(data) - off} left"
            )
            break
        cap.frames += 1
        _add_frame(cap, frame, sec + frac * unit, data[off : off + incl], cap.linktype)
        off += incl
    return cap


def _read_pcapng(data: bytes) -> Capture:
    import dpkt

    cap = Capture()
    try:
        reader: Any = dpkt.pcapng.Reader(io.BytesIO(data))
    except Exception as exc:  # dpkt raises several types for a damaged section header
        cap.problems.append(f"unreadable pcapng section header: {exc}")
        return cap
    cap.linktype = int(reader.datalink())
    it = iter(reader)
    while True:
        frame = cap.frames + 1
        try:
            ts, buf = next(it)
        except StopIteration:
            break
        except Exception as exc:  # a truncated or corrupt block: nothing after it can be trusted
            cap.problems.append(
                f"truncated or corrupt pcapng block at frame {frame}: {exc or type(exc).__name__}"
            )
            break
        cap.frames += 1
        _add_frame(cap, frame, float(ts), bytes(buf), cap.linktype)
    return cap


def _add_frame(cap: Capture, frame: int, time: float, buf: bytes, linktype: int) -> None:
    try:
        got = _udp_payload(buf, linktype)
    except Exception as exc:  # dpkt's parse errors: a broken frame costs only itself
        cap.problems.append(
            f"frame {frame}: cannot parse link/IP/UDP layers ({exc or type(exc).__name__})"
        )
        return
    if got is None:
        cap.skipped += 1
        return
    payload, src, dst, problem = got
    if problem:
        cap.problems.append(f"frame {frame}: {problem}")
    cap.datagrams.append(CapturedDatagram(frame, time, payload, src, dst))


def _udp_payload(buf: bytes, linktype: int) -> tuple[bytes, Addr, Addr, str] | None:
    import socket

    import dpkt

    ip: Any
    if linktype == DLT_EN10MB:
        ip = dpkt.ethernet.Ethernet(buf).data
    elif linktype in (DLT_RAW, DLT_IPV4, DLT_IPV6, 12, 14):
        ip = dpkt.ip6.IP6(buf) if buf[:1] and buf[0] >> 4 == 6 else dpkt.ip.IP(buf)
    elif linktype in (DLT_NULL, DLT_LOOP):
        ip = dpkt.loopback.Loopback(buf).data
    elif linktype == DLT_LINUX_SLL:
        ip = dpkt.sll.SLL(buf).data
    elif linktype == DLT_LINUX_SLL2:
        ip = dpkt.sll2.SLL2(buf).data
    else:
        raise ValueError(f"link type {linktype} is not supported")
    if isinstance(ip, dpkt.ip.IP):
        family = socket.AF_INET
        if ip.mf or ip.offset:  # a fragment: its UDP header is elsewhere
            return None
    elif isinstance(ip, dpkt.ip6.IP6):
        family = socket.AF_INET6
    else:
        return None
    udp = ip.data
    if not isinstance(udp, dpkt.udp.UDP):
        return None
    payload = bytes(udp.data)
    problem = ""
    if udp.ulen >= 8 and udp.ulen - 8 < len(payload):
        payload = payload[: udp.ulen - 8]  # Ethernet minimum-frame padding
    elif udp.ulen - 8 > len(payload):
        problem = f"UDP length {udp.ulen} but {len(payload) + 8} bytes captured (snap length)"
    src = (socket.inet_ntop(family, ip.src), int(udp.sport))
    dst = (socket.inet_ntop(family, ip.dst), int(udp.dport))
    return payload, src, dst, problem


def _ipv4_checksum(header: bytes) -> int:
    s: int = sum(struct.unpack(f">{len(header) // 2}H", header))
    while s >> 16:
        s = (s & 0xFFFF) + (s >> 16)
    return ~s & 0xFFFF


LOOPBACK = "127.0.0.1"


def frame_for(
    payload: bytes,
    src_port: int = DEFAULT_PORT,
    dst_port: int = DEFAULT_PORT,
    src_ip: str = LOOPBACK,
    dst_ip: str = LOOPBACK,
) -> bytes:
    """Ethernet + IPv4 (127.0.0.1 -> 127.0.0.1 unless told) + UDP around one datagram."""
    import socket

    udp = struct.pack(">HHHH", src_port, dst_port, 8 + len(payload), 0) + payload
    total = 20 + len(udp)
    if total > 0xFFFF:
        raise ValueError(f"a {len(payload)}-byte datagram does not fit one IPv4 packet")
    ip = bytearray(
        struct.pack(
            ">BBHHHBBH4s4s",
            0x45,
            0,
            total,
            0,
            0,
            64,
            17,
            0,
            socket.inet_aton(src_ip),
            socket.inet_aton(dst_ip),
        )  # fmt: skip
    )
    struct.pack_into(">H", ip, 10, _ipv4_checksum(bytes(ip)))
    return bytes(12) + b"\x08\x00" + bytes(ip) + udp


def write_pcap(
    out: IO[bytes],
    datagrams: Iterable[tuple[float, bytes] | tuple[float, bytes, Addr, Addr]],
    port: int = DEFAULT_PORT,
) -> int:
    """Write a pcap of ``(time, payload)`` or ``(time, payload, source, destination)`` datagrams
    (the two-field form is loopback, ``port`` to ``port``); returns the number of frames written."""
    out.write(struct.pack("<IHHiIII", 0xA1B2C3D4, 2, 4, 0, 0, 0xFFFF, DLT_EN10MB))
    n = 0
    for item in datagrams:
        if len(item) == 4:
            t, payload, src, dst = item
            frame = frame_for(payload, src[1], dst[1], src[0], dst[0])
        else:
            t, payload = item[0], item[1]
            frame = frame_for(payload, port, port)
        usec_total = round(t * 1e6)
        sec, usec = divmod(usec_total, 1_000_000)
        out.write(struct.pack("<IIII", sec & 0xFFFFFFFF, usec, len(frame), len(frame)))
        out.write(frame)
        n += 1
    return n
