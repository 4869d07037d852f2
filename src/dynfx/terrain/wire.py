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

from dynfx.dis import CreateModify, Deletion, SequenceRecord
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
