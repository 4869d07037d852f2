"""DIS timestamps: bits 31..1 count time past the top of the hour in units of 3600 s / 2^31
(about 1.676 us); bit 0 is 1 for absolute time (synchronised clocks), 0 for relative time."""

from __future__ import annotations

import math

from dynfx.dis.errors import FieldError

UNITS_PER_HOUR = 1 << 31
SECONDS_PER_UNIT = 3600.0 / UNITS_PER_HOUR


def to_dis(seconds_past_hour: float, absolute: bool = False) -> int:
    """The 32-bit timestamp for a time past the hour, 0 <= seconds < 3600."""
    s = float(seconds_past_hour)
    if not (math.isfinite(s) and 0.0 <= s < 3600.0):
        raise FieldError(
            f"DIS timestamp: {seconds_past_hour!r} s is not within an hour (0 <= s < 3600)"
        )
    units = min(round(s / SECONDS_PER_UNIT), UNITS_PER_HOUR - 1)
    return (units << 1) | (1 if absolute else 0)


def from_dis(timestamp: int) -> tuple[float, bool]:
    """(seconds past the hour, absolute?) of a 32-bit timestamp."""
    if type(timestamp) is not int or not 0 <= timestamp < 1 << 32:
        raise FieldError(f"DIS timestamp: {timestamp!r} is not a 32-bit unsigned integer")
    return (timestamp >> 1) * SECONDS_PER_UNIT, bool(timestamp & 1)


def from_clock(seconds: float, absolute: bool = False) -> int:
    """The timestamp of a clock reading in seconds (e.g. ``time.time()``): its time past the hour."""
    return to_dis(math.fmod(seconds, 3600.0) % 3600.0, absolute)


def elapsed(earlier: int, later: int) -> float:
    """Seconds from one timestamp to a later one, across the top of the hour (0 <= result < 3600)."""
    a, _ = from_dis(earlier)
    b, _ = from_dis(later)
    return (b - a) % 3600.0
