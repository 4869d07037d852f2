"""PDUs <-> JSON objects with the names of the spec (``dynfx pdu`` speaks JSON Lines with these).

``to_json(header, pdu)`` and ``from_json(obj)`` are inverse: every byte of a decoded PDU that the
model keeps (raw bodies, other dead-reckoning parameters, marking bytes, header padding) is in the
object, and floats are written with ``repr`` precision, so JSON round trips are exact.
"""

from __future__ import annotations

from typing import Any

from dynfx.dis.destructible import (
    CreateModify,
    Deletion,
    ReplyId,
    ReplyObject,
    RequestId,
    RequestObject,
    SequenceRecord,
)
from dynfx.dis.entity_state import DeadReckoning, EntityState, Marking
from dynfx.dis.errors import FieldError
from dynfx.dis.header import Header
from dynfx.dis.point_object import PointObjectState
from dynfx.dis.records import BurstDescriptor, VariableParameter
from dynfx.dis.unknown import UnknownPdu
from dynfx.dis.warfare import Detonation, Fire

Json = dict[str, Any]


class JsonError(FieldError):
    """A JSON object that does not describe a PDU (names the field and what was expected)."""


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


def _seq(s: SequenceRecord) -> Json:
    return {"site": s.site, "host": s.host, "number": s.number}


def _record(r: CreateModify) -> Json:
    return {
        "sequence": _seq(r.sequence),
        "object_id": r.object_id,
        "object_type": r.object_type,
        "object_material": r.object_material,
        "location": list(r.location),
        "orientation": list(r.orientation),
        "height": list(r.height),
        "length": list(r.length),
        "width": list(r.width),
        "appearance": r.appearance,
    }


def _vps(params: tuple[VariableParameter, ...]) -> list[Json]:
    return [{"record_type": p.record_type, "data_hex": p.data.hex()} for p in params]


def _burst(b: BurstDescriptor) -> Json:
    return {
        "munition_type": list(b.munition_type),
        "warhead": b.warhead,
        "fuse": b.fuse,
        "quantity": b.quantity,
        "rate": b.rate,
    }


def _marking(m: Marking) -> Json:
    out: Json = {"character_set": m.character_set, "text": m.string}
    if Marking(m.character_set, m.string.encode("latin-1")).text != m.text:
        out["text_hex"] = m.text.hex()  # bytes after the first NUL: kept so the PDU re-encodes
    return out


def body_json(pdu: Any) -> Json:
    """The fields of a model (no header, no name)."""
    t = type(pdu)
    if t is CreateModify:
        return _record(pdu)
    if t is Deletion:
        return {
            "sequence": _seq(pdu.sequence),
            "object_id": pdu.object_id,
            "location": list(pdu.location),
        }
    if t is RequestId or t is ReplyId:
        return {"count": pdu.count, "entries": [_seq(e) for e in pdu.entries]}
    if t is RequestObject:
        return {
            "min_sequence": _seq(pdu.min_sequence),
            "max_sequence": _seq(pdu.max_sequence),
            "min_time": pdu.min_time,
            "max_time": pdu.max_time,
            "min_bounds": list(pdu.min_bounds),
            "max_bounds": list(pdu.max_bounds),
        }
    if t is ReplyObject:
        return {"count": pdu.count, "records": [_record(r) for r in pdu.records]}
    if t is EntityState:
        dr = pdu.dead_reckoning
        return {
            "entity_id": list(pdu.entity_id),
            "force_id": pdu.force_id,
            "entity_type": list(pdu.entity_type),
            "alternative_entity_type": list(pdu.alternative_entity_type),
            "linear_velocity": list(pdu.linear_velocity),
            "location": list(pdu.location),
            "orientation": list(pdu.orientation),
            "appearance": pdu.appearance,
            "dead_reckoning": {
                "algorithm": dr.algorithm,
                "other_parameters_hex": dr.other_parameters.hex(),
                "linear_acceleration": list(dr.linear_acceleration),
                "angular_velocity": list(dr.angular_velocity),
            },
            "marking": _marking(pdu.marking),
            "capabilities": pdu.capabilities,
            "variable_parameters": _vps(pdu.variable_parameters),
        }
    if t is Fire:
        return {
            "firing_entity_id": list(pdu.firing_entity_id),
            "target_entity_id": list(pdu.target_entity_id),
            "munition_id": list(pdu.munition_id),
            "event_id": list(pdu.event_id),
            "fire_mission_index": pdu.fire_mission_index,
            "location": list(pdu.location),
            "burst_descriptor": _burst(pdu.burst_descriptor),
            "velocity": list(pdu.velocity),
            "range": pdu.range,
        }
    if t is Detonation:
        out = {
            "firing_entity_id": list(pdu.firing_entity_id),
            "target_entity_id": list(pdu.target_entity_id),
            "munition_id": list(pdu.munition_id),
            "event_id": list(pdu.event_id),
            "velocity": list(pdu.velocity),
            "location": list(pdu.location),
            "burst_descriptor": _burst(pdu.burst_descriptor),
            "entity_location": list(pdu.entity_location),
            "detonation_result": pdu.detonation_result,
            "variable_parameters": _vps(pdu.variable_parameters),
        }
        if pdu.padding:
            out["padding"] = pdu.padding
        return out
    if t is PointObjectState:
        return {
            "object_id": list(pdu.object_id),
            "referenced_object_id": list(pdu.referenced_object_id),
            "update_number": pdu.update_number,
            "force_id": pdu.force_id,
            "modifications": pdu.modifications,
            "object_type": list(pdu.object_type),
            "location": list(pdu.location),
            "orientation": list(pdu.orientation),
            "specific_appearance": pdu.specific_appearance,
            "general_appearance": pdu.general_appearance,
            "requester_id": list(pdu.requester_id),
            "receiver_id": list(pdu.receiver_id),
        }
    if t is UnknownPdu:
        return {"body_hex": pdu.body.hex()}
    raise FieldError(f"to_json: {t.__name__} is not a DIS PDU model")


