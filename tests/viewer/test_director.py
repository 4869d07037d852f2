"""The battlefield view's director on a fake clock: where the eye goes and when each picture is due."""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable

import pytest

from dynfx.clouds.atmosphere import StratusLayer
from dynfx.viewer.director import (
    BELOW_STRATUS,
    CLOUDS,
    CLOUDS_AFTER_S,
    CRATER,
    ENTERING_STRATUS,
    EXPLOSION,
    GRACE_S,
    SHOT_DELAY_S,
    Cue,
    Director,
    Scene,
    close_look,
    overview,
    toggle_stratus,
)

CENTRE = (5000.0, 5000.0)
Vec3 = tuple[float, float, float]


class Run:
    """Drives a director the way the view does: one update per frame, a fixed frame time."""

    def __init__(self, director: Director, start: float = 0.0, dt: float = 0.1) -> None:
        self.director = director
        self.now = start
        self.dt = dt
        self.frame = 0  # frames drawn before this update
        self.cues: list[tuple[float, int, Cue]] = []
        self.craters: dict[Hashable, Vec3] = {}
        self.explosions: dict[Hashable, Vec3] = {}
        self.stratus = StratusLayer()

    def step(self, directing: bool = True) -> Cue:
        scene = Scene(self.craters, self.explosions, self.stratus)
        cue = self.director.update(self.now, self.frame, scene, directing)
        if cue.stratus is not None:
            self.stratus = cue.stratus
        self.cues.append((self.now, self.frame, cue))
        self.now += self.dt
        self.frame += 1
        return cue

    def until(self, t: float) -> None:
        while self.now < t - 1e-9:
            self.step()

    def shots(self) -> list[tuple[float, int, str]]:
        return [(t, f, c.screenshot) for t, f, c in self.cues if c.screenshot is not None]


def test_the_eye_starts_at_home_and_clouds_are_photographed_after_two_seconds() -> None:
    d = Director(CENTRE)
    assert d.eye == overview(CENTRE) == d.home
    run = Run(d)
    run.until(3.0)
    [(t, frame, caption)] = run.shots()
    assert caption == CLOUDS and CLOUDS_AFTER_S < t <= CLOUDS_AFTER_S + run.dt + 1e-9
    assert all(c.eye is None for _, _, c in run.cues), "nothing to show: the eye stays home"


def test_clouds_wait_for_a_drawn_frame_when_the_first_frame_comes_late() -> None:
    # the flake: a loaded machine's view starts its first frame 5 s into the exercise; the old
    # director photographed "clouds" then, reading back a frame that was never drawn (all black)
    run = Run(Director(CENTRE), start=5.0)
    first = run.step()
    assert first.screenshot is None, "frame 0: nothing has been drawn yet"
    second = run.step()
    assert second.screenshot == CLOUDS


def test_a_crater_is_looked_at_then_photographed_after_the_delay_then_home_again() -> None:
    d = Director(CENTRE)
    run = Run(d)
    run.until(1.0)
    loc = (4800.0, 5100.0, 0.0)
    run.craters[("tm", 1)] = loc
    cue = run.step()
    look = close_look(loc, 60.0, 25.0, 30.0)
    assert cue.eye == look and cue.message == (CRATER, 2.5) and d.eye == look
    assert d.caption == CRATER and d.pending() == [CRATER]
    placed_at = 1.0
    run.until(placed_at + 3.0)
    shots = run.shots()
    assert shots[0][2] == CRATER
    assert placed_at + SHOT_DELAY_S <= shots[0][0] < placed_at + SHOT_DELAY_S + run.dt + 1e-9
    back = [t for t, _, c in run.cues if c.eye == d.home]
    assert back and placed_at + 2.5 <= back[0] < placed_at + 2.5 + run.dt + 1e-9
    # home again: "clouds" waits for one frame drawn from home before it is photographed
    clouds = [(t, f) for t, f, c in shots if c == CLOUDS]
    assert clouds and clouds[0][0] > back[0]
    assert d.pending() == [] and d.craters_seen == 1


