"""The 12-byte PDU header of DIS 5, 6 and 7.

DIS 5/6 end the header with 16 bits of padding; DIS 7 makes the first of those bytes the PDU status.
The model keeps both bytes (``pdu_status`` = byte 10, ``padding`` = byte 11) for every version, so a
decoded header always re-encodes to the bytes it came from.
"""

from __future__ import annotations

from dataclasses import dataclass

from dynfx.dis import _check
from dynfx.dis._fast import builder
from dynfx.dis.errors import FieldError
from dynfx.dis.layout import define, u8, u16, u32

HEADER_LAYOUT = define(
    "header",
    u8("protocol_version"), u8("exercise_id"), u8("pdu_type"), u8("protocol_family"),
    u32("timestamp"), u16("length"), u8("pdu_status"), u8("padding"),
)  # fmt: skip
HEADER = HEADER_LAYOUT.struct
HEADER_SIZE = 12
assert HEADER.size == HEADER_SIZE
MIN_VERSION = 4
MAX_VERSION = 7
DEFAULT_VERSION = 6


@dataclass(frozen=True, slots=True)
class Header:
    """PDU header. ``encode_pdu`` fills ``pdu_type`` and ``length`` from the body, and
    ``protocol_family`` too when it is ``None``."""

    protocol_version: int = DEFAULT_VERSION
    exercise_id: int = 1
    pdu_type: int = 0
    protocol_family: int | None = None
    timestamp: int = 0
    length: int = 0
    pdu_status: int = 0
    padding: int = 0

    def __post_init__(self) -> None:
        if not MIN_VERSION <= self.protocol_version <= MAX_VERSION:
            raise FieldError(
                f"Header.protocol_version: {self.protocol_version} is not a DIS version "
                f"{MIN_VERSION}-{MAX_VERSION}"
            )
        _check.uint(self, "exercise_id", self.exercise_id, 8)
        _check.uint(self, "pdu_type", self.pdu_type, 8)
        if self.protocol_family is not None:
            _check.uint(self, "protocol_family", self.protocol_family, 8)
        _check.uint(self, "timestamp", self.timestamp, 32)
        _check.uint(self, "length", self.length, 16)
        _check.uint(self, "pdu_status", self.pdu_status, 8)
        _check.uint(self, "padding", self.padding, 8)

    def pack(self) -> bytes:
        return HEADER.pack(
            self.protocol_version,
            self.exercise_id,
            self.pdu_type,
            self.protocol_family or 0,
            self.timestamp,
            self.length,
            self.pdu_status,
            self.padding,
        )


# Build a Header from unpacked wire values, whose ranges struct already guarantees.
_fast_header = builder(Header)
