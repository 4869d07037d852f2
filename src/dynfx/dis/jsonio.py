"""PDUs <-> JSON objects with the names of the spec (``dynfx pdu`` speaks JSON Lines with these).

``to_json(header, pdu)`` and ``from_json(obj)`` are inverse: every byte of a decoded PDU that the
model keeps (raw bodies, other dead-reckoning parameters, marking bytes, header padding) is in the
object, and floats are written with ``repr`` precision, so JSON round trips are exact.

Each PDU module registers the JSON form of its models beside their codec
(:class:`dynfx.dis._wire.JsonForm`, looked up in :mod:`dynfx.dis.registry` by model class and by
``pdu_name``); this module adds the header and the name around it.
"""

from __future__ import annotations

from typing import Any

from dynfx.dis import _json
from dynfx.dis._json import Json
from dynfx.dis.errors import FieldError, JsonError
from dynfx.dis.header import Header
from dynfx.dis.registry import JSON_BY_CLASS, JSON_BY_NAME

__all__ = [
    "Json",
    "JsonError",
    "body_from_json",
    "body_json",
    "from_json",
    "header_from_json",
    "header_json",
    "pdu_name_of",
    "to_json",
]


# ---- to JSON -------------------------------------------------------------------------------


def header_json(h: Header) -> Json:
    out: Json = {
        "protocol_version": h.protocol_version,
        "exercise_id": h.exercise_id,
        "pdu_type": h.pdu_type,
        "protocol_family": h.protocol_family or 0,
        "timestamp": h.timestamp,
        "length": h.length,
    }
    if h.protocol_version >= 7:
        out["pdu_status"] = h.pdu_status
        if h.padding:
            out["padding"] = h.padding
    elif h.pdu_status or h.padding:
        out["padding"] = (h.pdu_status << 8) | h.padding
    return out


def body_json(pdu: Any) -> Json:
    """The fields of a model (no header, no name)."""
    form = JSON_BY_CLASS.get(type(pdu))
    if form is None:
        raise FieldError(f"to_json: {type(pdu).__name__} is not a DIS PDU model")
    return form.to_json(pdu)


def pdu_name_of(pdu: Any) -> str:
    return str(getattr(pdu, "NAME", "unknown"))


def to_json(header: Header, pdu: Any) -> Json:
    out: Json = {"header": header_json(header), "pdu_name": pdu_name_of(pdu)}
    out.update(body_json(pdu))
    return out


# ---- from JSON -----------------------------------------------------------------------------


def body_from_json(name: str, o: Json, where: str = "pdu") -> Any:
    """The model a JSON object describes (``pdu_name`` selects which)."""
    form = JSON_BY_NAME.get(name)
    if form is None:
        raise JsonError(f"{where}.pdu_name: unknown PDU name {name!r}")
    return form.from_json(o, where)


def header_from_json(o: Json, where: str = "pdu") -> Header:
    h = o.get("header", {})
    w = f"{where}.header"
    if not isinstance(h, dict):
        raise JsonError(f"{w}: expected an object, got {h!r}")
    i = _json.integer
    version = i(h, "protocol_version", w, 6)
    family = h.get("protocol_family")
    if family is not None and type(family) is not int:
        raise JsonError(f"{w}.protocol_family: expected an integer, got {family!r}")
    status, padding = i(h, "pdu_status", w, 0), i(h, "padding", w, 0)
    if version < 7:
        if "pdu_status" in h:
            raise JsonError(
                f"{w}.pdu_status: only DIS 7 headers have a PDU status (version is {version})"
            )
        if not 0 <= padding <= 0xFFFF:
            raise JsonError(f"{w}.padding: expected a 16-bit value, got {padding}")
        status, padding = padding >> 8, padding & 0xFF
    return Header(
        protocol_version=version,
        exercise_id=i(h, "exercise_id", w, 1),
        pdu_type=i(h, "pdu_type", w, 0),
        protocol_family=family,
        timestamp=i(h, "timestamp", w, 0),
        length=i(h, "length", w, 0),
        pdu_status=status,
        padding=padding,
    )


def from_json(o: Json, where: str = "pdu") -> tuple[Header, Any]:
    """(header, model) of a JSON object made by :func:`to_json` (or written by hand)."""
    if not isinstance(o, dict):
        raise JsonError(f"{where}: expected a JSON object, got {type(o).__name__}")
    name = o.get("pdu_name")
    if not isinstance(name, str):
        raise JsonError(f"{where}.pdu_name: missing or not a string")
    return header_from_json(o, where), body_from_json(name, o, where)