def test_only_the_first_three_craters_get_a_look_and_one_picture() -> None:
    d = Director(CENTRE)
    run = Run(d)
    for i in range(5):
        run.craters[("tm", i)] = (4000.0 + 100 * i, 5000.0, 0.0)
    run.until(12.0)
    looks = [c.message for _, _, c in run.cues if c.message is not None]
    assert looks == [(CRATER, 2.5)] * 3
    assert [c for _, _, c in run.shots()].count(CRATER) == 1
    assert d.craters_seen == 5


def test_a_new_explosion_goes_first_in_the_queue() -> None:
    d = Director(CENTRE)
    run = Run(d)
    run.craters[("tm", 1)] = (4000.0, 5000.0, 0.0)
    run.craters[("tm", 2)] = (4100.0, 5000.0, 0.0)
    run.step()  # the first crater is on screen, the second waits
    target = (5200.0, 4900.0, 0.0)
    run.explosions[(1, 100, 1)] = target
    run.until(12.0)
    captions = [c.message[0] for _, _, c in run.cues if c.message is not None]
    assert captions == [CRATER, EXPLOSION, CRATER]
    eyes = [c.eye for _, _, c in run.cues if c.message is not None]
    assert eyes[1] == close_look(target, 38.0, 14.0, 200.0)
    assert {c for _, _, c in run.shots()} == {CRATER, EXPLOSION, CLOUDS}


def test_the_stratus_climb_turns_the_layer_on_looks_from_below_and_inside_then_off() -> None:
    d = Director(CENTRE, stratus_climb_at=4.0)
    run = Run(d)
    run.until(4.0)
    assert not run.stratus.shown
    cue = run.step()
    assert cue.stratus is not None and cue.stratus.shown
    assert cue.stratus == toggle_stratus(StratusLayer())
    bottom = cue.stratus.bottom
    assert cue.message == (BELOW_STRATUS, 2.0)
    assert cue.eye is not None and cue.eye.look[2] == bottom
    run.until(6.25)
    entering = [c for _, _, c in run.cues if c.message and c.message[0] == ENTERING_STRATUS]
    assert entering and entering[0].eye is not None
    assert entering[0].eye.pos[2] == bottom - 120.0
    assert run.stratus.shown
    run.until(8.5)
    assert not run.stratus.shown, "the layer goes off again after the climb"
    assert [c for _, _, c in run.shots()] == [CLOUDS, BELOW_STRATUS, ENTERING_STRATUS]


def test_outside_director_mode_events_queue_but_the_eye_stays() -> None:
    d = Director(CENTRE)
    run = Run(d)
    run.craters[("tm", 1)] = (4000.0, 5000.0, 0.0)
    for _ in range(40):
        assert run.step(directing=False) == Cue()
    assert d.pending() == [CRATER]
    cue = run.step()
    assert cue.message == (CRATER, 2.5)


def test_a_shot_is_photographed_even_when_the_next_frame_comes_after_it_ended() -> None:
    d = Director(CENTRE)
    run = Run(d, dt=3.0)  # 3 s frames: the 2.5 s crater look is over by the next frame
    run.craters[("tm", 1)] = (4000.0, 5000.0, 0.0)
    assert run.step().message == (CRATER, 2.5)
    cue = run.step()
    assert cue.screenshot == CRATER and cue.eye == d.home


def test_the_view_stays_up_for_queued_pictures_for_at_most_the_grace_time() -> None:
    d = Director(CENTRE)
    assert d.finished(10.0), "nothing pending: done at once"
    d = Director(CENTRE)
    run = Run(d, start=10.0)
    run.craters[("tm", 1)] = (4000.0, 5000.0, 0.0)
    run.step()
    assert not d.finished(10.1)
    run.until(10.0 + SHOT_DELAY_S + 0.25)
    assert d.finished(run.now), "the crater is photographed: done"
    d = Director(CENTRE)
    run = Run(d, start=10.0)
    run.craters[("tm", 1)] = (4000.0, 5000.0, 0.0)
    run.step(directing=False)  # never shown
    assert not d.finished(20.0)
    assert not d.finished(20.0 + GRACE_S - 0.1)
    assert d.finished(20.0 + GRACE_S)


