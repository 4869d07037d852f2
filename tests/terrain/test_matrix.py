"""Host matrix rules (thesis V.B.1 a-n)."""

from __future__ import annotations

import random

from hypothesis import given, settings
from hypothesis import strategies as st

from dynfx.terrain.matrix import Applied, Bounds, HostMatrix, Record, tombstone

A = (1, 2)
B = (1, 3)


def cm(
    owner: tuple[int, int], seq: int, oid: int, x: float = 0.0, app: int = 1, t: int = 0
) -> Record:
    return Record(owner, seq, oid, 1, 1, (x, 10.0, 0.0), appearance=app, time=t)


def test_thesis_out_of_order_example_deletion_5_before_create_modify_4_stays_deleted() -> None:
    m = HostMatrix()
    assert m.apply(tombstone(A, 5, 7, (1.0, 2.0, 0.0))) is Applied.NEW  # even for an unknown object
    assert m.apply(cm(A, 4, 7)) is Applied.STALE
    rec = m.get(A, 7)
    assert rec is not None and rec.deleted and rec.seq == 5
    assert list(m.visible()) == []


def test_modification_overwrites_only_when_newer_and_becomes_newest() -> None:
    m = HostMatrix()
    m.apply(cm(A, 1, 1, x=1))
    m.apply(cm(A, 2, 2, x=2))
    assert m.apply(cm(A, 3, 1, x=3)) is Applied.NEWER
    assert [r.object_id for r in m.hosts[A].newest_first()] == [1, 2]
    assert m.apply(cm(A, 1, 1, x=9)) is Applied.DUPLICATE or m.get(A, 1).location[0] == 3  # type: ignore[union-attr]
    assert m.get(A, 1).location[0] == 3  # type: ignore[union-attr]
    assert m.apply(cm(A, 3, 1, x=3)) is Applied.DUPLICATE
    assert m.hosts[A].head == 3


def test_records_newest_first_hosts_in_id_order_like_print_matrix() -> None:
    m = HostMatrix([B, A])
    for seq, oid in [(1, 2), (2, 3), (3, 5), (4, 30)]:
        m.apply(cm(A, seq, oid))
    for seq, oid in [(1, 10), (2, 25)]:
        m.apply(cm(B, seq, oid))
    dump = m.to_json()
    assert [(h["site"], h["host"]) for h in dump["hosts"]] == [A, B]
    # thesis Figure 16: host 1 lists 30, 5, 3, 2 ... newest first
    assert [r["object_id"] for r in dump["hosts"][0]["records"]] == [30, 5, 3, 2]
    assert [r["object_id"] for r in dump["hosts"][1]["records"]] == [25, 10]


def test_select_ands_sequence_time_and_location_bounds() -> None:
    m = HostMatrix()
    for i in range(1, 11):
        m.apply(cm(A, i, i, x=100.0 * i, t=1000 * i))
    by_seq = m.select(A, Bounds(3, 6))
    assert [r.seq for r in by_seq] == [3, 4, 5, 6]
    by_time = m.select(A, Bounds(1, 10, min_time=4000, max_time=8000))
    assert [r.seq for r in by_time] == [4, 5, 6, 7, 8]
    by_all = m.select(A, Bounds(5, 10, 0, 9000, (-1e9, -1e9, -1e9), (650.0, 1e9, 1e9)))
    assert [r.seq for r in by_all] == [5, 6]
    assert m.select(B, Bounds(0, 100)) == []


def test_host_table_and_record_limits_refuse_and_keep_memory_bounded() -> None:
    m = HostMatrix(max_hosts=10, max_records=5)
    for h in range(100):
        m.apply(cm((9, h), 1, 1))
    assert len(m.hosts) == 10
    for i in range(1, 20):
        m.apply(cm(A if (1, 2) in m.hosts else (9, 0), i, i))
    assert max(len(h) for h in m.hosts.values()) == 5


def test_digest_ignores_local_time_and_empty_place_holders() -> None:
    a, b = HostMatrix([A, B]), HostMatrix()
    a.apply(cm(A, 1, 1, t=5))
    b.apply(cm(A, 1, 1, t=999))
    assert a.digest() == b.digest()
    b.apply(cm(A, 2, 2))
    assert a.digest() != b.digest()


def _history(rng: random.Random, n: int) -> list[Record]:
    """What a terrain manager might send: creates, modifications and deletions, in order."""
    out: list[Record] = []
    heads: dict[tuple[int, int], int] = {}
    live: dict[tuple[int, int], list[int]] = {}
    for _ in range(n):
        owner = rng.choice([A, B, (2, 1)])
        seq = heads[owner] = heads.get(owner, 0) + 1
        ids = live.setdefault(owner, [])
        roll = rng.random()
        if ids and roll < 0.25:
            out.append(tombstone(owner, seq, rng.choice(ids), (1.0, 1.0, 0.0)))
        elif ids and roll < 0.6:
            out.append(cm(owner, seq, rng.choice(ids), x=rng.random(), app=rng.choice([1, 2, 6])))
        else:
            ids.append(len(ids) + 1)
            out.append(cm(owner, seq, ids[-1], x=rng.random()))
    return out


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 60), data=st.data())
def test_any_permutation_and_duplication_gives_the_same_matrix(
    seed: int, n: int, data: st.DataObject
) -> None:
    history = _history(random.Random(seed), n)
    ref = HostMatrix()
    for r in history:
        ref.apply(r)
    shuffled = data.draw(st.permutations(history))
    dups = data.draw(st.lists(st.sampled_from(history), max_size=n))
    other = HostMatrix()
    for r in list(shuffled) + dups:
        other.apply(r)
    assert other.digest() == ref.digest()
    assert other.to_json() == ref.to_json()
