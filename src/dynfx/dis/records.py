"""Records shared by the standard PDUs: entity IDs, entity types, variable parameters, burst
descriptors (layouts, codecs and JSON forms)."""

from __future__ import annotations

from dataclasses import dataclass

from dynfx.dis import _check, _json
from dynfx.dis._fast import builder
from dynfx.dis._json import Json
from dynfx.dis._wire import Malformed
from dynfx.dis.layout import Field, define, raw, u8, u16

EntityId = tuple[int, int, int]  # site, application, entity (or event number)
EntityType = tuple[
    int, int, int, int, int, int, int
]  # kind, domain, country, category, sub, specific, extra
ENTITY_ID_BITS = (16, 16, 16)
ENTITY_TYPE_BITS = (8, 8, 16, 8, 8, 8, 8)
ENTITY_TYPE_NAMES = ("kind", "domain", "country", "category", "subcategory", "specific", "extra")


def entity_id(name: str) -> Field:
    """An entity (or event) ID: site, application, entity, 3 u16."""
    return u16(name, 3)


def entity_type(prefix: str) -> tuple[Field, ...]:
    """The 8 bytes of an entity type, one field per part (``prefix.kind`` ...)."""
    return tuple((u16 if n == "country" else u8)(f"{prefix}.{n}") for n in ENTITY_TYPE_NAMES)


VARIABLE_PARAMETER_LAYOUT = define("variable_parameter", u8("record_type"), raw("data", 15))
VARIABLE_PARAMETER = VARIABLE_PARAMETER_LAYOUT.struct
VARIABLE_PARAMETER_SIZE = 16
BURST_LAYOUT = define(
    "burst_descriptor",
    *entity_type("munition_type"), u16("warhead"), u16("fuse"), u16("quantity"), u16("rate"),
)  # fmt: skip


@dataclass(frozen=True, slots=True)
class VariableParameter:
    """A 16-byte variable parameter record (articulated part, attached part ...), kept raw."""

    record_type: int
    data: bytes = bytes(15)

    def __post_init__(self) -> None:
        _check.uint(self, "record_type", self.record_type, 8)
        _check.raw(self, "data", self.data, 15)


@dataclass(frozen=True, slots=True)
class BurstDescriptor:
    """Munition (DIS 7: munition descriptor): type, warhead, fuse, quantity, rate."""

    munition_type: EntityType = (0, 0, 0, 0, 0, 0, 0)
    warhead: int = 0
    fuse: int = 0
    quantity: int = 1
    rate: int = 0

    def __post_init__(self) -> None:
        _check.uints(self, "munition_type", self.munition_type, ENTITY_TYPE_BITS)
        _check.uint(self, "warhead", self.warhead, 16)
        _check.uint(self, "fuse", self.fuse, 16)
        _check.uint(self, "quantity", self.quantity, 16)
        _check.uint(self, "rate", self.rate, 16)


BURST = BURST_LAYOUT.struct
_vp = builder(VariableParameter)
# BurstDescriptor(munition_type, warhead, fuse, quantity, rate) from unpacked wire values
build_burst = builder(BurstDescriptor)


def burst_values(b: BurstDescriptor) -> tuple[int, ...]:
    return (*b.munition_type, b.warhead, b.fuse, b.quantity, b.rate)


def decode_variable_parameters(
    name: str, buf: bytes, start: int, count: int, fixed: int, length: int, count_offset: int
) -> tuple[VariableParameter, ...]:
    expected = fixed + VARIABLE_PARAMETER_SIZE * count
    if length != expected:
        raise Malformed(
            "count",
            f"{name}: {count} variable parameters need {expected} bytes, the length field says {length}",
            count_offset,
        )
    if not count:
        return ()
    view = memoryview(buf)[start + fixed : start + length]
    return tuple(_vp(t, d) for t, d in VARIABLE_PARAMETER.iter_unpack(view))


def encode_variable_parameters(params: tuple[VariableParameter, ...]) -> bytes:
    pack = VARIABLE_PARAMETER.pack
    return b"".join(pack(p.record_type, p.data) for p in params)


# ---- JSON -----------------------------------------------------------------------------------


def variable_parameters_json(params: tuple[VariableParameter, ...]) -> list[Json]:
    return [{"record_type": p.record_type, "data_hex": p.data.hex()} for p in params]


def variable_parameters_from_json(o: Json, where: str) -> tuple[VariableParameter, ...]:
    out = []
    for i, v in enumerate(_json.items(o, "variable_parameters", where)):
        w = f"{where}.variable_parameters[{i}]"
        out.append(
            VariableParameter(_json.integer(v, "record_type", w), _json.hexbytes(v, "data_hex", w))
        )
    return tuple(out)


def burst_json(b: BurstDescriptor) -> Json:
    return {
        "munition_type": list(b.munition_type),
        "warhead": b.warhead,
        "fuse": b.fuse,
        "quantity": b.quantity,
        "rate": b.rate,
    }


def burst_from_json(o: Json, where: str) -> BurstDescriptor:
    b = o.get("burst_descriptor", {})
    w = f"{where}.burst_descriptor"
    return BurstDescriptor(
        _json.integers(b, "munition_type", w, 7, [0] * 7),  # type: ignore[arg-type]
        _json.integer(b, "warhead", w, 0),
        _json.integer(b, "fuse", w, 0),
        _json.integer(b, "quantity", w, 1),
        _json.integer(b, "rate", w, 0),
    )
