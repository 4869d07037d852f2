"""The thesis's six Destructible Entity PDUs (Tables 6-11), model, decoder and encoder.

Offsets (bytes from the start of the PDU, after the 12-byte header):

=============== ========== ==========================================================
PDU             size       body
=============== ========== ==========================================================
Create/Modify   92         12 sequence record, 20 object ID, 22 type, 24 material,
                           26 pad, 28 location 3*f64, 52 orientation 3*f32, 64 height,
                           72 length, 80 width (2*f32 each), 88 appearance u32
Deletion        48         12 sequence record, 20 object ID, 22 pad, 24 location 3*f64
Request ID      16 + 8n    12 count u16, 14 pad, 16 n sequence records
Reply ID        16 + 8n    same as Request ID
Request Object  84         12 min sequence, 20 max sequence, 28 min time u32, 32 max time,
                           36 min bounds 3*f64, 60 max bounds 3*f64
Reply Object    16 + 80n   12 pad, 14 count u16 (the thesis's order), 16 n records of the
                           Create/Modify fields from the sequence record to the appearance
=============== ========== ==========================================================

Padding is written as zero and ignored on decode.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from dynfx.dis import _check, _json
from dynfx.dis._check import Pair, Vec3
from dynfx.dis._fast import builder
from dynfx.dis._json import Json
from dynfx.dis._wire import Codec, Malformed, expect_length
from dynfx.dis.enums import Appearance, PduType
from dynfx.dis.errors import FieldError, JsonError
from dynfx.dis.layout import Field, define, f32, f64, u16, u32


def _sequence(prefix: str, pad: str) -> tuple[Field, ...]:
    return (u16(f"{prefix}site"), u16(f"{prefix}host"), u16(f"{prefix}number"), u16(pad))


# The bodies (after the header). RECORD_LAYOUT's names are the columns of dynfx.dis.batch.
SEQUENCE_LAYOUT = define("sequence_record", *_sequence("", "_pad"))
RECORD_LAYOUT = define(
    "create_modify_record",  # 80 bytes: the Create/Modify body, a Reply Object record
    *_sequence("", "_pad0"), u16("object_id"), u16("object_type"), u16("object_material"),
    u16("_pad1"), f64("location", 3), f32("orientation", 3), f32("height", 2), f32("length", 2),
    f32("width", 2), u32("appearance"),
)  # fmt: skip
DELETION_LAYOUT = define(
    "deletion", *_sequence("", "_pad0"), u16("object_id"), u16("_pad1"), f64("location", 3)
)  # 36 bytes
SEQUENCE_LIST_HEAD = define("sequence_list_head", u16("count"), u16("_pad"))
REPLY_OBJECT_HEAD = define("reply_object_head", u16("_pad"), u16("count"))  # the thesis's order
REQUEST_OBJECT_LAYOUT = define(
    "request_object",  # 72 bytes
    *_sequence("min_", "_pad0"), *_sequence("max_", "_pad1"), u32("min_time"), u32("max_time"),
    f64("min_bounds", 3), f64("max_bounds", 3),
)  # fmt: skip

SEQUENCE = SEQUENCE_LAYOUT.struct
RECORD = RECORD_LAYOUT.struct
DELETION = DELETION_LAYOUT.struct
COUNT_PAD = SEQUENCE_LIST_HEAD.struct  # same format as REPLY_OBJECT_HEAD
REQUEST_OBJECT = REQUEST_OBJECT_LAYOUT.struct

CREATE_MODIFY_SIZE = 12 + RECORD.size  # 92
DELETION_SIZE = 12 + DELETION.size  # 48
REQUEST_OBJECT_SIZE = 12 + REQUEST_OBJECT.size  # 84
LIST_HEAD_SIZE = 16
RECORD_SIZE = RECORD.size  # 80
SEQUENCE_SIZE = SEQUENCE.size  # 8
MAX_PDU_LENGTH = 0xFFFF
MAX_SEQUENCE_ENTRIES = (MAX_PDU_LENGTH - LIST_HEAD_SIZE) // SEQUENCE_SIZE  # 8189
MAX_REPLY_RECORDS = (MAX_PDU_LENGTH - LIST_HEAD_SIZE) // RECORD_SIZE  # 818


@dataclass(frozen=True, slots=True)
class SequenceRecord:
    """Owning host (site, host) and that host's 16-bit, wrapping sequence number."""

    site: int
    host: int
    number: int

    def __post_init__(self) -> None:
        _check.uint(self, "site", self.site, 16)
        _check.uint(self, "host", self.host, 16)
        _check.uint(self, "number", self.number, 16)

    @property
    def owner(self) -> tuple[int, int]:
        return (self.site, self.host)


