"""dynfx.dis: a sans-IO DIS codec (bytes in, typed PDUs out, and back).

The six Destructible Entity PDUs of the thesis (types 230-235), Entity State, Fire, Detonation,
Point Object State and Environmental Process are modelled; every other PDU type is kept as header +
raw body. Models are frozen, slotted dataclasses that validate themselves; :func:`decode_datagram`
never raises for remote data.
"""

from __future__ import annotations

from dynfx.dis.bundle import (
    DEFAULT_MAX_DATAGRAM,
    Decoded,
    DecodeError,
    DecodeStats,
    decode_datagram,
    encode_bundle,
    encode_pdu,
)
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
from dynfx.dis.enums import (
    Appearance,
    DeadReckoningAlgorithm,
    DetonationResult,
    Material,
    ObjectType,
    PduType,
    ProtocolFamily,
)
from dynfx.dis.environmental import EnvironmentalProcess, EnvironmentRecord
from dynfx.dis.errors import FieldError
from dynfx.dis.header import HEADER_SIZE, Header
from dynfx.dis.point_object import PointObjectState
from dynfx.dis.records import BurstDescriptor, VariableParameter
from dynfx.dis.unknown import UnknownPdu
from dynfx.dis.warfare import Detonation, Fire

__all__ = [
    "DEFAULT_MAX_DATAGRAM",
    "HEADER_SIZE",
    "Appearance",
    "BurstDescriptor",
    "CreateModify",
    "DeadReckoning",
    "DeadReckoningAlgorithm",
    "DecodeError",
    "DecodeStats",
    "Decoded",
    "Deletion",
    "Detonation",
    "DetonationResult",
    "EntityState",
    "EnvironmentRecord",
    "EnvironmentalProcess",
    "FieldError",
    "Fire",
    "Header",
    "Marking",
    "Material",
    "ObjectType",
    "PduType",
    "PointObjectState",
    "ProtocolFamily",
    "ReplyId",
    "ReplyObject",
    "RequestId",
    "RequestObject",
    "SequenceRecord",
    "UnknownPdu",
    "VariableParameter",
    "decode_datagram",
    "encode_bundle",
    "encode_pdu",
]
