"""The population step: exact lag, purity, bounds and respawn, the 50-puff rule, puff arrays."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dynfx.winds.cells import CellField
from dynfx.winds.field import World
from dynfx.winds.population import (
    DEFAULT_CLOUDS,
    FILE_CLOUDS,
    CloudState,
    MotionParams,
    blend_order,
    default_cloud,
    initial_state,
    layout_for,
    puff_positions,
    run,
    state_at,
    step,
)

UNIFORM = CellField(speed=(10.0,), heading=(30.0,), columns=1, rows=1)


def moving(
    velocity: tuple[float, float, float], pos: tuple[float, float, float] = (5000, 5000, 2000)
) -> CloudState:
    s = state_at(MotionParams(field=UNIFORM), [pos])
    return CloudState(s.position, np.array([velocity], float), s.cell, s.respawned)


@settings(max_examples=40, deadline=None)
@given(
    dt=st.floats(0.001, 5.0),
    n=st.integers(1, 40),
    v0=st.tuples(st.floats(-30, 30), st.floats(-30, 30), st.floats(-3, 3)),
)
def test_lag_is_exact_for_any_step_size(dt: float, n: int, v0: tuple[float, float, float]) -> None:
    """In a uniform wind, n steps of dt equal one step of n*dt (the lag's exact solution)."""
    p = MotionParams(field=UNIFORM, lag=7.0)
    s = moving(v0)
    many = run(p, s, dt, n)
    one = step(p, s, n * dt)
    assert many.position == pytest.approx(one.position, abs=1e-6)
    assert many.velocity == pytest.approx(one.velocity, abs=1e-9)


def test_velocity_approaches_the_wind_with_the_stated_time_constant() -> None:
    p = MotionParams(field=UNIFORM, lag=10.0)
    s = moving((0.0, 0.0, 0.0))
    wind = UNIFORM.wind_at(s.position, 0.0)[0]
    after = step(p, s, 10.0).velocity[0]
    assert after == pytest.approx(wind * (1 - np.exp(-1.0)))


def test_step_is_pure() -> None:
    p = MotionParams()
    s = initial_state(p, 50)
    before = (s.position.copy(), s.velocity.copy(), s.cell.copy())
    a = step(p, s, 0.5)
    b = step(p, s, 0.5)
    assert np.array_equal(s.position, before[0]) and np.array_equal(s.velocity, before[1])
    assert np.array_equal(s.cell, before[2])
    assert np.array_equal(a.position, b.position) and a.step == b.step == 1


def test_seeded_runs_repeat_and_seeds_differ() -> None:
    a = run(MotionParams(seed=3), initial_state(MotionParams(seed=3), 200), 0.5, 400)
    b = run(MotionParams(seed=3), initial_state(MotionParams(seed=3), 200), 0.5, 400)
    c = run(MotionParams(seed=4), initial_state(MotionParams(seed=4), 200), 0.5, 400)
    assert a.respawns > 0
    assert np.array_equal(a.position, b.position)
    assert not np.array_equal(a.position, c.position)


def test_leaving_the_world_respawns_at_an_x_boundary_inside_the_spawn_band() -> None:
    p = MotionParams(seed=1)
    s = state_at(
        p,
        [
            [9990.0, 7000.0, 2000.0],
            [5000.0, 9999.0, 2000.0],
            [6000.0, 2000.0, 3999.9],
            [3000, 3000, 2000],
        ],
    )
    # cloud 1 is pushed north out of the world: give it a northward velocity
    v = s.velocity.copy()
    v[0] = (40.0, 0.0, 0.0)
    v[1] = (0.0, 30.0, 0.0)
    v[2] = (0.0, 0.0, 20.0)
    s = CloudState(s.position, v, s.cell, s.respawned)
    out = step(p, s, 1.0)
    assert out.respawned.tolist() == [True, True, True, False]
    assert out.respawns == 3 and out.count == 4
    for i in range(3):
        x, y, z = out.position[i]
        assert x in (0.0, 10_000.0)
        assert 0.0 <= y <= 10_000.0 and 1000.0 <= z <= 3000.0
        # re-entering clouds move with the local wind, into the world
        assert out.velocity[i] == pytest.approx(
            p.field.wind_at(out.position[i : i + 1], out.time)[0]
        )
        assert (out.velocity[i, 0] > 0) == (x == 0.0)


def test_respawn_prefers_the_inflow_boundary() -> None:
    east_wind = CellField(
        speed=(10.0,), heading=(0.0,), columns=1, rows=1
    )  # blows +X: west is inflow
    p = MotionParams(field=east_wind, seed=9)
    s = initial_state(p, 300)
    xs: list[float] = []
    for _ in range(250):
        s = step(p, s, 5.0)
        xs.extend(s.position[s.respawned, 0].tolist())
    assert len(xs) == s.respawns > 300
    assert set(xs) == {0.0}


def test_world_outside_checks_every_bound() -> None:
    w = World()
    pts = np.array(
        [
            [-0.1, 5, 5],
            [10_000.1, 5, 5],
            [5, -0.1, 5],
            [5, 10_000.1, 5],
            [5, 5, 4000.1],
            [0, 0, 4000],
        ]
    )
    assert w.outside(pts).tolist() == [True, True, True, True, True, False]


def test_fifty_puff_rule() -> None:
    big = layout_for(np.zeros((51, 3)) + np.arange(51)[:, None], np.full(51, 30.0))
    assert big.default_used and big.clouds == DEFAULT_CLOUDS == 200 and big.puffs_per_cloud == 5
    assert big.total_puffs == 1000  # the thesis's 1000 puffs
    assert big.sizes.tolist() == [30.0] * 5
    ok = layout_for(np.arange(150, dtype=float).reshape(50, 3), np.full(50, 20.0))
    assert not ok.default_used and ok.clouds == FILE_CLOUDS == 50 and ok.puffs_per_cloud == 50
    assert np.array_equal(ok.offsets[25], [0.0, 0.0, 0.0])  # offsets from the middle puff


def test_default_cloud_is_flat_and_centred_on_its_middle_puff() -> None:
    c = default_cloud(40.0)
    assert c.shape == (5, 3)
    assert np.array_equal(c[2], [0, 0, 0])
    assert np.all(c[:, 1] == 0.0)  # no depth
    assert np.all(np.abs(c[:, 0]) <= 40.0)


def test_puff_positions_follow_their_cloud() -> None:
    pos = np.array([[100.0, 200.0, 300.0], [1000.0, 2000.0, 3000.0]])
    offs = default_cloud(10.0)
    out = puff_positions(pos, offs)
    assert out.dtype == np.float32 and out.shape == (10, 3)
    assert out[:5] == pytest.approx(pos[0] + offs)
    assert out[5:] == pytest.approx(pos[1] + offs)


def test_blend_order_is_far_to_near() -> None:
    pos = np.array([[0.0, 0, 0], [10, 0, 0], [5, 0, 0]])
    assert blend_order(pos, np.array([0.0, 0, 0])).tolist() == [1, 2, 0]


def test_bad_parameters_are_refused() -> None:
    with pytest.raises(ValueError):
        MotionParams(lag=0.0)
    with pytest.raises(ValueError):
        MotionParams(spawn_z=(1000.0, 5000.0))
    with pytest.raises(ValueError):
        step(MotionParams(), initial_state(MotionParams(), 1), 0.0)


def test_pack_puffs_orders_clouds_back_to_front_with_their_puffs() -> None:
    from dynfx.winds.population import pack_puffs

    pos = np.array([[0.0, 0, 0], [100, 0, 0], [50, 0, 0]])
    offs = default_cloud(5.0)
    sizes = np.arange(1.0, 6.0)
    out = pack_puffs(pos, offs, sizes, np.array([0.0, 0, 0]))
    assert out.shape == (15, 4) and out.dtype == np.float32
    for slot, cloud in enumerate([1, 2, 0]):  # far to near
        rows = out[slot * 5 : (slot + 1) * 5]
        assert rows[:, :3] == pytest.approx(pos[cloud] + offs)
        assert rows[:, 3].tolist() == sizes.tolist()


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31), dt=st.floats(0.01, 20.0), steps=st.integers(1, 30))
def test_every_cloud_is_always_inside_the_world(seed: int, dt: float, steps: int) -> None:
    p = MotionParams(seed=seed)
    s = initial_state(p, 60)
    for _ in range(steps):
        s = step(p, s, dt)
        assert s.count == 60
        assert not p.world.outside(s.position).any()
        assert np.all(s.cell >= 0) and np.all(s.cell <= 9)
        assert np.all(np.isfinite(s.velocity))