@dataclass(frozen=True, slots=True)
class CreateModify:
    """Create/Modify PDU (Table 6): a destructible entity was created or changed."""

    PDU_TYPE: ClassVar[int] = PduType.CREATE_MODIFY
    NAME: ClassVar[str] = "create_modify"

    sequence: SequenceRecord
    object_id: int
    object_type: int
    object_material: int
    location: Vec3
    orientation: Vec3 = (0.0, 0.0, 0.0)
    height: Pair = (0.0, 0.0)
    length: Pair = (0.0, 0.0)
    width: Pair = (0.0, 0.0)
    appearance: int = Appearance.INTACT

    def __post_init__(self) -> None:
        if not isinstance(self.sequence, SequenceRecord):
            raise FieldError(
                f"CreateModify.sequence: expected SequenceRecord, got {self.sequence!r}"
            )
        _check.uint(self, "object_id", self.object_id, 16)
        _check.uint(self, "object_type", self.object_type, 16)
        _check.uint(self, "object_material", self.object_material, 16)
        _check.vec3_f64(self, "location", self.location)
        _check.vec3_f32(self, "orientation", self.orientation)
        _check.pair_f32(self, "height", self.height)
        _check.pair_f32(self, "length", self.length)
        _check.pair_f32(self, "width", self.width)
        _check.uint(self, "appearance", self.appearance, 32)


@dataclass(frozen=True, slots=True)
class Deletion:
    """Deletion PDU (Table 7): a destructible entity was removed."""

    PDU_TYPE: ClassVar[int] = PduType.DELETION
    NAME: ClassVar[str] = "deletion"

    sequence: SequenceRecord
    object_id: int
    location: Vec3

    def __post_init__(self) -> None:
        if not isinstance(self.sequence, SequenceRecord):
            raise FieldError(f"Deletion.sequence: expected SequenceRecord, got {self.sequence!r}")
        _check.uint(self, "object_id", self.object_id, 16)
        _check.vec3_f64(self, "location", self.location)


@dataclass(frozen=True, slots=True)
class RequestId:
    """Request ID PDU (Table 8): the highest sequence number the sender holds per owning host.
    The count field is ``len(entries)``."""

    PDU_TYPE: ClassVar[int] = PduType.REQUEST_ID
    NAME: ClassVar[str] = "request_id"

    entries: tuple[SequenceRecord, ...] = ()

    def __post_init__(self) -> None:
        _check.tuple_of(self, "entries", self.entries, SequenceRecord, MAX_SEQUENCE_ENTRIES)

    @property
    def count(self) -> int:
        return len(self.entries)


@dataclass(frozen=True, slots=True)
class ReplyId:
    """Reply ID PDU (Table 9): same layout as Request ID, sent by the terrain manager."""

    PDU_TYPE: ClassVar[int] = PduType.REPLY_ID
    NAME: ClassVar[str] = "reply_id"

    entries: tuple[SequenceRecord, ...] = ()

    def __post_init__(self) -> None:
        _check.tuple_of(self, "entries", self.entries, SequenceRecord, MAX_SEQUENCE_ENTRIES)

    @property
    def count(self) -> int:
        return len(self.entries)


