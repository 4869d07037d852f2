"""Entity State PDU (type 1, family 1): 144 + 16n bytes, identical in DIS 5, 6 and 7.

12 entity ID, 18 force ID, 19 number of variable parameters, 20 entity type, 28 alternative entity
type, 36 linear velocity 3*f32, 48 location 3*f64 (ECEF metres), 72 orientation psi, theta, phi f32,
84 appearance u32, 88 dead-reckoning algorithm u8, 89 other parameters (15 bytes, kept raw),
104 linear acceleration 3*f32, 116 angular velocity 3*f32, 128 marking (character set + 11 bytes),
140 capabilities u32, 144 variable parameter records.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

from dynfx.dis import _check, _json
from dynfx.dis._check import Vec3
from dynfx.dis._fast import builder
from dynfx.dis._json import Json
from dynfx.dis._wire import Codec, expect_at_least
from dynfx.dis.enums import DeadReckoningAlgorithm, PduType
from dynfx.dis.errors import FieldError, JsonError
from dynfx.dis.layout import define, f32, f64, raw, text, u8, u32
from dynfx.dis.records import (
    ENTITY_ID_BITS,
    ENTITY_TYPE_BITS,
    EntityId,
    EntityType,
    VariableParameter,
    decode_variable_parameters,
    encode_variable_parameters,
    entity_id,
    entity_type,
    variable_parameters_from_json,
    variable_parameters_json,
)

# The fixed part after the header; the names are the columns of dynfx.dis.batch_state.
ENTITY_STATE_LAYOUT = define(
    "entity_state",
    entity_id("entity_id"), u8("force_id"), u8("variable_parameter_count"),
    *entity_type("entity_type"), *entity_type("alternative_entity_type"),
    f32("linear_velocity", 3), f64("location", 3), f32("orientation", 3), u32("appearance"),
    u8("dead_reckoning_algorithm"), raw("dead_reckoning_other_parameters", 15),
    f32("linear_acceleration", 3), f32("angular_velocity", 3),
    u8("marking_character_set"), text("marking", 11), u32("capabilities"),
)  # fmt: skip
FIXED = ENTITY_STATE_LAYOUT.struct
ENTITY_STATE_SIZE = 12 + FIXED.size  # 144
MAX_VARIABLE_PARAMETERS = 255


@dataclass(frozen=True, slots=True)
class DeadReckoning:
    """Dead-reckoning parameters: algorithm (1-9), 15 other bytes kept raw, acceleration
    (m/s^2) and angular velocity (rad/s, body axes)."""

    algorithm: int = DeadReckoningAlgorithm.RVW
    other_parameters: bytes = bytes(15)
    linear_acceleration: Vec3 = (0.0, 0.0, 0.0)
    angular_velocity: Vec3 = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        _check.uint(self, "algorithm", self.algorithm, 8)
        _check.raw(self, "other_parameters", self.other_parameters, 15)
        _check.vec3_f32(self, "linear_acceleration", self.linear_acceleration)
        _check.vec3_f32(self, "angular_velocity", self.angular_velocity)


@dataclass(frozen=True, slots=True)
class Marking:
    """Character set (1 = ASCII) and 11 bytes of text, NUL-padded."""

    character_set: int = 1
    text: bytes = bytes(11)

    def __post_init__(self) -> None:
        _check.uint(self, "character_set", self.character_set, 8)
        t = self.text
        if isinstance(t, str):
            try:
                t = t.encode("latin-1")
            except UnicodeEncodeError:
                raise FieldError(f"Marking.text: {t!r} is not latin-1") from None
        if not isinstance(t, bytes | bytearray) or len(t) > 11:
            raise FieldError(f"Marking.text: expected at most 11 bytes, got {t!r}")
        object.__setattr__(self, "text", bytes(t).ljust(11, b"\0"))

    @property
    def string(self) -> str:
        return self.text.split(b"\0", 1)[0].decode("latin-1")


@dataclass(frozen=True, slots=True)
class EntityState:
    PDU_TYPE: ClassVar[int] = PduType.ENTITY_STATE
    NAME: ClassVar[str] = "entity_state"

    entity_id: EntityId
    force_id: int = 0
    entity_type: EntityType = (0, 0, 0, 0, 0, 0, 0)
    alternative_entity_type: EntityType = (0, 0, 0, 0, 0, 0, 0)
    linear_velocity: Vec3 = (0.0, 0.0, 0.0)
    location: Vec3 = (0.0, 0.0, 0.0)
    orientation: Vec3 = (0.0, 0.0, 0.0)
    appearance: int = 0
    dead_reckoning: DeadReckoning = field(default_factory=DeadReckoning)
    marking: Marking = field(default_factory=Marking)
    capabilities: int = 0
    variable_parameters: tuple[VariableParameter, ...] = ()

    def __post_init__(self) -> None:
        _check.uints(self, "entity_id", self.entity_id, ENTITY_ID_BITS)
        _check.uint(self, "force_id", self.force_id, 8)
        _check.uints(self, "entity_type", self.entity_type, ENTITY_TYPE_BITS)
        _check.uints(
            self, "alternative_entity_type", self.alternative_entity_type, ENTITY_TYPE_BITS
        )
        _check.vec3_f32(self, "linear_velocity", self.linear_velocity)
        _check.vec3_f64(self, "location", self.location)
        _check.vec3_f32(self, "orientation", self.orientation)
        _check.uint(self, "appearance", self.appearance, 32)
        if not isinstance(self.dead_reckoning, DeadReckoning):
            raise FieldError("EntityState.dead_reckoning: expected DeadReckoning")
        if isinstance(self.marking, str | bytes):  # convenience: ASCII text
            object.__setattr__(self, "marking", Marking(1, self.marking))
        if not isinstance(self.marking, Marking):
            raise FieldError("EntityState.marking: expected Marking or text")
        _check.uint(self, "capabilities", self.capabilities, 32)
        _check.tuple_of(
            self,
            "variable_parameters",
            self.variable_parameters,
            VariableParameter,
            MAX_VARIABLE_PARAMETERS,
        )


_es = builder(EntityState)
_dr = builder(DeadReckoning)
_mark = builder(Marking)
_unpack = FIXED.unpack_from


def decode_entity_state(buf: bytes, start: int, length: int) -> EntityState:
    if length < ENTITY_STATE_SIZE:
        expect_at_least("Entity State", length, ENTITY_STATE_SIZE)
    v = _unpack(buf, start + 12)
    if v[4] or length != ENTITY_STATE_SIZE:  # most Entity States carry no variable parameters
        params = decode_variable_parameters(
            "Entity State", buf, start, v[4], ENTITY_STATE_SIZE, length, 19
        )
    else:
        params = ()
    return _es(
        v[0:3],
        v[3],
        v[5:12],
        v[12:19],
        v[19:22],
        v[22:25],
        v[25:28],
        v[28],
        _dr(v[29], v[30], v[31:34], v[34:37]),
        _mark(v[37], v[38]),
        v[39],
        params,
    )


def encode_entity_state(p: EntityState) -> bytes:
    dr, mk = p.dead_reckoning, p.marking
    fixed = FIXED.pack(
        *p.entity_id, p.force_id, len(p.variable_parameters), *p.entity_type,
        *p.alternative_entity_type, *p.linear_velocity, *p.location, *p.orientation, p.appearance,
        dr.algorithm, dr.other_parameters, *dr.linear_acceleration, *dr.angular_velocity,
        mk.character_set, mk.text, p.capabilities,
    )  # fmt: skip
    if not p.variable_parameters:
        return fixed
    return fixed + encode_variable_parameters(p.variable_parameters)


# ---- JSON ---------------------------------------------------------------------------------


def _marking_json(m: Marking) -> Json:
    out: Json = {"character_set": m.character_set, "text": m.string}
    if Marking(m.character_set, m.string.encode("latin-1")).text != m.text:
        out["text_hex"] = m.text.hex()  # bytes after the first NUL: kept so the PDU re-encodes
    return out


def entity_state_json(p: EntityState) -> Json:
    dr = p.dead_reckoning
    return {
        "entity_id": list(p.entity_id),
        "force_id": p.force_id,
        "entity_type": list(p.entity_type),
        "alternative_entity_type": list(p.alternative_entity_type),
        "linear_velocity": list(p.linear_velocity),
        "location": list(p.location),
        "orientation": list(p.orientation),
        "appearance": p.appearance,
        "dead_reckoning": {
            "algorithm": dr.algorithm,
            "other_parameters_hex": dr.other_parameters.hex(),
            "linear_acceleration": list(dr.linear_acceleration),
            "angular_velocity": list(dr.angular_velocity),
        },
        "marking": _marking_json(p.marking),
        "capabilities": p.capabilities,
        "variable_parameters": variable_parameters_json(p.variable_parameters),
    }


def entity_state_from_json(o: Json, where: str) -> EntityState:
    dr = o.get("dead_reckoning", {})
    mk = o.get("marking", {})
    wd, wm = f"{where}.dead_reckoning", f"{where}.marking"
    if "text_hex" in mk:
        mark = _json.hexbytes(mk, "text_hex", wm)
    else:
        s = mk.get("text", "")
        if not isinstance(s, str):
            raise JsonError(f"{wm}.text: expected a string, got {s!r}")
        try:
            mark = s.encode("latin-1")
        except UnicodeEncodeError:
            raise JsonError(f"{wm}.text: {s!r} is not latin-1 text") from None
    i, fl, z3 = _json.integer, _json.floats, _json.z3
    return EntityState(
        entity_id=_json.integers(o, "entity_id", where, 3),  # type: ignore[arg-type]
        force_id=i(o, "force_id", where, 0),
        entity_type=_json.integers(o, "entity_type", where, 7, [0] * 7),  # type: ignore[arg-type]
        alternative_entity_type=_json.integers(o, "alternative_entity_type", where, 7, [0] * 7),  # type: ignore[arg-type]
        linear_velocity=fl(o, "linear_velocity", where, 3, z3()),  # type: ignore[arg-type]
        location=fl(o, "location", where, 3),  # type: ignore[arg-type]
        orientation=fl(o, "orientation", where, 3, z3()),  # type: ignore[arg-type]
        appearance=i(o, "appearance", where, 0),
        dead_reckoning=DeadReckoning(
            i(dr, "algorithm", wd, 4),
            _json.hexbytes(dr, "other_parameters_hex", wd, "00" * 15),
            fl(dr, "linear_acceleration", wd, 3, z3()),  # type: ignore[arg-type]
            fl(dr, "angular_velocity", wd, 3, z3()),  # type: ignore[arg-type]
        ),
        marking=Marking(i(mk, "character_set", wm, 1), mark),
        capabilities=i(o, "capabilities", where, 0),
        variable_parameters=variable_parameters_from_json(o, where),
    )


CODECS = (
    Codec(1, 1, "entity_state", EntityState, decode_entity_state, encode_entity_state,
          entity_state_json, entity_state_from_json),
)  # fmt: skip
