"""Many explosions in one batch: each bit for bit as if stepped alone."""

from __future__ import annotations

import hashlib

import numpy as np

from dynfx.explosions.batch import ExplosionBatch
from dynfx.explosions.form import ExplodableForm, GeoSet, Primitive, convert
from dynfx.explosions.physical import EventId, FragmentState, PhysicalParams, advance_to, detonate


def grid_form(n: int = 12, size: float = 0.5) -> ExplodableForm:
    """A wall of n x n triangle pairs standing on z = 0 in the xz plane (as in test_physical)."""
    tris = []
    for i in range(n):
        for j in range(n):
            x0, z0 = i * size - n * size / 2, j * size
            a, b = [x0, 0, z0], [x0 + size, 0, z0]
            c, d = [x0 + size, 0, z0 + size], [x0, 0, z0 + size]
            tris += [a, b, c, a, c, d]
    return convert([GeoSet(Primitive.TRIANGLES, np.array(tris, float))])


def digest(s: FragmentState) -> str:
    h = hashlib.sha256()
    for a in (s.centres, s.orientations, s.velocities):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()


def test_a_batch_steps_each_explosion_bit_for_bit_as_alone() -> None:
    form = grid_form(5)
    p = PhysicalParams()
    batch = ExplosionBatch(p)
    starts = [0.0, 0.25, 0.5, 1.0]
    handles = [
        batch.add(detonate(form, (0, -1, 1), EventId(1, 1, k), p, time=t0))
        for k, t0 in enumerate(starts)
    ]
    for t in np.arange(1, 61) / 30:  # two seconds at 30 frames/s
        batch.advance_to(float(t))
    for k, (h, t0) in enumerate(zip(handles, starts, strict=True)):
        alone = advance_to(p, detonate(form, (0, -1, 1), EventId(1, 1, k), p, time=t0), 2.0)
        got = batch.state(h)
        assert got.step == alone.step
        assert digest(got) == digest(alone)
    assert batch.num_fragments == 4 * form.num_fragments
    pose = batch.pose(handles[2])
    assert np.array_equal(pose.centres, batch.state(handles[2]).centres)
    # an explosion joining late catches up to the batch's time
    late = detonate(form, (0, -1, 1), EventId(1, 1, 9), p, time=0.5)
    h = batch.add(late)
    alone = advance_to(p, late, 2.0)
    assert digest(batch.state(h)) == digest(alone)
