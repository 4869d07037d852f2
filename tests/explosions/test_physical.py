"""The physical motion: deterministic, frame-rate independent, seeded from the event ID, at rest
on the ground in the end."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from collections.abc import Callable

import numpy as np
import pytest

from dynfx.explosions.form import ExplodableForm, GeoSet, Primitive, convert
from dynfx.explosions.physical import (
    EventId,
    FragmentState,
    PhysicalParams,
    advance_to,
    detonate,
    flight_step,
    rubble,
    step,
    uniforms,
)
from dynfx.explosions.pose import all_vertices, fragment_normals

EVENT = EventId(site=1, application=3001, event_number=42)


def run_at_frame_rate(form: ExplodableForm, rate: float, until: float) -> FragmentState:
    p = PhysicalParams()
    s = detonate(form, (0.0, -1.0, 1.5), EVENT, p)
    t = 0.0
    for _ in range(int(round(until * rate))):
        t += 1.0 / rate  # as the viewer shell sums its frame times
        s = advance_to(p, s, t)
    return s


def test_same_fragments_at_30_60_and_144_frames_per_second(
    grid_form: Callable[..., ExplodableForm], digest: Callable[[FragmentState], str]
) -> None:
    form = grid_form()
    states = [run_at_frame_rate(form, r, 1.5) for r in (30.0, 60.0, 144.0)]
    assert states[0].step == round(1.5 * PhysicalParams().step_hz)
    assert len({digest(s) for s in states}) == 1
    assert states[0].num_moving > 0  # still flying: the check is not trivially of resting debris


SUBPROCESS = textwrap.dedent(
    """
    import hashlib, numpy as np, sys
    sys.path.insert(0, {tests!r})
    from conftest import fragment_digest, wall_form
    from test_physical import run_at_frame_rate
    print(fragment_digest(run_at_frame_rate(wall_form(), 60.0, 1.5)))
    """
)


def test_same_fragments_in_a_separate_process(
    grid_form: Callable[..., ExplodableForm], digest: Callable[[FragmentState], str]
) -> None:
    here = str(__import__("pathlib").Path(__file__).parent)
    out = subprocess.run(
        [sys.executable, "-c", SUBPROCESS.format(tests=here)],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    assert out.stdout.strip() == digest(run_at_frame_rate(grid_form(), 30.0, 1.5))


def test_event_id_seeds_the_fragments(grid_form: Callable[..., ExplodableForm]) -> None:
    form = grid_form(6)
    a = detonate(form, (0, -1, 1), EVENT)
    b = detonate(form, (0, -1, 1), EventId(1, 3001, 42))
    c = detonate(form, (0, -1, 1), EventId(1, 3001, 43))
    assert np.array_equal(a.velocities, b.velocities)
    assert not np.array_equal(a.velocities, c.velocities)


def test_uniforms_are_fixed_numbers_in_range() -> None:
    u = uniforms(12345, 1000, 3)
    assert u.shape == (1000, 3) and (u >= 0).all() and (u < 1).all()
    assert abs(float(u.mean()) - 0.5) < 0.03
    # SplitMix64's published first output for seed 0 (0xE220A8397B1DCDAF) is our counter 1
    assert uniforms(0, 2, 1)[1, 0] == (0xE220A8397B1DCDAF >> 11) / 2.0**53
    assert np.array_equal(uniforms(7, 10, 2), uniforms(7, 10, 2))


def test_impulse_falls_off_with_distance_and_bonding_holds_far_polygons() -> None:
    corners = [[[x, 0, 0], [x + 0.5, 0, 0], [x, 0, 0.5]] for x in (1.0, 3.0, 6.0, 40.0)]
    form = convert([GeoSet(Primitive.TRIANGLES, np.array(corners, float).reshape(-1, 3))])
    p = PhysicalParams(direction_jitter=0.0)
    s = detonate(form, (0, -0.25, 0.2), EVENT, p)
    speed = np.linalg.norm(s.velocities, axis=1)
    assert speed[0] > speed[1] > speed[2] > 0
    assert not s.free[3] and s.resting[3] and speed[3] == 0.0  # 40 m away: it holds


def test_step_is_pure(grid_form: Callable[..., ExplodableForm]) -> None:
    form = grid_form(4)
    p = PhysicalParams()
    s = detonate(form, (0, -1, 1), EVENT, p)
    before = s.centres.copy(), s.orientations.copy()
    s2 = step(p, s)
    assert np.array_equal(s.centres, before[0]) and np.array_equal(s.orientations, before[1])
    assert s2.step == 1 and not np.array_equal(s2.centres, s.centres)


def test_fragments_come_to_rest_lying_flat_on_the_ground(
    grid_form: Callable[..., ExplodableForm],
) -> None:
    form = grid_form(8)
    p = PhysicalParams()
    s = detonate(form, (0, -1, 1), EVENT, p, ground_z=0.0)
    s = advance_to(p, s, 12.0)
    assert s.settled
    moved = s.free
    assert moved.sum() > 10
    assert np.allclose(s.centres[moved, 2], p.rest_height)
    n = np.concatenate(fragment_normals(form, s))
    assert np.allclose(np.abs(n[moved, 2]), 1.0)  # faces up or down: lying flat
    v = all_vertices(form, s).reshape(-1, 3, 3)
    assert np.allclose(v[moved][..., 2], p.rest_height)
    assert (np.linalg.norm(s.centres[moved, :2], axis=1) < 200).all()  # scattered, not flown off
    # stepping a settled explosion changes nothing
    later = advance_to(p, s, 13.0)
    assert np.array_equal(later.centres, s.centres)
    centre, radius = rubble(s)
    assert radius > 0.5 and abs(centre[2] - p.rest_height) < 1e-9


def test_everything_is_rubble_after_the_lifetime(grid_form: Callable[..., ExplodableForm]) -> None:
    form = grid_form(4)
    p = PhysicalParams(lifetime=0.5)
    s = advance_to(p, detonate(form, (0, -1, 1), EVENT, p), 0.6)
    assert s.settled


def test_an_explosion_started_later_is_the_same_explosion(
    grid_form: Callable[..., ExplodableForm], digest: Callable[[FragmentState], str]
) -> None:
    form = grid_form(5)
    p = PhysicalParams()
    a = advance_to(p, detonate(form, (0, -1, 1), EVENT, p, time=0.0), 1.0)
    b = detonate(form, (0, -1, 1), EVENT, p, time=2.5)
    assert b.start_step == round(2.5 * p.step_hz)
    b = advance_to(p, b, 3.5)
    assert digest(a) == digest(b)


def test_many_explosions_at_once_are_independent(
    grid_form: Callable[..., ExplodableForm], digest: Callable[[FragmentState], str]
) -> None:
    form = grid_form(4)
    p = PhysicalParams()
    ids = [EventId(1, 1, k) for k in range(5)]
    together = [detonate(form, (0, -1, 1), e, p) for e in ids]
    for t in np.arange(1, 31) / 30:
        together = [advance_to(p, s, float(t)) for s in together]
    alone = advance_to(p, detonate(form, (0, -1, 1), ids[3], p), 1.0)
    assert digest(together[3]) == digest(alone)
    assert len({digest(s) for s in together}) == 5


@pytest.mark.parametrize("expired", [False, True])
def test_flight_step_leaves_its_arguments_unchanged(
    expired: bool, grid_form: Callable[..., ExplodableForm]
) -> None:
    form = grid_form(4)
    p = PhysicalParams()
    s = detonate(form, (0, -1, 1), EVENT, p, ground_z=0.0)
    ground = np.where(np.arange(len(s.centres)) % 2 == 0, 10.0, -10.0)  # half hit the ground
    args = (s.centres, s.velocities, s.spins, s.spin_steps, s.orientations, s.normals)
    before = [a.copy() for a in args]
    x, _, _, _, _, stop = flight_step(p, *args, ground, expired)
    assert all(np.array_equal(a, b) for a, b in zip(args, before, strict=True))
    assert stop.all() if expired else not stop[1::2].any()
    assert (x[0::2, 2] >= 10.0).all()  # lifted onto the ground


@pytest.mark.parametrize("x", [1e-6, 0.001, 0.5, 1.0, 5.0, 27.0, 1e3, 1e6])
def test_cube_root_by_arithmetic(x: float) -> None:
    from dynfx.explosions.physical import cube_root

    y = cube_root(x)
    assert y == pytest.approx(x ** (1 / 3), rel=4e-16)
    assert abs(y * y * y - x) <= 4e-16 * x
