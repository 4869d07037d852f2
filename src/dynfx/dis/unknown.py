"""PDU types dynfx does not model: kept whole as header + raw body, re-encoded byte for byte."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from dynfx.dis import _check, _json
from dynfx.dis._json import Json
from dynfx.dis._wire import JsonForm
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


def unknown_json(p: UnknownPdu) -> Json:
    return {"body_hex": p.body.hex()}


def unknown_from_json(o: Json, where: str) -> UnknownPdu:
    """The PDU type comes from the header (``header.pdu_type``), the body from ``body_hex``."""
    h = o.get("header", {})
    return UnknownPdu(
        _json.integer(h, "pdu_type", f"{where}.header"), _json.hexbytes(o, "body_hex", where)
    )


JSON_FORM = JsonForm("unknown", UnknownPdu, unknown_json, unknown_from_json)
