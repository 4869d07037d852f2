"""Serial-number arithmetic across 65535 -> 0 and the interval sets that track holes."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from dynfx.terrain.seqspace import IntervalSet, back_from, unwrap, wire


def test_unwrap_across_65535_to_0() -> None:
    assert unwrap(0, 65535) == 65536
    assert unwrap(3, 65534) == 65539
    assert unwrap(65535, 65536) == 65535  # a reordered older one
    assert unwrap(65530, 65540) == 65530
    assert wire(65536) == 0 and wire(65537) == 1


def test_unwrap_keeps_the_whole_window_behind_the_head() -> None:
    head = 70000
    for back in (0, 1, 32767, 32768, 50000, 61439):
        assert unwrap(wire(head - back), head) == head - back
    assert unwrap(wire(head + 100), head) == head + 100
    assert unwrap(wire(head + 4095), head) == head + 4095
    assert unwrap(wire(head + 4096), head) == head + 4096 - 65536  # too far ahead: behind


def test_back_from_is_the_serial_interval_start() -> None:
    assert back_from(2, 65530, 65538) == 65530
    assert back_from(10, 1, 10) == 1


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