@dataclass(frozen=True, slots=True)
class RequestObject:
    """Request Object PDU (Table 10): all bounds are ANDed; one request asks about one owning host."""

    PDU_TYPE: ClassVar[int] = PduType.REQUEST_OBJECT
    NAME: ClassVar[str] = "request_object"

    min_sequence: SequenceRecord
    max_sequence: SequenceRecord
    min_time: int = 0
    max_time: int = 0xFFFFFFFF
    min_bounds: Vec3 = (-1e300, -1e300, -1e300)
    max_bounds: Vec3 = (1e300, 1e300, 1e300)

    def __post_init__(self) -> None:
        for name in ("min_sequence", "max_sequence"):
            if not isinstance(getattr(self, name), SequenceRecord):
                raise FieldError(f"RequestObject.{name}: expected SequenceRecord")
        _check.uint(self, "min_time", self.min_time, 32)
        _check.uint(self, "max_time", self.max_time, 32)
        _check.vec3_f64(self, "min_bounds", self.min_bounds)
        _check.vec3_f64(self, "max_bounds", self.max_bounds)


@dataclass(frozen=True, slots=True)
class ReplyObject:
    """Reply Object PDU (Table 11): retransmitted Create/Modify records of one owning host.
    The count field is ``len(records)``."""

    PDU_TYPE: ClassVar[int] = PduType.REPLY_OBJECT
    NAME: ClassVar[str] = "reply_object"

    records: tuple[CreateModify, ...] = ()

    def __post_init__(self) -> None:
        _check.tuple_of(self, "records", self.records, CreateModify, MAX_REPLY_RECORDS)

    @property
    def count(self) -> int:
        return len(self.records)


# ---- decode -------------------------------------------------------------------------------

_seq = builder(SequenceRecord)
_cm = builder(CreateModify)
_del = builder(Deletion)
_rid = builder(RequestId)
_rpid = builder(ReplyId)
_ro = builder(RequestObject)
_rpo = builder(ReplyObject)


def _record_from(v: tuple[int | float, ...]) -> CreateModify:
    return _cm(
        _seq(v[0], v[1], v[2]),
        v[4],
        v[5],
        v[6],
        (v[8], v[9], v[10]),
        (v[11], v[12], v[13]),
        (v[14], v[15]),
        (v[16], v[17]),
        (v[18], v[19]),
        v[20],
    )


def _record_values(r: CreateModify) -> tuple[int | float, ...]:
    s = r.sequence
    return (
        s.site, s.host, s.number, 0, r.object_id, r.object_type, r.object_material, 0,
        *r.location, *r.orientation, *r.height, *r.length, *r.width, r.appearance,
    )  # fmt: skip


def decode_create_modify(buf: bytes, start: int, length: int) -> CreateModify:
    expect_length("Create/Modify", length, CREATE_MODIFY_SIZE)
    return _record_from(RECORD.unpack_from(buf, start + 12))


def encode_create_modify(p: CreateModify) -> bytes:
    return RECORD.pack(*_record_values(p))


def decode_deletion(buf: bytes, start: int, length: int) -> Deletion:
    expect_length("Deletion", length, DELETION_SIZE)
    v = DELETION.unpack_from(buf, start + 12)
    return _del(_seq(v[0], v[1], v[2]), v[4], (v[6], v[7], v[8]))


def encode_deletion(p: Deletion) -> bytes:
    s = p.sequence
    return DELETION.pack(s.site, s.host, s.number, 0, p.object_id, 0, *p.location)


def _list_size(name: str, length: int, item: int) -> int:
    body = length - LIST_HEAD_SIZE
    if body < 0 or body % item:
        raise Malformed(
            "length", f"{name}: length field {length} is not {LIST_HEAD_SIZE} + {item}n bytes", 8
        )
    return body // item


