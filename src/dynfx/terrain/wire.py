"""Between the host matrix and the dynfx.dis PDU models (no codec here: dynfx.dis encodes).

Also the terrain manager's overlapping pages of replies, which is how hole repair stays inside the
thesis's PDU formats (docs/terrain.md, "Reconciliation"); how many records fit a page is
:func:`dynfx.dis.paging.records_per_pdu`'s to say:

- a Reply Object answering a Request Object whose only bounds are sequence numbers lists, oldest
  first, the newest current record *before* the requested range, every current record in it, and
  the oldest current record *after* it -- a chain of sequence numbers with nothing current between
  neighbours, so the requester learns which missing numbers were superseded;
- when no record precedes the range the chain starts with the host's head record instead, which
  is out of order and tells the requester that nothing current lies below the next record;
- pages overlap by one record, so a page that is lost leaves an unproven gap that the requester
  asks for again, and a page that arrives proves its own stretch.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dynfx.dis import CreateModify, Deletion, PduType, SequenceRecord
from dynfx.dis.batch import RecordArrays, encode_records
from dynfx.dis.destructible import COUNT_PAD, RECORD_SIZE
from dynfx.dis.seq import wire
from dynfx.terrain.matrix import HostKey, Record, tombstone

#: overlapping pages share one record with each neighbour, so a page must hold at least two
MIN_PAGE_RECORDS = 2

_set = object.__setattr__


def _seq(site: int, host: int, number: int) -> SequenceRecord:
    s = object.__new__(SequenceRecord)
    _set(s, "site", site)
    _set(s, "host", host)
    _set(s, "number", number)
    return s


def to_create_modify(rec: Record) -> CreateModify:
    """The Create/Modify of a matrix record. Matrix records hold only values that passed a
    model's validation or the engine's own rounding, so the model is built without re-checking
    (the hot path of the terrain manager: ~10 us a PDU saved)."""
    pdu = object.__new__(CreateModify)
    _set(pdu, "sequence", _seq(rec.owner[0], rec.owner[1], wire(rec.seq)))
    _set(pdu, "object_id", rec.object_id)
    _set(pdu, "object_type", rec.object_type)
    _set(pdu, "object_material", rec.object_material)
    _set(pdu, "location", rec.location)
    _set(pdu, "orientation", rec.orientation)
    _set(pdu, "height", rec.height)
    _set(pdu, "length", rec.length)
    _set(pdu, "width", rec.width)
    _set(pdu, "appearance", rec.appearance)
    return pdu


def to_deletion(rec: Record) -> Deletion:
    return Deletion(
        sequence=SequenceRecord(rec.owner[0], rec.owner[1], wire(rec.seq)),
        object_id=rec.object_id,
        location=rec.location,
    )


def from_create_modify(pdu: CreateModify, seq: int, time: int = 0) -> Record:
    """A record from a Create/Modify (or a Reply Object record) whose extended number is ``seq``."""
    return Record(
        owner=(pdu.sequence.site, pdu.sequence.host),
        seq=seq,
        object_id=pdu.object_id,
        object_type=pdu.object_type,
        object_material=pdu.object_material,
        location=tuple(pdu.location),  # type: ignore[arg-type]
        orientation=tuple(pdu.orientation),  # type: ignore[arg-type]
        height=tuple(pdu.height),  # type: ignore[arg-type]
        length=tuple(pdu.length),  # type: ignore[arg-type]
        width=tuple(pdu.width),  # type: ignore[arg-type]
        appearance=pdu.appearance,
        time=time,
    )


def from_deletion(pdu: Deletion, seq: int, time: int = 0) -> Record:
    return tombstone(
        (pdu.sequence.site, pdu.sequence.host),
        seq,
        pdu.object_id,
        (pdu.location[0], pdu.location[1], pdu.location[2]),
        time,
    )


def overlapping_pages(chain: Sequence[Record], per_page: int) -> list[list[Record]]:
    """``chain`` cut into pages of at most ``per_page`` records, neighbours sharing one record."""
    if per_page < MIN_PAGE_RECORDS:
        raise ValueError(
            f"overlapping pages need at least {MIN_PAGE_RECORDS} records a page, got {per_page}"
        )
    if not chain:
        return []
    pages: list[list[Record]] = []
    i = 0
    step = per_page - 1
    while True:
        pages.append(list(chain[i : i + per_page]))
        if i + per_page >= len(chain):
            return pages
        i += step


def heads_entries(heads: Sequence[tuple[HostKey, int]]) -> list[SequenceRecord]:
    return [SequenceRecord(k[0], k[1], wire(h)) for k, h in heads]


#: the record fields of the batch codec's arrays, integers and floats (in the wire's order)
INT_FIELDS = ("site", "host", "number", "object_id", "object_type", "object_material", "appearance")
FLOAT_FIELDS = (("location", 3), ("orientation", 3), ("height", 2), ("length", 2), ("width", 2))


def record_arrays(records: Sequence[Record]) -> RecordArrays:
    """Matrix records as the batch codec's arrays (their Create/Modify fields, 16-bit numbers)."""
    ints = np.array(
        [(r.owner[0], r.owner[1], wire(r.seq), r.object_id, r.object_type, r.object_material,
          r.appearance) for r in records],
        dtype=np.int64,
    ).reshape(-1, len(INT_FIELDS))  # fmt: skip
    floats = np.array(
        [(*r.location, *r.orientation, *r.height, *r.length, *r.width) for r in records],
        dtype=np.float64,
    ).reshape(-1, 12)
    out = RecordArrays.empty(len(records))
    for k, name in enumerate(INT_FIELDS):
        out.records[name] = ints[:, k]
    at = 0
    for name, width in FLOAT_FIELDS:
        out.records[name] = floats[:, at : at + width]
        at += width
    return out


def record_rows(arrays: RecordArrays) -> tuple[list[list[int]], list[list[float]]]:
    """The records of arrays as Python rows: per record, its :data:`INT_FIELDS` and its twelve
    floats (location, orientation, height, length, width), in two contiguous copies."""
    r = arrays.records
    ints = np.column_stack([r[name] for name in INT_FIELDS]).astype(np.int64)
    floats = np.column_stack([r[name] for name, _ in FLOAT_FIELDS]).astype(np.float64)
    return ints.tolist(), floats.tolist()


@dataclass(frozen=True, slots=True)
class Body:
    """A PDU encoded but for its header (which says when it is sent)."""

    pdu_type: int
    data: bytes


def reply_object_bodies(pages: Sequence[Sequence[Record]]) -> list[Body]:
    """The Reply Object PDUs of :func:`overlapping_pages`' pages, their records encoded in one
    step (a record shared by two pages is encoded once)."""
    if not pages:
        return []
    chain = list(pages[0]) + [r for page in pages[1:] for r in page[1:]]
    blob = encode_records(record_arrays(chain))
    out, start = [], 0
    for page in pages:
        end = start + len(page)
        out.append(
            Body(
                PduType.REPLY_OBJECT,
                COUNT_PAD.pack(0, len(page)) + blob[start * RECORD_SIZE : end * RECORD_SIZE],
            )
        )
        start = end - 1  # neighbours share one record
    return out
