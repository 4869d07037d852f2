"""PDU types dynfx does not model: kept whole as header + raw body, re-encoded byte for byte."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from dynfx.dis import _check
from dynfx.dis.errors import FieldError


@dataclass(frozen=True, slots=True)
class UnknownPdu:
    """Any PDU type without a codec (Data, Transmitter, Environmental Process, Attribute ...)."""

    NAME: ClassVar[str] = "unknown"

    pdu_type: int
    body: bytes = b""

    def __post_init__(self) -> None:
        _check.uint(self, "pdu_type", self.pdu_type, 8)
        if not isinstance(self.body, bytes | bytearray | memoryview):
            raise FieldError(f"UnknownPdu.body: expected bytes, got {type(self.body).__name__}")
        object.__setattr__(self, "body", bytes(self.body))
