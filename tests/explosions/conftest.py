"""What the explosion tests share: a test model and a digest of fragment state.

Plain functions (the separate-process test imports them by path) offered to tests as fixtures."""

from __future__ import annotations

import hashlib
from collections.abc import Callable

import numpy as np
import pytest

from dynfx.explosions.form import ExplodableForm, GeoSet, Primitive, convert
from dynfx.explosions.physical import FragmentState


def wall_form(n: int = 12, size: float = 0.5) -> ExplodableForm:
    """A wall of n x n triangle pairs standing on z = 0 in the xz plane (a house front)."""
    tris = []
    for i in range(n):
        for j in range(n):
            x0, z0 = i * size - n * size / 2, j * size
            a, b = [x0, 0, z0], [x0 + size, 0, z0]
            c, d = [x0 + size, 0, z0 + size], [x0, 0, z0 + size]
            tris += [a, b, c, a, c, d]
    return convert([GeoSet(Primitive.TRIANGLES, np.array(tris, float))])


def fragment_digest(s: FragmentState) -> str:
    """SHA-256 of the fragments' centres, orientations and velocities: equal only bit for bit."""
    h = hashlib.sha256()
    for a in (s.centres, s.orientations, s.velocities):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


@pytest.fixture
def grid_form() -> Callable[..., ExplodableForm]:
    return wall_form


@pytest.fixture
def digest() -> Callable[[FragmentState], str]:
    return fragment_digest
