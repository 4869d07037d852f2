"""Many explosions in one batch: each bit for bit as if stepped alone."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from dynfx.explosions.batch import ExplosionBatch
from dynfx.explosions.form import ExplodableForm
from dynfx.explosions.physical import EventId, FragmentState, PhysicalParams, advance_to, detonate


def test_a_batch_steps_each_explosion_bit_for_bit_as_alone(
    grid_form: Callable[..., ExplodableForm], digest: Callable[[FragmentState], str]
) -> None:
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
