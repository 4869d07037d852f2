"""Splitting long lists into PDUs that fit a maximum datagram size (default 1472 bytes, one
Ethernet frame without IP fragmentation; DIS's own cap on a PDU is 8192).

Reply Object carries 80-byte records after a 16-byte head, Request/Reply ID 8-byte sequence
records after a 16-byte head. An empty list still gives one (empty) PDU: "I hold nothing" and
"nothing matched" are answers too.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import TypeVar

from dynfx.dis.bundle import DEFAULT_MAX_DATAGRAM
from dynfx.dis.destructible import (
    LIST_HEAD_SIZE,
    MAX_REPLY_RECORDS,
    MAX_SEQUENCE_ENTRIES,
    RECORD_SIZE,
    SEQUENCE_SIZE,
    CreateModify,
    ReplyId,
    ReplyObject,
    RequestId,
    SequenceRecord,
)
from dynfx.dis.errors import FieldError

S = TypeVar("S", RequestId, ReplyId)


def _per_pdu(max_bytes: int, item: int, cap: int, what: str) -> int:
    if type(max_bytes) is not int or max_bytes < LIST_HEAD_SIZE + item:
        raise FieldError(
            f"paging: max_bytes {max_bytes!r} cannot hold one {what} ({LIST_HEAD_SIZE + item} bytes)"
        )
    return min((max_bytes - LIST_HEAD_SIZE) // item, cap)


def records_per_pdu(max_bytes: int = DEFAULT_MAX_DATAGRAM) -> int:
    """Reply Object records that fit one PDU of at most max_bytes (18 for 1472)."""
    return _per_pdu(max_bytes, RECORD_SIZE, MAX_REPLY_RECORDS, "Reply Object record")


def entries_per_pdu(max_bytes: int = DEFAULT_MAX_DATAGRAM) -> int:
    """Sequence records that fit one Request/Reply ID PDU of at most max_bytes (182 for 1472)."""
    return _per_pdu(max_bytes, SEQUENCE_SIZE, MAX_SEQUENCE_ENTRIES, "sequence record")


def page_reply_object(
    records: Iterable[CreateModify], max_bytes: int = DEFAULT_MAX_DATAGRAM
) -> list[ReplyObject]:
    """Reply Objects, in order, each at most max_bytes long, together holding every record."""
    items = tuple(records)
    k = records_per_pdu(max_bytes)
    if not items:
        return [ReplyObject(())]
    return [ReplyObject(items[i : i + k]) for i in range(0, len(items), k)]


def page_sequence_records(
    entries: Iterable[SequenceRecord],
    max_bytes: int = DEFAULT_MAX_DATAGRAM,
    kind: type[S] = RequestId,  # type: ignore[assignment]
) -> list[S]:
    """Request ID (or, with ``kind=ReplyId``, Reply ID) PDUs each at most max_bytes long."""
    items = tuple(entries)
    k = entries_per_pdu(max_bytes)
    if not items:
        return [kind(())]
    return [kind(items[i : i + k]) for i in range(0, len(items), k)]
