"""The terrain manager's reply queue: bounded requesters and jobs, pages paced by token buckets."""

from __future__ import annotations

import pytest

from dynfx.terrain.replies import ReplyQueue


def queue(**kw: float) -> ReplyQueue:
    args: dict[str, float] = dict(
        rate=1000.0, burst=100.0, total_rate=1e9, max_requesters=2,
        max_jobs_per_requester=2, max_jobs=3,
    )  # fmt: skip
    args.update(kw)
    return ReplyQueue(**args)  # type: ignore[arg-type]


def A(i: int) -> tuple[str, int]:
    return (f"127.0.0.{i}", 3000)


def run(q: ReplyQueue, now: float) -> list[tuple[bytes, str, tuple[str, int]]]:
    sent: list[tuple[bytes, str, tuple[str, int]]] = []
    q.release(now, lambda page: page, lambda d, n, a: sent.append((d, n, a)))
    return sent


def test_jobs_are_bounded_per_requester_and_in_all() -> None:
    q = queue()
    assert q.admit(A(1), 0.0) is None and q.admit(A(1), 0.0) is None
    assert q.admit(A(1), 0.0) == "request_queue_full"  # two per requester
    assert q.admit(A(2), 0.0) is None
    for a in (A(1), A(2)):
        q.add(a, [b"x"], "reply_id")
    q.add(A(1), [b"y"], "reply_id")
    assert q.jobs == 3 and q.requesters == 2
    assert q.admit(A(2), 0.0) == "request_queue_full"  # three in all


def test_a_busy_requester_table_refuses_and_an_idle_requester_makes_room() -> None:
    q = queue(max_jobs=10)
    for i in (1, 2):
        assert q.admit(A(i), 0.0) is None
        q.add(A(i), [b"x" * 10], "reply_object")
    assert q.admit(A(3), 0.0) == "requester_table_full"
    assert len(run(q, 0.0)) == 2  # both jobs done: their requesters are idle
    assert q.admit(A(3), 0.0) is None and q.requesters == 2


def test_pages_go_in_order_as_the_bucket_allows_and_say_when_to_come_back() -> None:
    q = queue()
    assert q.admit(A(1), 0.0) is None
    q.add(A(1), [b"a" * 60, b"b" * 60, b"c" * 60], "reply_object")
    first = run(q, 0.0)
    assert [d[:1] for d, _, _ in first] == [b"a"] and first[0][1:] == ("reply_object", A(1))
    assert q.pending_pages == 2
    assert q.blocked_until == pytest.approx(0.02)  # 20 bytes short at 1000 bytes/s
    assert run(q, 0.01) == [] and q.blocked_until == pytest.approx(0.02)
    assert [d[:1] for d, _, _ in run(q, 0.02)] == [b"b"]
    assert [d[:1] for d, _, _ in run(q, 0.1)] == [b"c"]
    assert q.pending_pages == 0 and q.jobs == 0 and q.blocked_until is None


def test_the_shared_bucket_paces_all_requesters_together() -> None:
    q = queue(rate=1e9, burst=100.0, total_rate=1000.0)  # shared: four bursts (400 bytes)
    for i in (1, 2):
        assert q.admit(A(i), 0.0) is None
        q.add(A(i), [b"p" * 100] * 3, "reply_object")
    assert len(run(q, 0.0)) == 4 and q.pending_pages == 2
    assert q.blocked_until == pytest.approx(0.1)
