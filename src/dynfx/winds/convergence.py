"""Vertical motion from horizontal convergence (mass continuity).

Where horizontal winds converge, air must go up; where they diverge, it sinks. For an
incompressible column with the ground as a lid (``w = 0`` at ``z = 0``), continuity
``du/dx + dv/dy + dw/dz = 0`` integrates to

    w(z) = -D * min(z, depth)

where ``D = du/dx + dv/dy`` is the horizontal divergence, taken as constant over a convergent
layer ``depth`` metres deep, above which the flow is non-divergent and ``w`` no longer grows.
``D`` is measured over a square footprint ``length`` metres wide centred on the point (central
differences), so a field with jumps, such as the thesis's cells, gives a finite, smooth-enough
divergence within ``length / 2`` of each boundary and none elsewhere. This is what makes clouds at
the thesis's opposing-wind boundaries (cells 2|3 and 6|7) rise, and it works unchanged on
gridded weather data that carries no vertical wind.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from dynfx.winds.field import FloatArray

HorizontalWind = Callable[[FloatArray, float], FloatArray]
"""``(xyz (n, 3), t) -> (n, 2)`` horizontal wind (u, v) in m/s."""


@dataclass(frozen=True, slots=True)
class Convergence:
    """Parameters of the vertical motion.

    length : float
        Width in metres of the footprint over which the divergence is measured.
    depth : float
        Depth in metres of the convergent layer above the ground.
    """

    length: float = 1000.0
    depth: float = 500.0

    def __post_init__(self) -> None:
        if self.length <= 0.0 or self.depth <= 0.0:
            raise ValueError(f"convergence length and depth must be positive: {self}")


def divergence(horizontal: HorizontalWind, xyz: FloatArray, t: float, length: float) -> FloatArray:
    """``(n,)`` horizontal divergence ``du/dx + dv/dy`` (1/s) by central differences over ``length``."""
    n = xyz.shape[0]
    h = 0.5 * length
    probes = np.empty((4 * n, 3), dtype=np.float64)
    probes[:] = np.tile(xyz, (4, 1))
    probes[0:n, 0] += h
    probes[n : 2 * n, 0] -= h
    probes[2 * n : 3 * n, 1] += h
    probes[3 * n :, 1] -= h
    uv = horizontal(probes, t)
    du = uv[0:n, 0] - uv[n : 2 * n, 0]
    dv = uv[2 * n : 3 * n, 1] - uv[3 * n :, 1]
    out: FloatArray = (du + dv) / length
    return out


def vertical_motion(
    horizontal: HorizontalWind, xyz: FloatArray, t: float, params: Convergence
) -> FloatArray:
    """``(n,)`` vertical wind ``w`` (m/s) at ``xyz`` from the convergence of ``horizontal``."""
    d = divergence(horizontal, xyz, t, params.length)
    z = np.clip(xyz[:, 2], 0.0, params.depth)
    out: FloatArray = -d * z
    return out
