"""Fire, smoke and dust of a detonation: deterministic from the event ID and the wind, the same at
any frame rate and in another process, recycled, and over when they are over."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from dynfx.explosions.effects import (
    DetonationEffects,
    ground_effects,
    scorch_outline,
    target_effects,
)
from dynfx.explosions.fire import FIREBALL, FLASH
from dynfx.explosions.particles import (
    STEP_HZ,
    PuffKind,
    PuffSystem,
    Ramp,
    Trail,
    pool_size,
)
from dynfx.explosions.physical import EventId
from dynfx.explosions.smoke import SMOKE_COLUMN, TRAIL, TRAIL_SPACING_M

EVENT = EventId(site=1, application=60, event_number=7)
HERE = Path(__file__).resolve().parent


class Breeze:
    """A wind field of one wind everywhere (m/s), as :class:`dynfx.winds.field.WindField`."""

    def __init__(self, u: float = 8.0, v: float = 0.0) -> None:
        self.w = np.array([u, v, 0.0])

    def wind_at(self, xyz: np.ndarray, t: float) -> np.ndarray:
        return np.broadcast_to(self.w, np.shape(xyz)).copy()

    def cell_at(self, xyz: np.ndarray) -> np.ndarray:
        return np.zeros(len(xyz), dtype=np.int32)


def tank_blast(event: EventId = EVENT, wind: object | None = None) -> DetonationEffects:
    """A 2S19's explosion (tank.FLT's size) hit at its hull, in the thesis's cells' wind."""
    from dynfx.winds.cells import CellField

    w = CellField() if wind is None else wind
    return target_effects(
        event,
        (5000.4, 5000.2, 1.4),
        (5000.0, 5000.0, 0.0),
        2.8,
        3.6,
        wind=w,  # type: ignore[arg-type]
    )


def by_kind(effects: DetonationEffects, name: str) -> PuffSystem:
    return next(s for s in effects.systems if s.kind.name == name)


def test_the_same_detonation_gives_the_same_puffs_and_another_event_other_puffs() -> None:
    a, b = tank_blast().advance_to(3.0), tank_blast().advance_to(3.0)
    assert a.digest() == b.digest()
    fa, fb = a.frame(), b.frame()
    assert len(fa) > 20 and np.array_equal(fa.centres, fb.centres)
    assert np.array_equal(fa.colours, fb.colours) and np.array_equal(fa.radii, fb.radii)
    other = tank_blast(EventId(1, 60, 8)).advance_to(3.0)
    assert other.digest() != a.digest()
    assert not np.array_equal(other.frame().centres, fa.centres)


def run_at_frame_rate(rate: float, until: float) -> DetonationEffects:
    e = tank_blast()
    t = 0.0
    for _ in range(int(round(until * rate))):
        t += 1.0 / rate  # as the viewer shell sums its frame times
        e.advance_to(t)
    return e


def test_the_same_puffs_at_24_60_and_144_frames_per_second() -> None:
    digests = {run_at_frame_rate(r, 3.0).digest() for r in (24.0, 60.0, 144.0)}
    assert len(digests) == 1
    assert tank_blast().advance_to(3.0).digest() in digests  # or in one call


SUBPROCESS = textwrap.dedent(
    """
    import sys
    sys.path.insert(0, {here!r})
    from test_effects import tank_blast
    print(tank_blast().advance_to(3.0).digest())
    """
)


def test_another_process_computes_the_same_digest() -> None:
    """Two hosts: independent interpreters, from the same Detonation (event ID, place) and the
    same wind field."""
    out = subprocess.run(
        [sys.executable, "-c", SUBPROCESS.format(here=str(HERE))],
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    )
    assert out.stdout.strip() == tank_blast().advance_to(3.0).digest()


def test_the_fireball_is_white_yellow_then_dark_red_and_gone_in_about_a_second() -> None:
    e = tank_blast()
    fire = by_kind(e, "fireball")
    assert fire.kind.count == FIREBALL.count == 28 and fire.pool.size == 28
    early = e.advance_to(0.1).systems[1].frame(0.1)
    assert len(early) == 28
    rgb = early.colours[:, :3]
    assert (rgb[:, 0] > 0.9).all() and rgb[:, 1].mean() > 0.75  # white-yellow
    assert early.glow.min() > 0.9  # emissive
    late = fire.frame(0.95) if fire.advance_to(0.95) else None
    assert late is not None and len(late) > 0
    red = late.colours[:, :3]
    assert (red[:, 0] > 1.8 * red[:, 1]).mean() > 0.8  # red over green: cooled
    assert late.colours[:, 3].mean() < 0.6 * early.colours[:, 3].mean()  # fading
    grow = late.radii.mean() / early.radii.mean()
    assert grow > 1.8
    fire.advance_to(FIREBALL.longest * 1.4 + 0.05)
    assert fire.finished and fire.pool.alive == 0
    assert FIREBALL.longest * 1.0 < 1.4  # "over about 1 s": the last puff is gone by 1.35 s
    assert FLASH.longest < 0.25


def test_smoke_rises_grows_fades_and_drifts_with_the_wind() -> None:
    e = tank_blast(wind=Breeze(8.0, 0.0))
    smoke = by_kind(e, "smoke")
    e.advance_to(1.0)
    young = smoke.frame()
    e.advance_to(10.0)
    old = smoke.frame()
    assert old.centres[:, 2].max() > 25.0 and old.centres[:, 2].mean() > young.centres[:, 2].mean()
    assert old.radii.max() > 2.0 * young.radii.max()
    high = old.centres[:, 2] > 15.0  # the wind grows with the height above the ground
    assert old.centres[high, 0].mean() - 5000.0 > 5.0  # carried east by the breeze
    assert abs(old.centres[:, 1].mean() - 5000.0) < 3.0
    grey = old.colours[:, :3]
    assert (grey.max(axis=1) - grey.min(axis=1)).max() < 0.05  # grey, not coloured
    assert old.glow.max() == 0.0  # lit, not emissive
    calm = by_kind(tank_blast(wind=Breeze(0.0, 0.0)).advance_to(10.0), "smoke").frame()
    assert abs(calm.centres[:, 0].mean() - 5000.0) < 2.0


def test_the_puffs_are_recycled_and_the_effects_end() -> None:
    e = tank_blast()
    smoke = by_kind(e, "smoke")
    assert smoke.pool.size < SMOKE_COLUMN.count  # fewer slots than puffs: slots are reused
    most = 0
    for age in np.arange(0.0, e.longest + 1.0, 0.25):
        e.advance_to(float(age))
        most = max(most, smoke.pool.alive)
        assert smoke.pool.alive <= smoke.pool.size
    assert most == smoke.pool.size  # the pool is the most alive at once, no more
    assert smoke._next == SMOKE_COLUMN.count  # every puff was born
    assert e.finished and e.alive == 0 and len(e.frame()) == 0
    assert e.longest == pytest.approx(SMOKE_COLUMN.longest)
    assert e.scorch is not None  # the scorch mark stays


def test_a_ground_detonation_raises_dust_and_leaves_no_scorch() -> None:
    g = ground_effects(EVENT, (100.0, 200.0, 12.0), wind=Breeze())
    assert {s.kind.name for s in g.systems} == {"flash", "plume", "dust"}
    assert g.scorch is None
    g.advance_to(1.0)
    f = g.frame()
    plume = by_kind(g, "plume").frame()
    assert plume.centres[:, 2].max() > 12.0 + 6.0  # thrown up
    assert (f.centres[:, 2] >= 12.0 + 0.3 * f.radii - 1e-4).all()  # nothing under the ground
    brown = plume.colours[:, :3]
    assert (brown[:, 0] > brown[:, 2]).all()  # soil: warmer than grey
    g.advance_to(g.longest + 0.1)
    assert g.finished


def test_every_puff_stays_above_the_ground() -> None:
    e = tank_blast(wind=Breeze(0.0, 0.0))
    for age in (0.2, 1.0, 3.0, 6.0):
        f = e.advance_to(age).frame()
        assert (f.centres[:, 2] >= 0.3 * f.radii - 1e-4).all()


def test_trail_puffs_lie_along_the_path_and_fade_after_the_source_is_gone() -> None:
    tr = Trail(TRAIL, TRAIL_SPACING_M, EVENT.seed(), start=10.0)
    for k in range(16):
        t = 10.0 + k / 30.0
        tr.follow(t, (300.0 * (t - 10.0), 0.0, 50.0))  # 300 m/s along +x for 0.5 s
    f = tr.frame(10.5)
    assert len(f) == int(150.0 // TRAIL_SPACING_M) + 1
    xs = np.sort(f.centres[:, 0])
    assert np.median(np.diff(xs)) == pytest.approx(TRAIL_SPACING_M, abs=0.3)
    assert f.radii[np.argmin(f.centres[:, 0])] > f.radii[np.argmax(f.centres[:, 0])]  # older: wider
    assert tr.pool.size == int(np.ceil(TRAIL.life[1] * 400.0 / TRAIL_SPACING_M)) + 1
    tr.follow(10.8, None)
    assert not tr.finished and len(tr.frame(10.8)) > 0
    tr.follow(10.5 + TRAIL.life[1] + 0.1, None)
    assert tr.finished and len(tr.frame()) == 0


def test_internal_steps_are_counted_from_the_detonation() -> None:
    e = tank_blast()
    e.advance_to(1.0)
    assert all(s.pool.step == STEP_HZ for s in e.systems if not s.finished)


def test_the_scorch_outline_is_irregular_deterministic_and_round_enough() -> None:
    a, b = scorch_outline(EVENT.seed()), scorch_outline(EVENT.seed())
    assert a == b and len(a) == 24
    assert min(a) >= 0.7 and max(a) <= 1.2 and max(a) - min(a) > 0.1
    assert scorch_outline(EventId(1, 60, 8).seed()) != a


def test_pool_size_counts_the_most_alive_at_once() -> None:
    assert pool_size(np.array([0.0, 1.0, 2.0]), np.array([1.0, 1.0, 1.0])) == 1  # end == birth
    assert pool_size(np.array([0.0, 0.5, 0.6]), np.array([1.0, 1.0, 1.0])) == 3


@pytest.mark.parametrize(
    "bad",
    [
        {"count": 0},
        {"emit": (2.0, 1.0)},
        {"life": (0.0, 1.0)},
        {"direction": "sideways"},
        {"fade_in": 0.6, "fade_out": 0.5},
    ],
)
def test_a_kind_that_makes_no_sense_is_refused(bad: dict[str, object]) -> None:
    with pytest.raises(ValueError):
        replace(SMOKE_COLUMN, **bad)  # type: ignore[arg-type]


def test_a_ramp_interpolates_and_clamps() -> None:
    r = Ramp((0.0, 0.5, 1.0), ((0.0,), (1.0,), (0.0,)))
    assert r(np.array([-1.0, 0.25, 0.5, 2.0]))[:, 0].tolist() == [0.0, 0.5, 1.0, 0.0]
    with pytest.raises(ValueError):
        Ramp((0.0, 0.0), ((1.0,), (2.0,)))
    with pytest.raises(ValueError):
        Ramp((0.0, 1.0), ((1.0,), (2.0, 3.0)))


def test_a_kind_can_be_made_to_order() -> None:
    kind = PuffKind(name="test", count=10, emit=(0.0, 1.0), life=(0.5, 0.5))
    s = PuffSystem(kind, (0.0, 0.0, 0.0), seed=1, salt=1, ground_z=0.0)
    s.advance_to(kind.longest + 0.1)
    assert s.finished and s._next == 10
