"""16-bit sequence numbers that wrap: serial-number arithmetic (RFC 1982, SERIAL_BITS = 16).

``seq_lt(a, b)`` is true when b is ahead of a by 1..32767 steps. Two numbers exactly 32768 apart
are not comparable (RFC 1982 leaves that undefined): neither is less than the other.
"""

from __future__ import annotations

SERIAL_BITS = 16
MODULUS = 1 << SERIAL_BITS
HALF = 1 << (SERIAL_BITS - 1)


def _check(v: int) -> int:
    if type(v) is not int or not 0 <= v < MODULUS:
        from dynfx.dis.errors import FieldError

        raise FieldError(f"sequence number {v!r} is not a 16-bit unsigned integer")
    return v


def seq_diff(a: int, b: int) -> int:
    """Signed steps from a to b, in -32768..32767 (b = a + seq_diff(a, b) mod 2^16)."""
    d = (_check(b) - _check(a)) % MODULUS
    return d - MODULUS if d >= HALF else d


def seq_lt(a: int, b: int) -> bool:
    """a comes before b."""
    return 0 < (_check(b) - _check(a)) % MODULUS < HALF


def seq_gt(a: int, b: int) -> bool:
    """a comes after b."""
    return seq_lt(b, a)


def seq_le(a: int, b: int) -> bool:
    return a == b or seq_lt(a, b)


def seq_newer(a: int, b: int) -> bool:
    """a is newer than b (same as ``seq_gt``)."""
    return seq_lt(b, a)


def seq_next(a: int, n: int = 1) -> int:
    """The number n steps after a."""
    return (_check(a) + n) % MODULUS


def seq_range(first: int, last: int) -> range | list[int]:
    """first .. last inclusive, walking forwards across the wrap (empty when last is before first)."""
    d = seq_diff(first, last)
    if d < 0:
        return []
    if first + d < MODULUS:
        return range(first, first + d + 1)
    return [(first + i) % MODULUS for i in range(d + 1)]
