"""Fire (type 2, 96 bytes) and Detonation (type 3, 104 + 16n bytes), family 2 (warfare).

The layouts are the same in DIS 5, 6 and 7 (DIS 7 renames the burst descriptor "munition
descriptor" and widens what the fields may mean, not where they are).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from dynfx.dis import _check, _json
from dynfx.dis._check import Vec3
from dynfx.dis._fast import builder
from dynfx.dis._json import Json
from dynfx.dis._wire import Codec, expect_at_least, expect_length
from dynfx.dis.enums import DetonationResult, PduType
from dynfx.dis.errors import FieldError
from dynfx.dis.layout import define, f32, f64, u8, u16, u32
from dynfx.dis.records import (
    BURST_LAYOUT,
    ENTITY_ID_BITS,
    BurstDescriptor,
    EntityId,
    VariableParameter,
    build_burst,
    burst_from_json,
    burst_json,
    burst_values,
    decode_variable_parameters,
    encode_variable_parameters,
    entity_id,
    variable_parameters_from_json,
    variable_parameters_json,
)

_IDS = tuple(
    entity_id(n) for n in ("firing_entity_id", "target_entity_id", "munition_id", "event_id")
)
# The fixed parts after the header; the names are the columns of dynfx.dis.batch_state.
FIRE_LAYOUT = define(
    "fire",
    *_IDS, u32("fire_mission_index"), f64("location", 3), *BURST_LAYOUT.fields,
    f32("velocity", 3), f32("range"),
)  # fmt: skip
DETONATION_LAYOUT = define(
    "detonation",
    *_IDS, f32("velocity", 3), f64("location", 3), *BURST_LAYOUT.fields,
    f32("entity_location", 3), u8("detonation_result"), u8("variable_parameter_count"),
    u16("detonation_padding"),
)  # fmt: skip
FIRE = FIRE_LAYOUT.struct
FIRE_SIZE = 12 + FIRE.size  # 96
DETONATION = DETONATION_LAYOUT.struct
DETONATION_SIZE = 12 + DETONATION.size  # 104


@dataclass(frozen=True, slots=True)
class Fire:
    PDU_TYPE: ClassVar[int] = PduType.FIRE
    NAME: ClassVar[str] = "fire"

    firing_entity_id: EntityId
    target_entity_id: EntityId = (0, 0, 0)
    munition_id: EntityId = (0, 0, 0)
    event_id: EntityId = (0, 0, 0)
    fire_mission_index: int = 0
    location: Vec3 = (0.0, 0.0, 0.0)
    burst_descriptor: BurstDescriptor = field(default_factory=BurstDescriptor)
    velocity: Vec3 = (0.0, 0.0, 0.0)
    range: float = 0.0

    def __post_init__(self) -> None:
        for name in ("firing_entity_id", "target_entity_id", "munition_id", "event_id"):
            _check.uints(self, name, getattr(self, name), ENTITY_ID_BITS)
        _check.uint(self, "fire_mission_index", self.fire_mission_index, 32)
        _check.vec3_f64(self, "location", self.location)
        if not isinstance(self.burst_descriptor, BurstDescriptor):
            raise FieldError("Fire.burst_descriptor: expected BurstDescriptor")
        _check.vec3_f32(self, "velocity", self.velocity)
        _check.f32(self, "range", self.range)


@dataclass(frozen=True, slots=True)
class Detonation:
    PDU_TYPE: ClassVar[int] = PduType.DETONATION
    NAME: ClassVar[str] = "detonation"

    firing_entity_id: EntityId
    target_entity_id: EntityId = (0, 0, 0)
    munition_id: EntityId = (0, 0, 0)
    event_id: EntityId = (0, 0, 0)
    velocity: Vec3 = (0.0, 0.0, 0.0)
    location: Vec3 = (0.0, 0.0, 0.0)
    burst_descriptor: BurstDescriptor = field(default_factory=BurstDescriptor)
    entity_location: Vec3 = (0.0, 0.0, 0.0)
    detonation_result: int = DetonationResult.GROUND_IMPACT
    variable_parameters: tuple[VariableParameter, ...] = ()
    padding: int = 0  # the 16 bits at offset 102, kept so real traffic re-encodes exactly

    def __post_init__(self) -> None:
        for name in ("firing_entity_id", "target_entity_id", "munition_id", "event_id"):
            _check.uints(self, name, getattr(self, name), ENTITY_ID_BITS)
        _check.vec3_f32(self, "velocity", self.velocity)
        _check.vec3_f64(self, "location", self.location)
        if not isinstance(self.burst_descriptor, BurstDescriptor):
            raise FieldError("Detonation.burst_descriptor: expected BurstDescriptor")
        _check.vec3_f32(self, "entity_location", self.entity_location)
        _check.uint(self, "detonation_result", self.detonation_result, 8)
        _check.tuple_of(
            self, "variable_parameters", self.variable_parameters, VariableParameter, 255
        )
        _check.uint(self, "padding", self.padding, 16)


_fire = builder(Fire)
_det = builder(Detonation)
_unpack_fire = FIRE.unpack_from
_unpack_detonation = DETONATION.unpack_from


def decode_fire(buf: bytes, start: int, length: int) -> Fire:
    if length != FIRE_SIZE:
        expect_length("Fire", length, FIRE_SIZE)
    v = _unpack_fire(buf, start + 12)
    burst = build_burst(v[16:23], v[23], v[24], v[25], v[26])
    return _fire(v[0:3], v[3:6], v[6:9], v[9:12], v[12], v[13:16], burst, v[27:30], v[30])


def encode_fire(p: Fire) -> bytes:
    return FIRE.pack(
        *p.firing_entity_id, *p.target_entity_id, *p.munition_id, *p.event_id,
        p.fire_mission_index, *p.location, *burst_values(p.burst_descriptor), *p.velocity, p.range,
    )  # fmt: skip


def decode_detonation(buf: bytes, start: int, length: int) -> Detonation:
    if length < DETONATION_SIZE:
        expect_at_least("Detonation", length, DETONATION_SIZE)
    v = _unpack_detonation(buf, start + 12)
    if v[33] or length != DETONATION_SIZE:
        params = decode_variable_parameters(
            "Detonation", buf, start, v[33], DETONATION_SIZE, length, 101
        )
    else:
        params = ()
    return _det(
        v[0:3],
        v[3:6],
        v[6:9],
        v[9:12],
        v[12:15],
        v[15:18],
        build_burst(v[18:25], v[25], v[26], v[27], v[28]),
        v[29:32],
        v[32],
        params,
        v[34],
    )


def encode_detonation(p: Detonation) -> bytes:
    fixed = DETONATION.pack(
        *p.firing_entity_id, *p.target_entity_id, *p.munition_id, *p.event_id, *p.velocity,
        *p.location, *burst_values(p.burst_descriptor), *p.entity_location, p.detonation_result,
        len(p.variable_parameters), p.padding,
    )  # fmt: skip
    return fixed + encode_variable_parameters(p.variable_parameters)


# ---- JSON ---------------------------------------------------------------------------------


def fire_json(p: Fire) -> Json:
    return {
        "firing_entity_id": list(p.firing_entity_id),
        "target_entity_id": list(p.target_entity_id),
        "munition_id": list(p.munition_id),
        "event_id": list(p.event_id),
        "fire_mission_index": p.fire_mission_index,
        "location": list(p.location),
        "burst_descriptor": burst_json(p.burst_descriptor),
        "velocity": list(p.velocity),
        "range": p.range,
    }


def fire_from_json(o: Json, where: str) -> Fire:
    ids, fl, z3 = _json.integers, _json.floats, _json.z3
    return Fire(
        ids(o, "firing_entity_id", where, 3),  # type: ignore[arg-type]
        ids(o, "target_entity_id", where, 3, [0, 0, 0]),  # type: ignore[arg-type]
        ids(o, "munition_id", where, 3, [0, 0, 0]),  # type: ignore[arg-type]
        ids(o, "event_id", where, 3, [0, 0, 0]),  # type: ignore[arg-type]
        _json.integer(o, "fire_mission_index", where, 0),
        fl(o, "location", where, 3),  # type: ignore[arg-type]
        burst_from_json(o, where),
        fl(o, "velocity", where, 3, z3()),  # type: ignore[arg-type]
        float(o.get("range", 0.0)),
    )


def detonation_json(p: Detonation) -> Json:
    out: Json = {
        "firing_entity_id": list(p.firing_entity_id),
        "target_entity_id": list(p.target_entity_id),
        "munition_id": list(p.munition_id),
        "event_id": list(p.event_id),
        "velocity": list(p.velocity),
        "location": list(p.location),
        "burst_descriptor": burst_json(p.burst_descriptor),
        "entity_location": list(p.entity_location),
        "detonation_result": p.detonation_result,
        "variable_parameters": variable_parameters_json(p.variable_parameters),
    }
    if p.padding:
        out["padding"] = p.padding
    return out


def detonation_from_json(o: Json, where: str) -> Detonation:
    ids, fl, z3 = _json.integers, _json.floats, _json.z3
    return Detonation(
        ids(o, "firing_entity_id", where, 3),  # type: ignore[arg-type]
        ids(o, "target_entity_id", where, 3, [0, 0, 0]),  # type: ignore[arg-type]
        ids(o, "munition_id", where, 3, [0, 0, 0]),  # type: ignore[arg-type]
        ids(o, "event_id", where, 3, [0, 0, 0]),  # type: ignore[arg-type]
        fl(o, "velocity", where, 3, z3()),  # type: ignore[arg-type]
        fl(o, "location", where, 3),  # type: ignore[arg-type]
        burst_from_json(o, where),
        fl(o, "entity_location", where, 3, z3()),  # type: ignore[arg-type]
        _json.integer(o, "detonation_result", where, 3),
        variable_parameters_from_json(o, where),
        _json.integer(o, "padding", where, 0),
    )


CODECS = (
    Codec(2, 2, "fire", Fire, decode_fire, encode_fire, fire_json, fire_from_json),
    Codec(3, 2, "detonation", Detonation, decode_detonation, encode_detonation,
          detonation_json, detonation_from_json),
)  # fmt: skip
