"""Puffs into an instance buffer: the incremental cloud order equals the full sort, the rows are
each cloud's position plus its puffs' offsets, light rows follow, puffs the eye is inside go."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynfx.winds.instances import (
    CloudOrder,
    PuffInstances,
    close_up,
    distance_key,
    far_to_near,
    outside_puffs,
)
from dynfx.winds.population import MotionParams, initial_state, pack_puffs, step
from dynfx.winds.scenario import FieldLayout
from dynfx.winds.scratch import work_array

EYES = [(5000.0, -3500.0, 12500.0), (5000.0, 0.0, 1200.0), (7000.0, 4500.0, 2400.0)]


def reference_rows(position, order, offsets, sizes, cloud):
    """Puff rows built one cloud at a time, the obvious way."""
    rows = []
    for c in order:
        mine = cloud == c
        xyz = position[c].astype(np.float32) + offsets[mine].astype(np.float32)
        rows.append(np.column_stack([xyz, sizes[mine].astype(np.float32)]))
    return np.concatenate(rows).astype(np.float32)


def written(puffs: PuffInstances, pos, order) -> tuple[np.ndarray, np.ndarray]:
    """What ``puffs`` writes for ``order``: the puff rows and the light rows."""
    rows = np.empty((puffs.total, 4), np.float32)
    light = np.empty((puffs.total, 4), np.float32)
    puffs.write(pos, order, rows)
    puffs.write_light(order, light)
    return rows, light


@pytest.mark.parametrize("eye", EYES)
def test_incremental_order_equals_the_full_sort_frame_after_frame(eye) -> None:
    p = MotionParams(seed=2)
    s = initial_state(p, 3000)
    order = CloudOrder()
    resorted = 0
    for _ in range(40):
        s = step(p, s, 0.5)  # clouds drift, some re-enter at the X boundaries
        got = order.update(s.position, eye)
        assert np.array_equal(got, far_to_near(s.position, eye))
        assert np.array_equal(order.key, distance_key(s.position, eye)[got])
        resorted += order.changed
    assert resorted > 0 and s.respawns > 0


def test_an_unchanged_scene_keeps_its_order_and_says_so() -> None:
    pos = np.random.default_rng(1).uniform(0, 1000, (500, 3))
    order = CloudOrder()
    first = order.update(pos, (0, 0, 0)).copy()
    assert np.array_equal(order.update(pos, (0, 0, 0)), first) and not order.changed


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31),
    m=st.integers(1, 60),
    frames=st.integers(1, 6),
    grid=st.booleans(),
)
def test_ties_and_jumps_still_give_the_full_sort(
    seed: int, m: int, frames: int, grid: bool
) -> None:
    """Clouds on a coarse grid tie in distance; clouds that jump reorder wholesale."""
    rng = np.random.default_rng(seed)
    order = CloudOrder()
    eye = np.array([0.0, 0.0, 0.0])
    pos = rng.integers(-3, 4, (m, 3)).astype(float) if grid else rng.normal(0, 100, (m, 3))
    for _ in range(frames):
        assert np.array_equal(order.update(pos, eye), far_to_near(pos, eye))
        pos = pos + (rng.integers(-1, 2, (m, 3)) if grid else rng.normal(0, 5, (m, 3)))
        if rng.random() < 0.3:
            eye = rng.normal(0, 50, 3)


def test_the_full_sort_breaks_ties_by_cloud_index() -> None:
    pos = np.array([[1.0, 0, 0], [0, 5, 0], [0, -1, 0], [0, 0, 5]])
    assert far_to_near(pos, (0, 0, 0)).tolist() == [1, 3, 0, 2]
    order = CloudOrder()
    order.update(pos[[3, 2, 1, 0]], (0, 0, 0))  # a previous frame with other ties
    assert order.update(pos, (0, 0, 0)).tolist() == [1, 3, 0, 2]


def test_copies_write_each_cloud_position_plus_the_design_offsets() -> None:
    rng = np.random.default_rng(3)
    m, p = 7, 4
    offs, sizes = rng.normal(0, 50, (p, 3)), rng.uniform(5, 30, p)
    puffs = PuffInstances.copies(offs, sizes, m)
    assert puffs.per_cloud == p and puffs.total == m * p and not puffs.light_follows_order
    pos = rng.uniform(0, 10_000, (m, 3))
    order = far_to_near(pos, (0, 0, 0))
    out = np.full((m * p + 3, 4), -7.0, np.float32)
    puffs.write(pos, order, out)
    expect = reference_rows(
        pos, order, np.tile(offs, (m, 1)), np.tile(sizes, m), np.repeat(np.arange(m), p)
    )
    assert np.array_equal(out[: m * p], expect)
    assert np.all(out[m * p :] == -7.0)  # rows past the puffs untouched
    assert np.array_equal(pack_puffs(pos, offs, sizes, np.zeros(3)), expect)


def test_a_field_of_varied_clouds_is_gathered_puff_by_puff() -> None:
    rng = np.random.default_rng(4)
    counts = [3, 1, 5, 2]
    clouds = [
        (
            rng.normal(0, 40, (n, 3)),
            rng.uniform(5, 20, n),
            rng.uniform(0.5, 1, n),
            rng.normal(0, 1, (n, 3)),
            None,
        )
        for n in counts
    ]
    layout = FieldLayout.of(clouds)
    puffs = PuffInstances.of(layout)
    assert puffs.per_cloud is None and puffs.light_follows_order and puffs.total == 11
    pos = rng.uniform(0, 1000, (4, 3))
    order = far_to_near(pos, (0, 0, 0))
    out, light = written(puffs, pos, order)
    assert np.array_equal(
        out, reference_rows(pos, order, layout.offsets, layout.sizes, layout.cloud)
    )
    src = np.concatenate([np.flatnonzero(layout.cloud == c) for c in order])
    assert np.allclose(light[:, :3], layout.normals[src]) and np.allclose(
        light[:, 3], layout.shades[src]
    )
    assert puffs.first_row(order, 2) == 11 - sum(counts[c] for c in order[2:])


def test_copies_found_in_a_field_layout_take_the_fast_path_with_the_same_rows() -> None:
    rng = np.random.default_rng(5)
    c, s = rng.normal(0, 30, (6, 3)), np.full(6, 12.0)
    layout = FieldLayout.of([(c, s, None, None, 0)] * 9)
    puffs = PuffInstances.of(layout)
    assert puffs.per_cloud == 6 and puffs.first_row(np.arange(9), 4) == 24
    pos = rng.uniform(0, 1000, (9, 3))
    order = far_to_near(pos, (500, 500, 0))
    out, light = written(puffs, pos, order)
    assert np.array_equal(
        out, reference_rows(pos, order, layout.offsets, layout.sizes, layout.cloud)
    )
    assert np.all(light[:, 3] == 1.0) and not light[:, :3].any()


def test_bad_shapes_are_refused() -> None:
    puffs = PuffInstances.copies(np.zeros((2, 3)), np.ones(2), 3)
    pos = np.zeros((3, 3))
    with pytest.raises(ValueError):
        puffs.write(pos, np.arange(3), np.empty((5, 4), np.float32))  # too few rows
    with pytest.raises(ValueError):
        puffs.write(pos, np.arange(3), np.empty((6, 4), np.float64))
    with pytest.raises(ValueError):
        puffs.write(np.zeros((2, 3)), np.arange(2), np.empty((6, 4), np.float32))
    with pytest.raises(ValueError):
        PuffInstances.of_puffs(np.zeros((3, 3)), np.ones(3), [1, 0, 1], 2)  # not contiguous


def test_puffs_the_eye_is_inside_are_closed_up_in_order() -> None:
    rows = np.array(
        [[0, 50, 0, 5], [0, 1, 0, 5], [0, 20, 0, 5], [0, 0.5, 0, 5], [0, 9, 0, 5]], np.float32
    )
    light = np.arange(20, dtype=np.float32).reshape(5, 4)
    keep = outside_puffs(rows[1:], (0, 0, 0), 0.3)  # 1 and 0.5 m away: inside puffs of 5 m
    assert keep.tolist() == [False, True, False, True]
    assert close_up(rows, 1, keep) == close_up(light, 1, keep) == 2
    assert rows[:3, 1].tolist() == [50.0, 20.0, 9.0]
    assert light[1:3].tolist() == [[8, 9, 10, 11], [16, 17, 18, 19]]
    before = rows.copy()
    assert close_up(rows, 0, np.ones(3, bool)) == 3 and np.array_equal(rows, before)


def test_step_into_a_spare_state_gives_the_same_state() -> None:
    p = MotionParams(seed=6)
    a = initial_state(p, 400)
    spare = initial_state(p, 400)
    b = a
    for _ in range(30):
        new_a = step(p, a, 2.0)
        b, spare = step(p, b, 2.0, out=spare), b
        a = new_a
        assert np.array_equal(a.position, b.position) and np.array_equal(a.velocity, b.velocity)
        assert np.array_equal(a.cell, b.cell) and np.array_equal(a.respawned, b.respawned)
        assert (a.time, a.step, a.respawns) == (b.time, b.step, b.respawns)
    assert a.respawns > 0


def test_step_refuses_an_out_that_is_the_state_or_another_size() -> None:
    p = MotionParams()
    s = initial_state(p, 10)
    with pytest.raises(ValueError):
        step(p, s, 0.1, out=s)
    with pytest.raises(ValueError):
        step(p, s, 0.1, out=initial_state(p, 11))


def test_work_arrays_are_reused_per_name_and_grow() -> None:
    a = work_array("test.a", (10, 3), np.float64)
    b = work_array("test.a", (4, 3), np.float64)
    assert np.shares_memory(a, b) and b.shape == (4, 3)
    c = work_array("test.a", (100, 3), np.float64)
    assert c.shape == (100, 3) and c.flags.c_contiguous
    assert not np.shares_memory(work_array("test.b", (10, 3), np.float64), c)