def _decode_sequence_list(
    name: str, buf: bytes, start: int, length: int
) -> tuple[SequenceRecord, ...]:
    n = _list_size(name, length, SEQUENCE_SIZE)
    count, _pad = COUNT_PAD.unpack_from(buf, start + 12)
    if count != n:
        raise Malformed(
            "count", f"{name}: count field says {count} entries, the length holds {n}", 12
        )
    view = memoryview(buf)[start + 16 : start + length]
    return tuple(_seq(s, h, q) for s, h, q, _ in SEQUENCE.iter_unpack(view))


def _encode_sequence_list(entries: tuple[SequenceRecord, ...]) -> bytes:
    parts = [COUNT_PAD.pack(len(entries), 0)]
    pack = SEQUENCE.pack
    parts += [pack(e.site, e.host, e.number, 0) for e in entries]
    return b"".join(parts)


def decode_request_id(buf: bytes, start: int, length: int) -> RequestId:
    return _rid(_decode_sequence_list("Request ID", buf, start, length))


def decode_reply_id(buf: bytes, start: int, length: int) -> ReplyId:
    return _rpid(_decode_sequence_list("Reply ID", buf, start, length))


def encode_request_id(p: RequestId | ReplyId) -> bytes:
    return _encode_sequence_list(p.entries)


def decode_request_object(buf: bytes, start: int, length: int) -> RequestObject:
    expect_length("Request Object", length, REQUEST_OBJECT_SIZE)
    v = REQUEST_OBJECT.unpack_from(buf, start + 12)
    return _ro(
        _seq(v[0], v[1], v[2]),
        _seq(v[4], v[5], v[6]),
        v[8],
        v[9],
        (v[10], v[11], v[12]),
        (v[13], v[14], v[15]),
    )


def encode_request_object(p: RequestObject) -> bytes:
    a, b = p.min_sequence, p.max_sequence
    return REQUEST_OBJECT.pack(
        a.site, a.host, a.number, 0, b.site, b.host, b.number, 0,
        p.min_time, p.max_time, *p.min_bounds, *p.max_bounds,
    )  # fmt: skip


def decode_reply_object(buf: bytes, start: int, length: int) -> ReplyObject:
    n = _list_size("Reply Object", length, RECORD_SIZE)
    _pad, count = COUNT_PAD.unpack_from(buf, start + 12)
    if count != n:
        raise Malformed(
            "count", f"Reply Object: count field says {count} records, the length holds {n}", 14
        )
    view = memoryview(buf)[start + 16 : start + length]
    return _rpo(tuple(map(_record_from, RECORD.iter_unpack(view))))


def encode_reply_object(p: ReplyObject) -> bytes:
    pack = RECORD.pack
    return b"".join(
        [COUNT_PAD.pack(0, len(p.records))] + [pack(*_record_values(r)) for r in p.records]
    )


# ---- JSON ---------------------------------------------------------------------------------


def _seq_json(s: SequenceRecord) -> Json:
    return {"site": s.site, "host": s.host, "number": s.number}


def _seq_from_json(v: object, where: str) -> SequenceRecord:
    if not isinstance(v, dict):
        raise JsonError(f"{where}: expected an object with site, host, number, got {v!r}")
    return SequenceRecord(
        _json.integer(v, "site", where),
        _json.integer(v, "host", where),
        _json.integer(v, "number", where),
    )


