"""Fire (type 2, 96 bytes) and Detonation (type 3, 104 + 16n bytes), family 2 (warfare).

The layouts are the same in DIS 5, 6 and 7 (DIS 7 renames the burst descriptor "munition
descriptor" and widens what the fields may mean, not where they are).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from typing import ClassVar

from dynfx.dis import _check
from dynfx.dis._check import Vec3
from dynfx.dis._fast import builder
from dynfx.dis._wire import Codec, expect_at_least, expect_length
from dynfx.dis.enums import DetonationResult, PduType
from dynfx.dis.errors import FieldError
from dynfx.dis.records import (
    ENTITY_ID_BITS,
    BurstDescriptor,
    EntityId,
    VariableParameter,
    burst_from,
    burst_values,
    decode_variable_parameters,
    encode_variable_parameters,
)

FIRE = struct.Struct(">3H3H3H3HI3dBBHBBBBHHHH3ff")
FIRE_SIZE = 12 + FIRE.size  # 96
DETONATION = struct.Struct(">3H3H3H3H3f3dBBHBBBBHHHH3fBBH")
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


def decode_fire(buf: bytes, start: int, length: int) -> Fire:
    expect_length("Fire", length, FIRE_SIZE)
    v = FIRE.unpack_from(buf, start + 12)
    return _fire(
        v[0:3], v[3:6], v[6:9], v[9:12], v[12], v[13:16], burst_from(v[16:27]), v[27:30], v[30]
    )


def encode_fire(p: Fire) -> bytes:
    return FIRE.pack(
        *p.firing_entity_id, *p.target_entity_id, *p.munition_id, *p.event_id,
        p.fire_mission_index, *p.location, *burst_values(p.burst_descriptor), *p.velocity, p.range,
    )  # fmt: skip


def decode_detonation(buf: bytes, start: int, length: int) -> Detonation:
    expect_at_least("Detonation", length, DETONATION_SIZE)
    v = DETONATION.unpack_from(buf, start + 12)
    params = decode_variable_parameters(
        "Detonation", buf, start, v[33], DETONATION_SIZE, length, 101
    )
    return _det(
        v[0:3],
        v[3:6],
        v[6:9],
        v[9:12],
        v[12:15],
        v[15:18],
        burst_from(v[18:29]),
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


CODECS = (
    Codec(2, 2, "fire", Fire, decode_fire, encode_fire),
    Codec(3, 2, "detonation", Detonation, decode_detonation, encode_detonation),
)
