"""Datagrams <-> PDUs: bundles split on the length field; one bad PDU costs only itself.

``decode_datagram`` never raises for remote data. Each PDU becomes a :class:`Decoded`, or a
:class:`DecodeError` that names the PDU type, the offset and what was wrong. When a header itself
cannot be trusted (too short, unknown version, a length that lies) the rest of the datagram is one
error, because no later PDU boundary can be found.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any

from dynfx.dis._fast import builder
from dynfx.dis._wire import Malformed
from dynfx.dis.enums import pdu_name
from dynfx.dis.errors import FieldError
from dynfx.dis.header import HEADER, HEADER_SIZE, MAX_VERSION, MIN_VERSION, Header, _fast_header
from dynfx.dis.registry import BY_CLASS, BY_TYPE
from dynfx.dis.unknown import UnknownPdu

MAX_DIS_PDU = 8192  # DIS's own cap on a PDU; a datagram may not exceed the configured maximum
DEFAULT_MAX_DATAGRAM = 1472  # Ethernet MTU 1500 - IPv4 20 - UDP 8: no IP fragmentation


@dataclass(frozen=True, slots=True)
class Decoded:
    """One PDU of a datagram: its header, its model and its offset in the datagram."""

    header: Header
    pdu: Any
    offset: int

    @property
    def name(self) -> str:
        return str(getattr(self.pdu, "NAME", "unknown"))


@dataclass(frozen=True, slots=True)
class DecodeError:
    """A PDU (or the tail of a datagram) that could not be decoded.

    ``kind`` is one of ``short`` (fewer bytes than a header), ``version``, ``length`` (a length field
    that disagrees with the layout or is below 12), ``truncated`` (the length field runs past the
    datagram), ``count`` (a count that disagrees with its list), ``value`` or ``internal``.
    ``offset`` is the PDU's offset in the datagram, ``field_offset`` the offending field's offset in
    the PDU, ``data`` the bytes skipped.
    """

    pdu_type: int | None
    offset: int
    reason: str
    kind: str
    field_offset: int = 0
    data: bytes = b""

    def __str__(self) -> str:
        what = (
            "PDU"
            if self.pdu_type is None
            else f"PDU type {self.pdu_type} ({pdu_name(self.pdu_type)})"
        )
        return f"{what} at offset {self.offset}: {self.reason}"


Item = Decoded | DecodeError


@dataclass
class DecodeStats:
    """Running counts over many datagrams: PDUs by type name, errors by kind."""

    datagrams: int = 0
    pdus: Counter[str] = field(default_factory=Counter)
    errors: Counter[str] = field(default_factory=Counter)

    def add(self, items: Iterable[Item]) -> None:
        self.datagrams += 1
        for it in items:
            if isinstance(it, DecodeError):
                self.errors[it.kind] += 1
            else:
                self.pdus[it.name] += 1


_decoded = builder(Decoded)
_unknown = builder(UnknownPdu)
_unpack_header = HEADER.unpack_from


def decode_datagram(
    data: bytes | bytearray | memoryview, stats: DecodeStats | None = None
) -> list[Item]:
    """Every PDU of one datagram, in order; never raises for malformed input."""
    buf = bytes(data)
    n = len(buf)
    out: list[Item] = []
    off = 0
    while off < n:
        left = n - off
        if left < HEADER_SIZE:
            ptype = buf[off + 2] if left > 2 else None
            out.append(
                DecodeError(
                    ptype,
                    off,
                    f"{left} bytes left, shorter than the 12-byte header",
                    "short",
                    0,
                    buf[off:],
                )
            )
            break
        version, exercise, ptype, family, ts, length, status, pad = _unpack_header(buf, off)
        if not MIN_VERSION <= version <= MAX_VERSION:
            out.append(
                DecodeError(
                    ptype,
                    off,
                    f"protocol version {version} is not DIS {MIN_VERSION}-{MAX_VERSION}",
                    "version",
                    0,
                    buf[off:],
                )
            )
            break
        if length < HEADER_SIZE:
            out.append(
                DecodeError(
                    ptype,
                    off,
                    f"length field {length} is shorter than the 12-byte header",
                    "length",
                    8,
                    buf[off:],
                )
            )
            break
        if length > left:
            out.append(
                DecodeError(
                    ptype,
                    off,
                    f"length field says {length} bytes, only {left} left in the datagram",
                    "truncated",
                    8,
                    buf[off:],
                )
            )
            break
        codec = BY_TYPE.get(ptype)
        try:
            if codec is None:
                pdu: Any = _unknown(ptype, buf[off + HEADER_SIZE : off + length])
            else:
                pdu = codec.decode(buf, off, length)
        except Malformed as m:
            out.append(DecodeError(ptype, off, m.reason, m.kind, m.offset, buf[off : off + length]))
        except Exception as exc:  # a decoder bug must not kill a receiver: counted as "internal"
            out.append(
                DecodeError(
                    ptype,
                    off,
                    f"internal decoder error: {exc}",
                    "internal",
                    0,
                    buf[off : off + length],
                )
            )
        else:
            header = _fast_header(version, exercise, ptype, family, ts, length, status, pad)
            out.append(_decoded(header, pdu, off))
        off += length
    if stats is not None:
        stats.add(out)
    return out


_DEFAULT_HEADER = Header()


def encode_body(pdu: Any) -> tuple[int, int, bytes]:
    """(pdu_type, default protocol family, body bytes) of a model."""
    if type(pdu) is UnknownPdu:
        return pdu.pdu_type, 0, pdu.body
    codec = BY_CLASS.get(type(pdu))
    if codec is None:
        raise FieldError(f"encode_pdu: {type(pdu).__name__} is not a DIS PDU model")
    return codec.pdu_type, codec.family, codec.encode(pdu)


def encode_pdu(pdu: Any, header: Header | None = None) -> bytes:
    """One PDU's bytes. ``header.pdu_type`` and ``header.length`` are filled from the body, and
    ``header.protocol_family`` when it is ``None``."""
    h = _DEFAULT_HEADER if header is None else header
    ptype, family, body = encode_body(pdu)
    length = HEADER_SIZE + len(body)
    if length > 0xFFFF:
        raise FieldError(
            f"encode_pdu: {type(pdu).__name__} needs {length} bytes, over the 16-bit length field"
        )
    if h.protocol_family is not None:
        family = h.protocol_family
    return (
        HEADER.pack(
            h.protocol_version,
            h.exercise_id,
            ptype,
            family,
            h.timestamp,
            length,
            h.pdu_status,
            h.padding,
        )
        + body
    )


def encode_bundle(pdus: Iterable[tuple[Any, Header | None]]) -> bytes:
    """Several PDUs in one datagram (bundling)."""
    return b"".join(encode_pdu(p, h) for p, h in pdus)
