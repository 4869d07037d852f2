"""The internal contract between a PDU module and the registry: its codec and its JSON form."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


class Malformed(Exception):
    """Raised inside a body decoder; the registry turns it into a DecodeError (never escapes)."""

    def __init__(self, kind: str, reason: str, offset: int = 0) -> None:
        super().__init__(reason)
        self.kind = kind
        self.reason = reason
        self.offset = offset  # bytes from the start of the PDU


ToJson = Callable[[Any], dict[str, Any]]
FromJson = Callable[[dict[str, Any], str], Any]


@dataclass(frozen=True, slots=True)
class JsonForm:
    """How one model is written as JSON (``dynfx pdu``): ``to_json(pdu)`` gives the body fields
    (no header, no name), ``from_json(obj, where)`` the model of a whole PDU object (``where``
    prefixes error messages). ``name`` is the object's ``pdu_name``."""

    name: str
    cls: type
    to_json: ToJson
    from_json: FromJson


@dataclass(frozen=True, slots=True)
class Codec:
    """How one PDU type is read and written.

    ``decode(buf, start, length)`` reads the PDU whose header begins at ``start`` and whose length
    field says ``length`` (already checked against the buffer); ``encode(pdu)`` returns the body
    (everything after the header). ``to_json`` / ``from_json``, when given, are its JSON form
    (see :class:`JsonForm`).
    """

    pdu_type: int
    family: int
    name: str
    cls: type
    decode: Callable[[bytes, int, int], Any]
    encode: Callable[[Any], bytes]
    to_json: ToJson | None = None
    from_json: FromJson | None = None

    @property
    def json_form(self) -> JsonForm | None:
        if self.to_json is None or self.from_json is None:
            return None
        return JsonForm(self.name, self.cls, self.to_json, self.from_json)


def expect_length(name: str, length: int, expected: int) -> None:
    if length != expected:
        raise Malformed(
            "length", f"{name}: length field says {length} bytes, the layout needs {expected}", 8
        )


def expect_at_least(name: str, length: int, minimum: int) -> None:
    if length < minimum:
        raise Malformed(
            "length", f"{name}: length field says {length} bytes, the fixed part needs {minimum}", 8
        )
