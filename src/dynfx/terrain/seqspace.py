"""Sequence-number arithmetic for the host matrix.

On the wire a sequence number regarding a host is 16 bits and wraps (65535 -> 0). Inside an engine
every sequence number is *extended*: an unbounded integer that goes up by one with every change
regarding that host, so ordering, ranges and holes are plain integer arithmetic. A received 16-bit
number is unwrapped against the host's newest extended number with serial arithmetic (RFC 1982)
made asymmetric: up to ``AHEAD - 1`` (4095) ahead is newer, anything else lies behind by its
distance back. That is exact as long as every current record lies within ``WINDOW`` (61439)
changes of the head -- the terrain manager's window policy -- and a receiver that falls more than
4095 changes behind finds out from the next Reply ID and starts that host afresh.
"""

from __future__ import annotations

from bisect import bisect_left, bisect_right

MODULUS = 1 << 16
AHEAD = 4096  # how far ahead of the head a received number may be and still count as newer
WINDOW = MODULUS - AHEAD - 1  # the most changes a host's current records may span (61439)
MAX_CURRENT = 32767  # current records per owning host at the terrain manager (half the window)


def wire(ext: int) -> int:
    """The 16-bit wire number of an extended sequence number."""
    return ext % MODULUS


def unwrap(number: int, head: int) -> int:
    """The extended sequence number nearest ``head`` whose wire value is ``number``.

    Numbers up to 4095 ahead of ``head`` are newer; everything else lies behind ``head``.
    """
    ahead = (number - head) % MODULUS
    if 0 < ahead < AHEAD:
        return head + ahead
    return head - ((head - number) % MODULUS)


def back_from(number_max: int, number_min: int, ext_max: int) -> int:
    """The extended start of the serial interval ``[number_min, number_max]`` ending at ``ext_max``."""
    return ext_max - ((number_max - number_min) % MODULUS)


class IntervalSet:
    """A set of integers kept as sorted, disjoint, non-adjacent closed intervals."""

    __slots__ = ("_lo", "_hi")

    def __init__(self) -> None:
        self._lo: list[int] = []
        self._hi: list[int] = []

    def __len__(self) -> int:
        return len(self._lo)

    def intervals(self) -> list[tuple[int, int]]:
        return list(zip(self._lo, self._hi, strict=True))

    def add(self, lo: int, hi: int) -> None:
        """Add ``[lo, hi]`` (merging with neighbours it touches)."""
        if hi < lo:
            return
        # first interval whose hi >= lo - 1, last interval whose lo <= hi + 1
        i = bisect_left(self._hi, lo - 1)
        j = bisect_right(self._lo, hi + 1)
        if i < j:
            lo = min(lo, self._lo[i])
            hi = max(hi, self._hi[j - 1])
        self._lo[i:j] = [lo]
        self._hi[i:j] = [hi]

    def __contains__(self, x: object) -> bool:
        if not isinstance(x, int):
            return False
        i = bisect_right(self._lo, x) - 1
        return i >= 0 and self._hi[i] >= x

    def gaps(self, lo: int, hi: int) -> list[tuple[int, int]]:
        """The intervals of ``[lo, hi]`` that are not in the set, in order."""
        out: list[tuple[int, int]] = []
        cur = lo
        i = max(bisect_right(self._lo, lo) - 1, 0)
        while cur <= hi and i < len(self._lo):
            a, b = self._lo[i], self._hi[i]
            if b < cur:
                i += 1
                continue
            if a > hi:
                break
            if a > cur:
                out.append((cur, a - 1))
            cur = b + 1
            i += 1
        if cur <= hi:
            out.append((cur, hi))
        return out

    def clear(self) -> None:
        self._lo.clear()
        self._hi.clear()

    def trim_below(self, lo: int) -> None:
        """Forget everything below ``lo`` (keeps the set small as the window slides)."""
        i = bisect_left(self._hi, lo)
        del self._lo[:i]
        del self._hi[:i]
        if self._lo and self._lo[0] < lo:
            self._lo[0] = lo
