"""Puff distributions (thesis IV.B.6): where each puff of a cloud goes.

Axes: X runs left to right (columns), Y runs away from the viewer (depth), Z is up (rows).
All positions are in units of the puff *spacing*: neighbouring puffs sit one spacing apart, which is
less than a puff's diameter so that they overlap partly and leave no holes (see
:func:`puff_spacing`). Every function returns centres in build order, the order of the thesis's
Figure 4, as an (n, 3) float64 array; :class:`dynfx.clouds.cloudfile.CloudDesign` scales and centres
them.

Rounding of the normal distribution's columns: each column's quota is ``n * f_i / 0.9974`` (the six
fractions rescaled to sum to one); every column gets the whole part of its quota and the puffs still
left go, one each, to the columns with the largest remainders (ties: the column nearer the middle,
then the left one). The column counts therefore always add up to ``n``, differ from the quotas by
less than one puff, and stay symmetric whenever ``n`` allows it (100 puffs -> 2, 14, 34, 34, 14, 2).
"""

from __future__ import annotations

import math
from enum import StrEnum

import numpy as np
import numpy.typing as npt

F64 = npt.NDArray[np.float64]

# Area of the standard normal curve between consecutive whole numbers from -3 to 3 (Figure 6).
NORMAL_FRACTIONS: tuple[float, ...] = (0.0215, 0.1359, 0.3413, 0.3413, 0.1359, 0.0215)
DEPTHS: tuple[int, ...] = (1, 3, 5, 10)
# The thesis's limits on depth requests: a depth needs at least this many puffs.
DEPTH_MINIMUM_PUFFS: dict[int, int] = {1: 1, 3: 20, 5: 50, 10: 100}
ROWS_RANGE = (1, 10)
# Neighbouring puff centres are this fraction of a puff's diameter apart (partial overlap).
OVERLAP_SPACING = 0.6


class Distribution(StrEnum):
    ROW = "row"  # the modeler's horizontal row, before a distribution is chosen
    UNIFORM = "uniform"
    NORMAL = "normal"
    SYMMETRICAL_NORMAL = "symmetrical_normal"
    # natural clouds built from the distributions above (dynfx.clouds.natural), seeded
    CUMULUS_HUMILIS = "cumulus_humilis"
    CUMULUS_CONGESTUS = "cumulus_congestus"
    STRATOCUMULUS = "stratocumulus"
    FAIR_WEATHER = "fair_weather"


#: the thesis's distributions (a lattice, one puff size); the others are natural clouds
THESIS_DISTRIBUTIONS = frozenset(
    {Distribution.ROW, Distribution.UNIFORM, Distribution.NORMAL, Distribution.SYMMETRICAL_NORMAL}
)


class DepthRefused(ValueError):
    """A depth request the thesis's limits refuse; the message says why (shown on screen)."""


def puff_spacing(puff_size: float) -> float:
    """Distance between neighbouring puff centres for puffs of radius ``puff_size``."""
    return 2.0 * puff_size * OVERLAP_SPACING


def check_depth(depth: int, puff_count: int) -> None:
    """Raise :class:`DepthRefused` unless ``depth`` is offered and ``puff_count`` allows it."""
    if depth not in DEPTH_MINIMUM_PUFFS:
        raise DepthRefused(f"depth {depth} is not offered (choose 1, 3, 5 or 10)")
    need = DEPTH_MINIMUM_PUFFS[depth]
    if puff_count < need:
        raise DepthRefused(
            f"depth {depth} needs at least {need} puffs (the cloud has {puff_count})"
        )


def _depth_offsets(k: int, depth: int) -> F64:
    """Y positions of ``k`` puffs of one row of a cloud ``depth`` deep; a partial row is centred."""
    m = min(k, depth)
    out: F64 = np.arange(m, dtype=np.float64) - (m - 1) / 2.0
    return out


def row(n: int) -> F64:
    """``n`` puffs in a horizontal row along X."""
    out = np.zeros((n, 3))
    out[:, 0] = np.arange(n)
    return out


def uniform(n: int, rows: int, depth: int) -> F64:
    """Figure 4's order: leftmost column first, bottom row up, ``depth`` puffs per row, next column."""
    lo, hi = ROWS_RANGE
    if not lo <= rows <= hi:
        raise ValueError(f"rows must be {lo}..{hi}, got {rows}")
    check_depth(depth, n)
    per_column = rows * depth
    out = np.zeros((n, 3))
    for i in range(n):
        col, rest = divmod(i, per_column)
        r, d = divmod(rest, depth)
        left_in_row = min(depth, n - (col * per_column + r * depth))
        out[i] = (col, _depth_offsets(left_in_row, depth)[d], r)
    return out


def normal_column_counts(n: int) -> list[int]:
    """Puffs per column of the normal distribution (largest remainder, see the module notes)."""
    total = sum(NORMAL_FRACTIONS)
    quotas = [n * f / total for f in NORMAL_FRACTIONS]
    counts = [math.floor(q) for q in quotas]
    left = n - sum(counts)
    middle = (len(quotas) - 1) / 2.0
    order = sorted(range(len(quotas)), key=lambda i: (-(quotas[i] - counts[i]), abs(i - middle), i))
    for i in order[:left]:
        counts[i] += 1
    return counts


def _columns(n: int, depth: int, symmetrical: bool) -> F64:
    check_depth(depth, n)
    out = np.zeros((n, 3))
    i = 0
    for col, count in enumerate(normal_column_counts(n)):
        rows_needed = math.ceil(count / depth)
        placed = 0
        for r in range(rows_needed):
            k = min(depth, count - placed)
            if symmetrical:  # rows alternate above and below the X axis, starting above
                level = r // 2 + 0.5
                z = level if r % 2 == 0 else -level
            else:
                z = float(r)
            for y in _depth_offsets(k, depth)[:k]:
                out[i] = (col, y, z)
                i += 1
            placed += k
    return out


def normal(n: int, depth: int) -> F64:
    """Six single-puff-wide columns holding the normal curve's fractions, each built bottom up."""
    return _columns(n, depth, symmetrical=False)


def symmetrical_normal(n: int, depth: int) -> F64:
    """As :func:`normal`, but each column's rows alternate above and below the X axis."""
    return _columns(n, depth, symmetrical=True)


def arrange(distribution: Distribution, n: int, rows: int = 1, depth: int = 1) -> F64:
    """Grid positions (n, 3) of ``distribution``, in build order."""
    if n < 1:
        raise ValueError(f"a cloud needs at least 1 puff, got {n}")
    if distribution is Distribution.ROW:
        return row(n)
    if distribution is Distribution.UNIFORM:
        return uniform(n, rows, depth)
    if distribution is Distribution.NORMAL:
        return normal(n, depth)
    if distribution is Distribution.SYMMETRICAL_NORMAL:
        return symmetrical_normal(n, depth)
    raise ValueError(
        f"{distribution.value} is a natural cloud, not a lattice (dynfx.clouds.natural)"
    )
