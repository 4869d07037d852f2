"""Batch decoding of Reply Object records with a numpy structured dtype (explicit big-endian).

A late joiner's catch-up is thousands of 80-byte records; building one Python object per record is
the slow part, so :func:`decode_reply_objects` checks each PDU's header, length and count (the same
checks as :func:`dynfx.dis.decode_datagram`) and then views all records at once. The result is a
structure of arrays in native byte order, ready for the terrain's host matrix.
"""

from __future__ import annotations

import struct
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from dynfx.dis.bundle import DecodeError
from dynfx.dis.destructible import LIST_HEAD_SIZE, RECORD_SIZE
from dynfx.dis.enums import PduType
from dynfx.dis.header import HEADER_SIZE, MAX_VERSION, MIN_VERSION

WIRE_RECORD = np.dtype(
    [
        ("site", ">u2"), ("host", ">u2"), ("number", ">u2"), ("_pad0", ">u2"),
        ("object_id", ">u2"), ("object_type", ">u2"), ("object_material", ">u2"), ("_pad1", ">u2"),
        ("location", ">f8", (3,)), ("orientation", ">f4", (3,)), ("height", ">f4", (2,)),
        ("length", ">f4", (2,)), ("width", ">f4", (2,)), ("appearance", ">u4"),
    ]
)  # fmt: skip
assert WIRE_RECORD.itemsize == RECORD_SIZE
_HEAD = struct.Struct(">BBBBIHBBHH")  # header + Reply Object padding + count


@dataclass
class RecordArrays:
    """Reply Object records as arrays (n,) or (n, k), native byte order.

    site, host, number, object_id, object_type, object_material : (n,) uint16
    location : (n, 3) float64; orientation : (n, 3) float32
    height, length, width : (n, 2) float32; appearance : (n,) uint32
    errors : the PDUs that were skipped, as DecodeErrors
    """

    site: NDArray[np.uint16]
    host: NDArray[np.uint16]
    number: NDArray[np.uint16]
    object_id: NDArray[np.uint16]
    object_type: NDArray[np.uint16]
    object_material: NDArray[np.uint16]
    location: NDArray[np.float64]
    orientation: NDArray[np.float32]
    height: NDArray[np.float32]
    length: NDArray[np.float32]
    width: NDArray[np.float32]
    appearance: NDArray[np.uint32]
    errors: list[DecodeError] = field(default_factory=list)

    def __len__(self) -> int:
        return int(self.site.shape[0])


def wire_records(buf: bytes) -> NDArray[np.void]:
    """A zero-copy structured view of back-to-back 80-byte records."""
    if len(buf) % RECORD_SIZE:
        raise ValueError(f"{len(buf)} bytes is not a whole number of 80-byte records")
    return np.frombuffer(buf, dtype=WIRE_RECORD)


def to_arrays(wire: NDArray[np.void], errors: list[DecodeError] | None = None) -> RecordArrays:
    """Native-order arrays of a wire-record view (one copy per field)."""

    def col(name: str, dtype: str) -> NDArray[np.generic]:
        return np.ascontiguousarray(wire[name], dtype=dtype)

    return RecordArrays(
        site=col("site", "u2"),  # type: ignore[arg-type]
        host=col("host", "u2"),  # type: ignore[arg-type]
        number=col("number", "u2"),  # type: ignore[arg-type]
        object_id=col("object_id", "u2"),  # type: ignore[arg-type]
        object_type=col("object_type", "u2"),  # type: ignore[arg-type]
        object_material=col("object_material", "u2"),  # type: ignore[arg-type]
        location=col("location", "f8"),  # type: ignore[arg-type]
        orientation=col("orientation", "f4"),  # type: ignore[arg-type]
        height=col("height", "f4"),  # type: ignore[arg-type]
        length=col("length", "f4"),  # type: ignore[arg-type]
        width=col("width", "f4"),  # type: ignore[arg-type]
        appearance=col("appearance", "u4"),  # type: ignore[arg-type]
        errors=errors or [],
    )


def reply_object_bodies(datagrams: Iterable[bytes]) -> tuple[bytes, list[DecodeError]]:
    """The record bytes of every valid Reply Object PDU in the datagrams (bundles walked on the
    length field), and a DecodeError for each PDU skipped. Other PDU types are passed over."""
    parts: list[bytes] = []
    errors: list[DecodeError] = []
    unpack = _HEAD.unpack_from
    for data in datagrams:
        off, n = 0, len(data)
        while n - off >= HEADER_SIZE:
            version = data[off]
            ptype = data[off + 2]
            length = (data[off + 8] << 8) | data[off + 9]
            if (
                not MIN_VERSION <= version <= MAX_VERSION
                or length < HEADER_SIZE
                or length > n - off
            ):
                errors.append(
                    DecodeError(
                        ptype, off, "unusable header (version or length)", "length", 8, data[off:]
                    )
                )
                break
            if ptype == PduType.REPLY_OBJECT:
                body = length - LIST_HEAD_SIZE
                if body < 0 or body % RECORD_SIZE:
                    errors.append(
                        DecodeError(
                            ptype,
                            off,
                            f"length field {length} is not 16 + 80n bytes",
                            "length",
                            8,
                            data[off : off + length],
                        )
                    )
                else:
                    count = unpack(data, off)[-1]
                    if count != body // RECORD_SIZE:
                        errors.append(
                            DecodeError(
                                ptype,
                                off,
                                f"count field says {count} records, the length holds {body // RECORD_SIZE}",
                                "count",
                                14,
                                data[off : off + length],
                            )
                        )
                    else:
                        parts.append(data[off + LIST_HEAD_SIZE : off + length])
            off += length
    return b"".join(parts), errors


def decode_reply_objects(datagrams: Iterable[bytes]) -> RecordArrays:
    """Every record of every Reply Object PDU in the datagrams, as native arrays."""
    buf, errors = reply_object_bodies(datagrams)
    return to_arrays(wire_records(buf), errors)


def encode_records(arrays: RecordArrays) -> bytes:
    """The 80-byte wire records of arrays (the body of Reply Objects, without their 16-byte head)."""
    n = len(arrays)
    wire = np.zeros(n, dtype=WIRE_RECORD)
    for name in ("site", "host", "number", "object_id", "object_type", "object_material", "location",
                 "orientation", "height", "length", "width", "appearance"):  # fmt: skip
        wire[name] = getattr(arrays, name)
    return wire.tobytes()


def encode_reply_objects(
    arrays: RecordArrays,
    max_bytes: int = 1472,
    protocol_version: int = 6,
    exercise_id: int = 1,
    timestamp: int = 0,
) -> list[bytes]:
    """Whole Reply Object PDUs (paged to max_bytes) carrying the records of arrays."""
    from dynfx.dis.paging import records_per_pdu

    per = records_per_pdu(max_bytes)
    body = encode_records(arrays)
    out = []
    n = len(arrays)
    for i in range(0, max(n, 1), per):
        k = min(per, n - i)
        head = _HEAD.pack(
            protocol_version,
            exercise_id,
            PduType.REPLY_OBJECT,
            0,
            timestamp,
            LIST_HEAD_SIZE + RECORD_SIZE * k,
            0,
            0,
            0,
            k,
        )
        out.append(head + body[i * RECORD_SIZE : (i + k) * RECORD_SIZE])
    return out