def test_clouds_after_constant() -> None:
    run = Run(Director(CENTRE), dt=0.5)
    run.until(CLOUDS_AFTER_S + 1.0)
    (t, frame, caption), *_ = run.shots()
    assert caption == CLOUDS and t > CLOUDS_AFTER_S and frame >= 1


# ----- over real ground --------------------------------------------------------------------------


def hill(x: float, y: float) -> float:
    """A 400 m hill between the overview's eye and the centre, and a slope rising to the north."""
    return 400.0 * math.exp(-(((x - 4100.0) ** 2 + (y - 3400.0) ** 2) / 600.0**2)) + 0.02 * y


def sees(eye: Vec3, target: Vec3, ground: Callable[[float, float], float]) -> bool:
    """Whether the line from ``eye`` to just above ``target`` passes above the ground."""
    for k in range(1, 200):
        t = k / 200
        p = [eye[i] + (target[i] - eye[i]) * t for i in range(3)]
        if p[2] < ground(p[0], p[1]) - 1e-6:
            return False
    return True


def pitch_to(eye: Vec3, p: Vec3) -> float:
    return math.degrees(math.atan2(p[2] - eye[2], math.hypot(p[0] - eye[0], p[1] - eye[1])))


def test_without_ground_the_box_only_scales_the_overview() -> None:
    assert overview(CENTRE, (0.0, 0.0, 10_000.0, 10_000.0)) == overview(CENTRE)
    big = overview((10_000.0, 10_000.0), (0.0, 0.0, 20_000.0, 20_000.0))
    assert big.pos == (10_000.0 - 3600.0, 10_000.0 - 6400.0, 520.0)
    # an eye that would stand outside the box is brought back to its edge
    corner = overview((500.0, 500.0), (0.0, 0.0, 10_000.0, 10_000.0))
    assert corner.pos[:2] == (0.0, 0.0)


def test_over_a_hill_the_overview_rises_to_see_the_centre_and_keeps_it_in_the_picture() -> None:
    box = (0.0, 0.0, 10_000.0, 10_000.0)
    flat = overview(CENTRE)
    shot = overview(CENTRE, box, hill)
    centre = (*CENTRE, hill(*CENTRE) + 20.0)
    assert shot.pos[:2] == flat.pos[:2]
    assert shot.pos[2] >= hill(*shot.pos[:2]) + 260.0
    assert sees(shot.pos, centre, hill)
    # the centre sits as far below the view's axis as over the flat world
    flat_offset = pitch_to(flat.pos, flat.look) - pitch_to(flat.pos, (*CENTRE, 0.0))
    offset = pitch_to(shot.pos, shot.look) - pitch_to(shot.pos, (*CENTRE, hill(*CENTRE)))
    assert offset == pytest.approx(flat_offset, abs=0.01)


def test_close_looks_over_ground_keep_the_eye_above_it_and_in_sight_of_the_crater() -> None:
    crater = (4100.0, 3460.0, 0.0)  # on the hill's north slope; the record's z is stale
    look = close_look(crater, 60.0, 25.0, 30.0, hill)
    assert look.look[2] == pytest.approx(hill(4100.0, 3460.0) + 7.5)
    assert look.pos[2] >= hill(*look.pos[:2]) + 10.0
    assert sees(look.pos, look.look, hill)
    assert close_look(crater, 60.0, 25.0, 30.0) == close_look(crater, 60.0, 25.0, 30.0, None)


def test_the_director_frames_its_shots_over_the_ground() -> None:
    d = Director(CENTRE, stratus_climb_at=1.0, box=(0.0, 0.0, 10_000.0, 10_000.0), ground=hill)
    assert d.home == overview(CENTRE, d.box, hill)
    run = Run(d, start=0.5)
    run.craters[("tm", 1)] = (4100.0, 3460.0, 0.0)
    run.until(12.0)
    eyes = [c.eye for _, _, c in run.cues if c.eye is not None]
    assert eyes, "the director moved the eye"
    for eye in eyes:
        assert eye.pos[2] > hill(eye.pos[0], eye.pos[1])
