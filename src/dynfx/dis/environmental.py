"""Environmental Process PDU (type 41, family 9, 32 + records bytes): a weather, smoke or obscurant
process of the synthetic environment (IEEE 1278.1a-1998 / 1278.1-2012).

12 environmental process ID (site, application, object u16), 18 environment type (entity type
record), 26 model type u8, 27 environment status u8 (bit 0 last PDU of the process, bit 1 active),
28 number of environment records u16, 30 sequence number u16, 32 environment records.

An environment record is a 32-bit record type (SISO-REF-010: 655360 point record 1, 65536 bounding
sphere, 5242880 rectangular volume 1 ... and vendors' own), a 16-bit length in bits, an 8-bit index,
8 bits of padding and its record-specific data. dynfx keeps each record typed but raw. The length's
meaning differs by version, as real traffic shows: DIS 7 counts the whole record, 8-byte record
header included (VR-Forces 5 in DIS 7); earlier versions count only the data after the record header
(VR-Forces 3.10 in DIS 5). The decoder reads the version from the PDU header, and each record keeps
its length field as sent so that it re-encodes byte for byte.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from dynfx.dis import _check, _json
from dynfx.dis._fast import builder
from dynfx.dis._json import Json
from dynfx.dis._wire import Codec, Malformed, expect_at_least
from dynfx.dis.enums import PduType
from dynfx.dis.errors import FieldError, JsonError
from dynfx.dis.header import DEFAULT_VERSION
from dynfx.dis.layout import define, u8, u16, u32
from dynfx.dis.records import (
    ENTITY_ID_BITS,
    ENTITY_TYPE_BITS,
    EntityId,
    EntityType,
    entity_id,
    entity_type,
)

ENVIRONMENTAL_PROCESS_LAYOUT = define(
    "environmental_process",  # the fixed part after the header
    entity_id("environmental_process_id"), *entity_type("environment_type"), u8("model_type"),
    u8("environment_status"), u16("record_count"), u16("sequence_number"),
)  # fmt: skip
ENVIRONMENT_RECORD_LAYOUT = define(
    "environment_record_header", u32("record_type"), u16("length"), u8("index"), u8("padding")
)
_FIXED = ENVIRONMENTAL_PROCESS_LAYOUT.struct
_RECORD = ENVIRONMENT_RECORD_LAYOUT.struct
ENVIRONMENTAL_PROCESS_SIZE = 12 + _FIXED.size  # 32, with no records
RECORD_HEADER_SIZE = _RECORD.size  # 8
_COUNT_OFFSET = 28  # number of environment records, from the start of the PDU


def length_counts_header(protocol_version: int) -> bool:
    """Whether an environment record's length field counts its own 8-byte header (DIS 7) or only
    its data (DIS 5 and 6)."""
    return protocol_version >= 7


def record_length(data_size: int, protocol_version: int = DEFAULT_VERSION) -> int:
    """The length field (bits) of a record with ``data_size`` bytes of data in this version."""
    size = data_size + (RECORD_HEADER_SIZE if length_counts_header(protocol_version) else 0)
    return 8 * size


@dataclass(frozen=True, slots=True)
class EnvironmentRecord:
    """One environment record, kept raw: its type, its length field as sent (bits: the data only
    before DIS 7, the whole record in DIS 7; see :func:`record_length`), index and data."""

    record_type: int
    length: int
    data: bytes = b""
    index: int = 0
    padding: int = 0

    def __post_init__(self) -> None:
        _check.uint(self, "record_type", self.record_type, 32)
        _check.uint(self, "length", self.length, 16)
        _check.uint(self, "index", self.index, 8)
        _check.uint(self, "padding", self.padding, 8)
        if not isinstance(self.data, bytes | bytearray | memoryview):
            raise FieldError(f"EnvironmentRecord.data: expected bytes, got {self.data!r}")
        object.__setattr__(self, "data", bytes(self.data))
        bits = 8 * len(self.data)
        if self.length not in (bits, bits + 8 * RECORD_HEADER_SIZE):
            raise FieldError(
                f"EnvironmentRecord.length: {self.length} bits fits neither {len(self.data)} bytes "
                f"of data ({bits}) nor the whole record ({bits + 8 * RECORD_HEADER_SIZE})"
            )


@dataclass(frozen=True, slots=True)
class EnvironmentalProcess:
    """An environmental process's state: which process, its environment type, model type and
    status (bit 0: last PDU of the process, bit 1: active), its sequence number and records."""

    PDU_TYPE: ClassVar[int] = PduType.ENVIRONMENTAL_PROCESS
    NAME: ClassVar[str] = "environmental_process"

    environmental_process_id: EntityId
    environment_type: EntityType = (0, 0, 0, 0, 0, 0, 0)
    model_type: int = 0
    environment_status: int = 0
    sequence_number: int = 0
    records: tuple[EnvironmentRecord, ...] = ()

    def __post_init__(self) -> None:
        _check.uints(
            self, "environmental_process_id", self.environmental_process_id, ENTITY_ID_BITS
        )
        _check.uints(self, "environment_type", self.environment_type, ENTITY_TYPE_BITS)
        _check.uint(self, "model_type", self.model_type, 8)
        _check.uint(self, "environment_status", self.environment_status, 8)
        _check.uint(self, "sequence_number", self.sequence_number, 16)
        _check.tuple_of(self, "records", self.records, EnvironmentRecord, 0xFFFF)


_process = builder(EnvironmentalProcess)
_record = builder(EnvironmentRecord)


def _decode_records(
    buf: bytes, start: int, length: int, count: int, whole: bool
) -> tuple[EnvironmentRecord, ...]:
    records = []
    off = ENVIRONMENTAL_PROCESS_SIZE
    for i in range(count):
        if length - off < RECORD_HEADER_SIZE:
            raise Malformed(
                "count",
                f"Environmental Process: {count} records announced, the PDU ends after {i}",
                _COUNT_OFFSET,
            )
        rtype, bits, index, pad = _RECORD.unpack_from(buf, start + off)
        size = bits // 8 - (RECORD_HEADER_SIZE if whole else 0)
        if bits % 8 or size < 0 or off + RECORD_HEADER_SIZE + size > length:
            raise Malformed(
                "length",
                f"Environmental Process: record {i} length {bits} bits does not fit the PDU "
                f"({length - off} bytes left, a multiple of 8 bits"
                + (", header included" if whole else "")
                + " expected)",
                off + 4,
            )
        data = buf[start + off + RECORD_HEADER_SIZE : start + off + RECORD_HEADER_SIZE + size]
        records.append(_record(rtype, bits, data, index, pad))
        off += RECORD_HEADER_SIZE + size
    if off != length:
        raise Malformed(
            "count",
            f"Environmental Process: {count} records end at byte {off}, the length field says "
            f"{length}",
            _COUNT_OFFSET,
        )
    return tuple(records)


def decode_environmental_process(buf: bytes, start: int, length: int) -> EnvironmentalProcess:
    expect_at_least("Environmental Process", length, ENVIRONMENTAL_PROCESS_SIZE)
    v = _FIXED.unpack_from(buf, start + 12)
    whole = length_counts_header(buf[start])
    records = _decode_records(buf, start, length, v[12], whole)
    return _process(v[0:3], v[3:10], v[10], v[11], v[13], records)


def encode_environmental_process(p: EnvironmentalProcess) -> bytes:
    fixed = _FIXED.pack(
        *p.environmental_process_id, *p.environment_type, p.model_type, p.environment_status,
        len(p.records), p.sequence_number,
    )  # fmt: skip
    pack = _RECORD.pack
    return fixed + b"".join(
        pack(r.record_type, r.length, r.index, r.padding) + r.data for r in p.records
    )


# ---- JSON ---------------------------------------------------------------------------------


def _record_json(r: EnvironmentRecord) -> Json:
    out: Json = {
        "record_type": r.record_type,
        "length": r.length,
        "index": r.index,
        "data_hex": r.data.hex(),
    }
    if r.padding:
        out["padding"] = r.padding
    return out


def environmental_process_json(p: EnvironmentalProcess) -> Json:
    return {
        "environmental_process_id": list(p.environmental_process_id),
        "environment_type": list(p.environment_type),
        "model_type": p.model_type,
        "environment_status": p.environment_status,
        "sequence_number": p.sequence_number,
        "count": len(p.records),
        "records": [_record_json(r) for r in p.records],
    }


def _record_from_json(o: Json, where: str, version: int) -> EnvironmentRecord:
    if not isinstance(o, dict):
        raise JsonError(f"{where}: expected an object, got {o!r}")
    data = _json.hexbytes(o, "data_hex", where)
    return EnvironmentRecord(
        _json.integer(o, "record_type", where),
        _json.integer(o, "length", where, record_length(len(data), version)),
        data,
        _json.integer(o, "index", where, 0),
        _json.integer(o, "padding", where, 0),
    )


def environmental_process_from_json(o: Json, where: str) -> EnvironmentalProcess:
    """A missing record ``length`` is computed for the header's protocol version."""
    header = o.get("header", {})  # already checked by jsonio.header_from_json
    version = _json.integer(header, "protocol_version", f"{where}.header", DEFAULT_VERSION)
    items = _json.items(o, "records", where)
    _json.checked_count(o, len(items), where)
    records = tuple(
        _record_from_json(r, f"{where}.records[{i}]", version) for i, r in enumerate(items)
    )
    return EnvironmentalProcess(
        _json.integers(o, "environmental_process_id", where, 3),  # type: ignore[arg-type]
        _json.integers(o, "environment_type", where, 7, [0] * 7),  # type: ignore[arg-type]
        _json.integer(o, "model_type", where, 0),
        _json.integer(o, "environment_status", where, 0),
        _json.integer(o, "sequence_number", where, 0),
        records,
    )


CODECS = (
    Codec(41, 9, "environmental_process", EnvironmentalProcess, decode_environmental_process,
          encode_environmental_process, environmental_process_json,
          environmental_process_from_json),
)  # fmt: skip