def pdu_name_of(pdu: Any) -> str:
    return str(getattr(pdu, "NAME", "unknown"))


def to_json(header: Header, pdu: Any) -> Json:
    out: Json = {"header": header_json(header), "pdu_name": pdu_name_of(pdu)}
    out.update(body_json(pdu))
    return out


# ---- from JSON -----------------------------------------------------------------------------


def _get(obj: Json, key: str, where: str) -> Any:
    if not isinstance(obj, dict) or key not in obj:
        raise JsonError(f"{where}: missing field '{key}'")
    return obj[key]


def _int(obj: Json, key: str, where: str, default: int | None = None) -> int:
    v = obj.get(key, default) if default is not None else _get(obj, key, where)
    if type(v) is not int:
        raise JsonError(f"{where}.{key}: expected an integer, got {v!r}")
    return v


def _ints(
    obj: Json, key: str, where: str, n: int, default: list[int] | None = None
) -> tuple[int, ...]:
    v = obj.get(key, default) if default is not None else _get(obj, key, where)
    if not isinstance(v, list) or len(v) != n or any(type(x) is not int for x in v):
        raise JsonError(f"{where}.{key}: expected a list of {n} integers, got {v!r}")
    return tuple(v)


def _floats(
    obj: Json, key: str, where: str, n: int, default: list[float] | None = None
) -> tuple[float, ...]:
    v = obj.get(key, default) if default is not None else _get(obj, key, where)
    if not isinstance(v, list) or len(v) != n or any(type(x) not in (int, float) for x in v):
        raise JsonError(f"{where}.{key}: expected a list of {n} numbers, got {v!r}")
    return tuple(float(x) for x in v)


def _hex(obj: Json, key: str, where: str, default: str | None = None) -> bytes:
    v = obj.get(key, default) if default is not None else _get(obj, key, where)
    try:
        return bytes.fromhex(v)
    except (TypeError, ValueError):
        raise JsonError(f"{where}.{key}: expected a hex string, got {v!r}") from None


def _seq_from(v: Any, where: str) -> SequenceRecord:
    if not isinstance(v, dict):
        raise JsonError(f"{where}: expected an object with site, host, number, got {v!r}")
    return SequenceRecord(_int(v, "site", where), _int(v, "host", where), _int(v, "number", where))


