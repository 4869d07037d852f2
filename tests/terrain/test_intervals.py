"""The interval sets that track what a player has resolved, and so its holes."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from dynfx.terrain.intervals import IntervalSet


@given(st.lists(st.tuples(st.integers(-50, 50), st.integers(0, 10)), max_size=30))
def test_interval_set_matches_a_python_set(spans: list[tuple[int, int]]) -> None:
    s = IntervalSet()
    ref: set[int] = set()
    for lo, n in spans:
        s.add(lo, lo + n)
        ref.update(range(lo, lo + n + 1))
    for x in range(-60, 70):
        assert (x in s) == (x in ref)
    gaps = s.gaps(-60, 70)
    missing = {x for a, b in gaps for x in range(a, b + 1)}
    assert missing == set(range(-60, 71)) - ref
    ivs = s.intervals()
    assert all(b + 1 < c for (_, b), (c, _) in zip(ivs, ivs[1:], strict=False))  # disjoint, apart


@given(
    st.lists(st.tuples(st.integers(-50, 50), st.integers(0, 10)), max_size=30), st.integers(-60, 60)
)
def test_trim_below_forgets_only_what_lies_below(spans: list[tuple[int, int]], cut: int) -> None:
    s = IntervalSet()
    for lo, n in spans:
        s.add(lo, lo + n)
    before = {x for x in range(-60, 70) if x in s}
    s.trim_below(cut)
    assert {x for x in range(-60, 70) if x in s} == {x for x in before if x >= cut}


def test_adjacent_intervals_merge_and_clear_empties() -> None:
    s = IntervalSet()
    s.add(1, 3)
    s.add(5, 6)
    assert s.intervals() == [(1, 3), (5, 6)] and s.gaps(0, 7) == [(0, 0), (4, 4), (7, 7)]
    s.add(4, 4)
    assert s.intervals() == [(1, 6)] and len(s) == 1
    s.add(9, 8)  # an empty interval adds nothing
    assert s.intervals() == [(1, 6)]
    s.clear()
    assert len(s) == 0 and 3 not in s and s.gaps(1, 2) == [(1, 2)]