def create_modify_json(r: CreateModify) -> Json:
    return {
        "sequence": _seq_json(r.sequence),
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


def create_modify_from_json(o: Json, where: str) -> CreateModify:
    zero2 = [0.0, 0.0]
    fl = _json.floats
    return CreateModify(
        sequence=_seq_from_json(_json.get(o, "sequence", where), f"{where}.sequence"),
        object_id=_json.integer(o, "object_id", where),
        object_type=_json.integer(o, "object_type", where),
        object_material=_json.integer(o, "object_material", where),
        location=fl(o, "location", where, 3),  # type: ignore[arg-type]
        orientation=fl(o, "orientation", where, 3, [0.0, 0.0, 0.0]),  # type: ignore[arg-type]
        height=fl(o, "height", where, 2, zero2),  # type: ignore[arg-type]
        length=fl(o, "length", where, 2, zero2),  # type: ignore[arg-type]
        width=fl(o, "width", where, 2, zero2),  # type: ignore[arg-type]
        appearance=_json.integer(o, "appearance", where, 1),
    )


def deletion_json(p: Deletion) -> Json:
    return {
        "sequence": _seq_json(p.sequence),
        "object_id": p.object_id,
        "location": list(p.location),
    }


def deletion_from_json(o: Json, where: str) -> Deletion:
    return Deletion(
        _seq_from_json(_json.get(o, "sequence", where), f"{where}.sequence"),
        _json.integer(o, "object_id", where),
        _json.floats(o, "location", where, 3),  # type: ignore[arg-type]
    )


def sequence_list_json(p: RequestId | ReplyId) -> Json:
    return {"count": p.count, "entries": [_seq_json(e) for e in p.entries]}


def _entries_from_json(o: Json, where: str) -> tuple[SequenceRecord, ...]:
    entries = tuple(
        _seq_from_json(e, f"{where}.entries[{i}]")
        for i, e in enumerate(_json.items(o, "entries", where))
    )
    _json.checked_count(o, len(entries), where)
    return entries


def request_id_from_json(o: Json, where: str) -> RequestId:
    return RequestId(_entries_from_json(o, where))


def reply_id_from_json(o: Json, where: str) -> ReplyId:
    return ReplyId(_entries_from_json(o, where))


def request_object_json(p: RequestObject) -> Json:
    return {
        "min_sequence": _seq_json(p.min_sequence),
        "max_sequence": _seq_json(p.max_sequence),
        "min_time": p.min_time,
        "max_time": p.max_time,
        "min_bounds": list(p.min_bounds),
        "max_bounds": list(p.max_bounds),
    }


def request_object_from_json(o: Json, where: str) -> RequestObject:
    return RequestObject(
        _seq_from_json(_json.get(o, "min_sequence", where), f"{where}.min_sequence"),
        _seq_from_json(_json.get(o, "max_sequence", where), f"{where}.max_sequence"),
        _json.integer(o, "min_time", where),
        _json.integer(o, "max_time", where),
        _json.floats(o, "min_bounds", where, 3),  # type: ignore[arg-type]
        _json.floats(o, "max_bounds", where, 3),  # type: ignore[arg-type]
    )


def reply_object_json(p: ReplyObject) -> Json:
    return {"count": p.count, "records": [create_modify_json(r) for r in p.records]}


def reply_object_from_json(o: Json, where: str) -> ReplyObject:
    records = tuple(
        create_modify_from_json(r, f"{where}.records[{i}]")
        for i, r in enumerate(_json.items(o, "records", where))
    )
    _json.checked_count(o, len(records), where)
    return ReplyObject(records)


CODECS = (
    Codec(230, 0, "create_modify", CreateModify, decode_create_modify, encode_create_modify,
          create_modify_json, create_modify_from_json),
    Codec(231, 0, "deletion", Deletion, decode_deletion, encode_deletion,
          deletion_json, deletion_from_json),
    Codec(232, 0, "request_id", RequestId, decode_request_id, encode_request_id,
          sequence_list_json, request_id_from_json),
    Codec(233, 0, "reply_id", ReplyId, decode_reply_id, encode_request_id,
          sequence_list_json, reply_id_from_json),
    Codec(234, 0, "request_object", RequestObject, decode_request_object, encode_request_object,
          request_object_json, request_object_from_json),
    Codec(235, 0, "reply_object", ReplyObject, decode_reply_object, encode_reply_object,
          reply_object_json, reply_object_from_json),
)  # fmt: skip