def _record_from(o: Json, where: str) -> CreateModify:
    zero2 = [0.0, 0.0]
    return CreateModify(
        sequence=_seq_from(_get(o, "sequence", where), f"{where}.sequence"),
        object_id=_int(o, "object_id", where),
        object_type=_int(o, "object_type", where),
        object_material=_int(o, "object_material", where),
        location=_floats(o, "location", where, 3),  # type: ignore[arg-type]
        orientation=_floats(o, "orientation", where, 3, [0.0, 0.0, 0.0]),  # type: ignore[arg-type]
        height=_floats(o, "height", where, 2, zero2),  # type: ignore[arg-type]
        length=_floats(o, "length", where, 2, zero2),  # type: ignore[arg-type]
        width=_floats(o, "width", where, 2, zero2),  # type: ignore[arg-type]
        appearance=_int(o, "appearance", where, 1),
    )


def _list(o: Json, key: str, where: str) -> list[Any]:
    v = o.get(key, [])
    if not isinstance(v, list):
        raise JsonError(f"{where}.{key}: expected a list, got {v!r}")
    return v


def _checked_count(o: Json, n: int, where: str) -> None:
    if "count" in o and o["count"] != n:
        raise JsonError(f"{where}.count: says {o['count']} but the list has {n} items")


def _vps_from(o: Json, where: str) -> tuple[VariableParameter, ...]:
    out = []
    for i, v in enumerate(_list(o, "variable_parameters", where)):
        w = f"{where}.variable_parameters[{i}]"
        out.append(VariableParameter(_int(v, "record_type", w), _hex(v, "data_hex", w)))
    return tuple(out)


def _burst_from(o: Json, where: str) -> BurstDescriptor:
    b = o.get("burst_descriptor", {})
    w = f"{where}.burst_descriptor"
    return BurstDescriptor(
        _ints(b, "munition_type", w, 7, [0] * 7),  # type: ignore[arg-type]
        _int(b, "warhead", w, 0),
        _int(b, "fuse", w, 0),
        _int(b, "quantity", w, 1),
        _int(b, "rate", w, 0),
    )


def _z3() -> list[float]:
    return [0.0, 0.0, 0.0]


