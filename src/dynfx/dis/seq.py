"""Sequence numbers regarding a host: 16 bits on the wire, wrapping 65535 -> 0.

Inside an engine every sequence number is *extended*: an unbounded integer that goes up by one with
every change regarding that host, so ordering, ranges and holes are plain integer arithmetic. A
received 16-bit number is unwrapped against the host's newest extended number with serial
arithmetic (RFC 1982, SERIAL_BITS = 16) made asymmetric: up to ``AHEAD - 1`` (4095) ahead is
newer, anything else lies behind by its distance back. That is exact as long as every current
record lies within ``WINDOW`` (61439) changes of the head -- the terrain manager's window policy --
and a receiver that falls more than 4095 changes behind finds out from the next Reply ID and starts
that host afresh.
"""

from __future__ import annotations

SERIAL_BITS = 16
MODULUS = 1 << SERIAL_BITS
AHEAD = 4096  # how far ahead of the head a received number may be and still count as newer
WINDOW = MODULUS - AHEAD - 1  # the most changes a host's current records may span (61439)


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
