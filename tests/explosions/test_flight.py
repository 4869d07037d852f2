"""The flight kernel in place: the same bits as on fresh arrays, whether a step runs in place,
in chunks, on a slice or on gathered fragments; stepping allocates no new state arrays."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from dynfx.explosions import flight
from dynfx.explosions.batch import ExplosionBatch
from dynfx.explosions.flight import (
    FlightWork,
    TerrainView,
    flight_step,
    flight_step_in_place,
    step_fragments,
)
from dynfx.explosions.form import ExplodableForm
from dynfx.explosions.physical import (
    EventId,
    FragmentState,
    PhysicalParams,
    advance_to,
    detonate,
)
from dynfx.terrain.heightfield import HeightField

EVENT = EventId(1, 1, 7)
Form = Callable[..., ExplodableForm]


def flying(form: ExplodableForm, t: float = 0.5) -> FragmentState:
    p = PhysicalParams()
    return advance_to(p, detonate(form, (0, -1, 1), EVENT, p, ground_z=0.0), t)


def arrays(s: FragmentState | Holder) -> list[np.ndarray]:
    return [s.centres, s.velocities, s.spins, s.spin_steps, s.orientations]


def slope() -> TerrainView:
    xs = np.arange(-200.0, 201.0, 10.0)
    field = HeightField(0.2 * xs[None, :] + 0.1 * xs[:, None], -200.0, -200.0, 10.0)
    return TerrainView(field, 0.0, 0.0, 0.0, 1.0, 0.0)


@pytest.mark.parametrize("chunk", [7, 4096])
@pytest.mark.parametrize("ground", ["plane", "per-fragment", "terrain"])
@pytest.mark.parametrize("expired", [False, True])
def test_in_place_gives_the_bits_of_fresh_arrays(
    grid_form: Form, chunk: int, ground: str, expired: bool, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(flight, "CHUNK", chunk)  # 7: many chunks, and a short last one
    p = PhysicalParams()
    s = flying(grid_form(6))
    n = len(s.centres)
    under: float | np.ndarray | TerrainView = {
        "plane": 0.2,
        "per-fragment": np.where(np.arange(n) % 3 == 0, 0.5, -5.0),  # a third touch the ground
        "terrain": slope(),
    }[ground]
    fresh = flight_step(p, *arrays(s), s.normals, under, expired)
    mine = [np.array(a, order="F") for a in arrays(s)]
    stop = flight_step_in_place(p, *mine, s.normals, under, expired, FlightWork())
    for a, b in zip(mine, fresh[:5], strict=True):
        assert a.tobytes() == np.ascontiguousarray(b).tobytes()
    assert np.array_equal(stop, fresh[5])


class Holder:
    """Fragments' arrays as a batch holds them (columns contiguous)."""

    def __init__(self, s: FragmentState) -> None:
        self.centres, self.velocities, self.spins, self.spin_steps, self.orientations = (
            np.array(a, order="F") for a in arrays(s)
        )
        self.normals = s.normals
        self.resting = s.resting.copy()


def test_a_slice_and_gathered_fragments_step_as_alone(grid_form: Form) -> None:
    p = PhysicalParams()
    s = flying(grid_form(6))
    n = len(s.centres)
    scattered = np.arange(1, n, 3)
    for sel in (slice(2, n - 5), scattered):
        idx = np.arange(n)[sel]
        alone = flight_step(p, *(a[idx] for a in arrays(s)), s.normals[idx], 0.0, False)
        held = Holder(s)
        step_fragments(p, held, sel, 0.0, False, FlightWork())
        for got, want in zip(arrays(held), alone[:5], strict=True):
            assert np.array_equal(got[idx], want)
        untouched = np.setdiff1d(np.arange(n), idx)
        for got, before in zip(arrays(held), arrays(s), strict=True):
            assert np.array_equal(got[untouched], before[untouched])
        assert np.array_equal(held.resting[idx], alone[5])


def test_advance_leaves_its_state_as_it_was(grid_form: Form) -> None:
    p = PhysicalParams()
    s = detonate(grid_form(4), (0, -1, 1), EVENT, p)
    before = [a.copy() for a in arrays(s)]
    later = advance_to(p, s, 1.0)
    assert all(np.array_equal(a, b) for a, b in zip(arrays(s), before, strict=True))
    assert later.step == 120 and not np.array_equal(later.centres, s.centres)


def test_a_batch_steps_its_arrays_where_they_are(grid_form: Form) -> None:
    p = PhysicalParams()
    batch = ExplosionBatch(p)
    h = batch.add(detonate(grid_form(5), (0, -1, 1), EVENT, p))
    held = [batch.centres, batch.velocities, batch.orientations]
    pose = batch.pose(h)
    batch.advance_to(0.5)
    now = [batch.centres, batch.velocities, batch.orientations]
    assert all(a is b for a, b in zip(held, now, strict=True))
    assert np.array_equal(pose.centres, batch.state(h).centres)  # the views see the new poses
