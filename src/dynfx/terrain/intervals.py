"""Sets of extended sequence numbers kept as intervals: what a player has resolved, and its holes."""

from __future__ import annotations

from bisect import bisect_left, bisect_right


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
