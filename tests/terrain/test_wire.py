"""Between the matrix and the PDUs: overlapping Reply Object pages sized by dynfx.dis.paging."""

from __future__ import annotations

import pytest

from dynfx.dis import Header, RequestObject, SequenceRecord, decode_datagram, encode_pdu
from dynfx.dis.paging import records_per_pdu
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.matrix import Record
from dynfx.terrain.wire import MIN_PAGE_RECORDS, overlapping_pages

TM = (1, 1)


def wall() -> float:
    return 0.0


def _chain(n: int) -> list[Record]:
    return [Record((1, 10), i, i) for i in range(1, n + 1)]


@pytest.mark.parametrize("n", [1, 2, 3, 18, 19, 35, 36, 100])
@pytest.mark.parametrize("per", [2, 3, 18])
def test_pages_overlap_by_one_record_and_cover_the_chain(n: int, per: int) -> None:
    chain = _chain(n)
    pages = overlapping_pages(chain, per)
    assert all(1 <= len(p) <= per for p in pages)
    assert all(a[-1] == b[0] for a, b in zip(pages, pages[1:], strict=False))
    assert [r for p in pages for r in p[1:]] == chain[1:] and pages[0][0] == chain[0]
    assert overlapping_pages([], per) == []


def test_a_page_of_one_record_cannot_overlap() -> None:
    assert MIN_PAGE_RECORDS == 2
    with pytest.raises(ValueError, match="at least 2 records"):
        overlapping_pages(_chain(3), 1)


def test_the_cli_range_of_datagram_sizes_always_pages_two_records_or_more() -> None:
    # --max-datagram is limited to 200..8192: dis's paging never raises there, and gives >= 2
    assert records_per_pdu(200) == 2 and records_per_pdu(8192) == 102
    assert records_per_pdu(175) == 1 and records_per_pdu(176) == 2
    with pytest.raises(ValueError, match="at least 176 bytes"):
        TerrainManager(ManagerConfig(*TM, max_datagram=175), wall=wall)
    TerrainManager(ManagerConfig(*TM, max_datagram=176), wall=wall)


@pytest.mark.parametrize("max_datagram", [176, 200, 1472, 8192])
def test_reply_object_pages_fit_the_datagram_and_hold_what_dis_paging_allows(
    max_datagram: int,
) -> None:
    tm = TerrainManager(ManagerConfig(*TM, max_datagram=max_datagram), wall=wall)
    for i in range(300):
        tm.create_modify((1, 10), location=(float(i), 0.0, 0.0))
    tm.datagrams_to_send(0.0)
    ro = RequestObject(SequenceRecord(1, 10, 1), SequenceRecord(1, 10, 300))
    tm.receive_datagram(encode_pdu(ro, Header()), ("127.0.0.10", 3000), 0.0)
    out = []
    t = 0.0
    while tm.pending_replies:
        out += tm.datagrams_to_send(t)
        t = tm.next_timer() or t
    assert all(len(d) <= max_datagram for d, _ in out)
    pages = [it.pdu.records for d, _ in out for it in decode_datagram(d)]  # type: ignore[union-attr]
    per = records_per_pdu(max_datagram)
    assert max(len(p) for p in pages) == min(per, 301)  # the chain: the head record, then 1..300
    numbers = [r.sequence.number for p in pages for r in p[1:]]
    assert pages[0][0].sequence.number == 300 and numbers == list(range(1, 301))
