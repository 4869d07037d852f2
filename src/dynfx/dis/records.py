"""Records shared by the standard PDUs: entity IDs, entity types, variable parameters, burst
descriptors."""

from __future__ import annotations

import struct
from dataclasses import dataclass

from dynfx.dis import _check
from dynfx.dis._fast import builder
from dynfx.dis._wire import Malformed

EntityId = tuple[int, int, int]  # site, application, entity (or event number)
EntityType = tuple[
    int, int, int, int, int, int, int
]  # kind, domain, country, category, sub, specific, extra
ENTITY_ID_BITS = (16, 16, 16)
ENTITY_TYPE_BITS = (8, 8, 16, 8, 8, 8, 8)
VARIABLE_PARAMETER = struct.Struct(">B15s")
VARIABLE_PARAMETER_SIZE = 16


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


BURST = struct.Struct(">BBHBBBBHHHH")
_vp = builder(VariableParameter)
_burst = builder(BurstDescriptor)


def burst_from(v: tuple[int, ...]) -> BurstDescriptor:
    return _burst(v[0:7], v[7], v[8], v[9], v[10])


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
