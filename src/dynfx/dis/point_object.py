"""Point Object State PDU (type 43, family 9, 88 bytes): DIS 7's standard way to show a crater to
other vendors' simulators (object type domain/kind/category/subcategory = 0.1.1.3? see
``CRATER_OBJECT_TYPE``; specific appearance: diameter in metres bits 0-7, depth in cm bits 8-15).

12 object ID, 18 referenced object ID, 24 update number u16, 26 force ID u8, 27 modifications u8,
28 object type (domain, kind, category, subcategory u8), 32 location 3*f64, 56 orientation 3*f32,
68 specific appearance u32, 72 general appearance u16, 74 padding, 76 requester simulation address
(site, application), 80 receiving simulation address, 84 padding u32.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from dynfx.dis import _check, _json
from dynfx.dis._check import Vec3
from dynfx.dis._fast import builder
from dynfx.dis._json import Json
from dynfx.dis._wire import Codec, expect_length
from dynfx.dis.enums import PduType
from dynfx.dis.layout import define, f32, f64, u8, u16, u32
from dynfx.dis.records import ENTITY_ID_BITS, EntityId, entity_id

POINT_OBJECT_STATE_LAYOUT = define(
    "point_object_state",  # the fixed part after the header
    entity_id("object_id"), entity_id("referenced_object_id"), u16("update_number"),
    u8("force_id"), u8("modifications"), u8("object_type", 4), f64("location", 3),
    f32("orientation", 3), u32("specific_appearance"), u16("general_appearance"), u16("_pad0"),
    u16("requester_id", 2), u16("receiver_id", 2), u32("_pad1"),
)  # fmt: skip
POS = POINT_OBJECT_STATE_LAYOUT.struct
POINT_OBJECT_STATE_SIZE = 12 + POS.size  # 88
ObjectKind = tuple[int, int, int, int]  # domain, kind, category, subcategory
CRATER_OBJECT_TYPE: ObjectKind = (0, 1, 1, 3)  # SISO-REF-010 point object 1.1.3 crater (any domain)


def crater_appearance(diameter_m: float, depth_m: float) -> int:
    """Specific appearance of a crater point object: diameter (m) bits 0-7, depth (cm) bits 8-15."""
    d = max(0, min(255, round(diameter_m)))
    z = max(0, min(255, round(depth_m * 100.0)))
    return d | (z << 8)


@dataclass(frozen=True, slots=True)
class PointObjectState:
    PDU_TYPE: ClassVar[int] = PduType.POINT_OBJECT_STATE
    NAME: ClassVar[str] = "point_object_state"

    object_id: EntityId
    referenced_object_id: EntityId = (0, 0, 0)
    update_number: int = 0
    force_id: int = 0
    modifications: int = 0
    object_type: ObjectKind = CRATER_OBJECT_TYPE
    location: Vec3 = (0.0, 0.0, 0.0)
    orientation: Vec3 = (0.0, 0.0, 0.0)
    specific_appearance: int = 0
    general_appearance: int = 0
    requester_id: tuple[int, int] = (0, 0)
    receiver_id: tuple[int, int] = (0xFFFF, 0xFFFF)

    def __post_init__(self) -> None:
        _check.uints(self, "object_id", self.object_id, ENTITY_ID_BITS)
        _check.uints(self, "referenced_object_id", self.referenced_object_id, ENTITY_ID_BITS)
        _check.uint(self, "update_number", self.update_number, 16)
        _check.uint(self, "force_id", self.force_id, 8)
        _check.uint(self, "modifications", self.modifications, 8)
        _check.uints(self, "object_type", self.object_type, (8, 8, 8, 8))
        _check.vec3_f64(self, "location", self.location)
        _check.vec3_f32(self, "orientation", self.orientation)
        _check.uint(self, "specific_appearance", self.specific_appearance, 32)
        _check.uint(self, "general_appearance", self.general_appearance, 16)
        _check.uints(self, "requester_id", self.requester_id, (16, 16))
        _check.uints(self, "receiver_id", self.receiver_id, (16, 16))


_pos = builder(PointObjectState)


def decode_point_object_state(buf: bytes, start: int, length: int) -> PointObjectState:
    expect_length("Point Object State", length, POINT_OBJECT_STATE_SIZE)
    v = POS.unpack_from(buf, start + 12)
    return _pos(
        v[0:3],
        v[3:6],
        v[6],
        v[7],
        v[8],
        v[9:13],
        v[13:16],
        v[16:19],
        v[19],
        v[20],
        v[22:24],
        v[24:26],
    )


def encode_point_object_state(p: PointObjectState) -> bytes:
    return POS.pack(
        *p.object_id, *p.referenced_object_id, p.update_number, p.force_id, p.modifications,
        *p.object_type, *p.location, *p.orientation, p.specific_appearance, p.general_appearance, 0,
        *p.requester_id, *p.receiver_id, 0,
    )  # fmt: skip


def point_object_state_json(p: PointObjectState) -> Json:
    return {
        "object_id": list(p.object_id),
        "referenced_object_id": list(p.referenced_object_id),
        "update_number": p.update_number,
        "force_id": p.force_id,
        "modifications": p.modifications,
        "object_type": list(p.object_type),
        "location": list(p.location),
        "orientation": list(p.orientation),
        "specific_appearance": p.specific_appearance,
        "general_appearance": p.general_appearance,
        "requester_id": list(p.requester_id),
        "receiver_id": list(p.receiver_id),
    }


def point_object_state_from_json(o: Json, where: str) -> PointObjectState:
    i, ids, fl = _json.integer, _json.integers, _json.floats
    return PointObjectState(
        ids(o, "object_id", where, 3),  # type: ignore[arg-type]
        ids(o, "referenced_object_id", where, 3, [0, 0, 0]),  # type: ignore[arg-type]
        i(o, "update_number", where, 0),
        i(o, "force_id", where, 0),
        i(o, "modifications", where, 0),
        ids(o, "object_type", where, 4, [0, 1, 1, 3]),  # type: ignore[arg-type]
        fl(o, "location", where, 3),  # type: ignore[arg-type]
        fl(o, "orientation", where, 3, _json.z3()),  # type: ignore[arg-type]
        i(o, "specific_appearance", where, 0),
        i(o, "general_appearance", where, 0),
        ids(o, "requester_id", where, 2, [0, 0]),  # type: ignore[arg-type]
        ids(o, "receiver_id", where, 2, [0xFFFF, 0xFFFF]),  # type: ignore[arg-type]
    )


CODECS = (
    Codec(43, 9, "point_object_state", PointObjectState, decode_point_object_state,
          encode_point_object_state, point_object_state_json, point_object_state_from_json),
)  # fmt: skip