def body_from_json(name: str, o: Json, where: str = "pdu") -> Any:
    """The model a JSON object describes (``pdu_name`` selects which)."""
    if name == "create_modify":
        return _record_from(o, where)
    if name == "deletion":
        return Deletion(
            _seq_from(_get(o, "sequence", where), f"{where}.sequence"),
            _int(o, "object_id", where),
            _floats(o, "location", where, 3),  # type: ignore[arg-type]
        )
    if name in ("request_id", "reply_id"):
        entries = tuple(
            _seq_from(e, f"{where}.entries[{i}]") for i, e in enumerate(_list(o, "entries", where))
        )
        _checked_count(o, len(entries), where)
        return RequestId(entries) if name == "request_id" else ReplyId(entries)
    if name == "request_object":
        return RequestObject(
            _seq_from(_get(o, "min_sequence", where), f"{where}.min_sequence"),
            _seq_from(_get(o, "max_sequence", where), f"{where}.max_sequence"),
            _int(o, "min_time", where),
            _int(o, "max_time", where),
            _floats(o, "min_bounds", where, 3),  # type: ignore[arg-type]
            _floats(o, "max_bounds", where, 3),  # type: ignore[arg-type]
        )
    if name == "reply_object":
        records = tuple(
            _record_from(r, f"{where}.records[{i}]")
            for i, r in enumerate(_list(o, "records", where))
        )
        _checked_count(o, len(records), where)
        return ReplyObject(records)
    if name == "entity_state":
        dr = o.get("dead_reckoning", {})
        mk = o.get("marking", {})
        wd, wm = f"{where}.dead_reckoning", f"{where}.marking"
        if "text_hex" in mk:
            text = _hex(mk, "text_hex", wm)
        else:
            s = mk.get("text", "")
            if not isinstance(s, str):
                raise JsonError(f"{wm}.text: expected a string, got {s!r}")
            try:
                text = s.encode("latin-1")
            except UnicodeEncodeError:
                raise JsonError(f"{wm}.text: {s!r} is not latin-1 text") from None
        return EntityState(
            entity_id=_ints(o, "entity_id", where, 3),  # type: ignore[arg-type]
            force_id=_int(o, "force_id", where, 0),
            entity_type=_ints(o, "entity_type", where, 7, [0] * 7),  # type: ignore[arg-type]
            alternative_entity_type=_ints(o, "alternative_entity_type", where, 7, [0] * 7),  # type: ignore[arg-type]
            linear_velocity=_floats(o, "linear_velocity", where, 3, _z3()),  # type: ignore[arg-type]
            location=_floats(o, "location", where, 3),  # type: ignore[arg-type]
            orientation=_floats(o, "orientation", where, 3, _z3()),  # type: ignore[arg-type]
            appearance=_int(o, "appearance", where, 0),
            dead_reckoning=DeadReckoning(
                _int(dr, "algorithm", wd, 4),
                _hex(dr, "other_parameters_hex", wd, "00" * 15),
                _floats(dr, "linear_acceleration", wd, 3, _z3()),  # type: ignore[arg-type]
                _floats(dr, "angular_velocity", wd, 3, _z3()),  # type: ignore[arg-type]
            ),
            marking=Marking(_int(mk, "character_set", wm, 1), text),
            capabilities=_int(o, "capabilities", where, 0),
            variable_parameters=_vps_from(o, where),
        )
    if name == "fire":
        return Fire(
            _ints(o, "firing_entity_id", where, 3),  # type: ignore[arg-type]
            _ints(o, "target_entity_id", where, 3, [0, 0, 0]),  # type: ignore[arg-type]
            _ints(o, "munition_id", where, 3, [0, 0, 0]),  # type: ignore[arg-type]
            _ints(o, "event_id", where, 3, [0, 0, 0]),  # type: ignore[arg-type]
            _int(o, "fire_mission_index", where, 0),
            _floats(o, "location", where, 3),  # type: ignore[arg-type]
            _burst_from(o, where),
            _floats(o, "velocity", where, 3, _z3()),  # type: ignore[arg-type]
            float(o.get("range", 0.0)),
        )
    if name == "detonation":
        return Detonation(
            _ints(o, "firing_entity_id", where, 3),  # type: ignore[arg-type]
            _ints(o, "target_entity_id", where, 3, [0, 0, 0]),  # type: ignore[arg-type]
            _ints(o, "munition_id", where, 3, [0, 0, 0]),  # type: ignore[arg-type]
            _ints(o, "event_id", where, 3, [0, 0, 0]),  # type: ignore[arg-type]
            _floats(o, "velocity", where, 3, _z3()),  # type: ignore[arg-type]
            _floats(o, "location", where, 3),  # type: ignore[arg-type]
            _burst_from(o, where),
            _floats(o, "entity_location", where, 3, _z3()),  # type: ignore[arg-type]
            _int(o, "detonation_result", where, 3),
            _vps_from(o, where),
            _int(o, "padding", where, 0),
        )
    if name == "point_object_state":
        return PointObjectState(
            _ints(o, "object_id", where, 3),  # type: ignore[arg-type]
            _ints(o, "referenced_object_id", where, 3, [0, 0, 0]),  # type: ignore[arg-type]
            _int(o, "update_number", where, 0),
            _int(o, "force_id", where, 0),
            _int(o, "modifications", where, 0),
            _ints(o, "object_type", where, 4, [0, 1, 1, 3]),  # type: ignore[arg-type]
            _floats(o, "location", where, 3),  # type: ignore[arg-type]
            _floats(o, "orientation", where, 3, _z3()),  # type: ignore[arg-type]
            _int(o, "specific_appearance", where, 0),
            _int(o, "general_appearance", where, 0),
            _ints(o, "requester_id", where, 2, [0, 0]),  # type: ignore[arg-type]
            _ints(o, "receiver_id", where, 2, [0xFFFF, 0xFFFF]),  # type: ignore[arg-type]
        )
    if name == "unknown":
        h = o.get("header", {})
        return UnknownPdu(_int(h, "pdu_type", f"{where}.header"), _hex(o, "body_hex", where))
    raise JsonError(f"{where}.pdu_name: unknown PDU name {name!r}")


def header_from_json(o: Json, where: str = "pdu") -> Header:
    h = o.get("header", {})
    w = f"{where}.header"
    if not isinstance(h, dict):
        raise JsonError(f"{w}: expected an object, got {h!r}")
    version = _int(h, "protocol_version", w, 6)
    family = h.get("protocol_family")
    if family is not None and type(family) is not int:
        raise JsonError(f"{w}.protocol_family: expected an integer, got {family!r}")
    status, padding = _int(h, "pdu_status", w, 0), _int(h, "padding", w, 0)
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
        exercise_id=_int(h, "exercise_id", w, 1),
        pdu_type=_int(h, "pdu_type", w, 0),
        protocol_family=family,
        timestamp=_int(h, "timestamp", w, 0),
        length=_int(h, "length", w, 0),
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
