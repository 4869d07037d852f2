"""The appendix's mouse eye: a pure step, and its key bindings."""

from __future__ import annotations

import math

import pytest

from dynfx.viewer.eye import EyeInputs, EyeParams, EyeState, MouseEye, step


def test_left_button_accelerates_forward_exactly_for_any_dt():
    p = EyeParams(accel=10.0)
    s = EyeState()
    one = step(p, s, EyeInputs(forward=True), 1.0)
    many = s
    for _ in range(100):
        many = step(p, many, EyeInputs(forward=True), 0.01)
    assert one.speed == pytest.approx(10.0) and many.speed == pytest.approx(10.0)
    assert one.pos[1] == pytest.approx(5.0) and many.pos[1] == pytest.approx(5.0)  # s = a t^2 / 2


def test_right_button_backwards_and_speed_limit():
    p = EyeParams(accel=100.0, max_speed=50.0)
    s = step(p, EyeState(), EyeInputs(backward=True), 2.0)
    assert s.speed == -50.0 and s.pos[1] < 0


def test_mouse_right_turns_right_and_dead_zone():
    p = EyeParams(turn_rate=90.0, dead_zone=0.1)
    right = step(p, EyeState(), EyeInputs(mouse=(1.0, 0.0)), 1.0)
    assert right.heading == pytest.approx(270.0)  # turned 90 degrees clockwise seen from above
    still = step(p, EyeState(), EyeInputs(mouse=(0.05, 0.0)), 1.0)
    assert still.heading == 0.0
    moving = step(p, EyeState(speed=10.0, heading=270.0), EyeInputs(), 1.0)
    assert moving.pos[0] == pytest.approx(10.0) and abs(moving.pos[1]) < 1e-9  # heading 270 = +X


def test_keys_for_replay():
    eye = MouseEye(EyeState(pos=(0, -100, 300)), EyeParams(speed_step=10, climb_step=50))
    for k in ("arrow_up", "arrow_up", "arrow_left", "page_up", "insert"):
        assert eye.on_key(k)
    s = eye.state
    assert s.speed == 20 and s.heading == 10 and s.pos[2] == 350 and s.pitch == 5
    eye.on_key("space")
    assert eye.state.speed == 0
    eye.on_key("mouse1")
    eye.step(1.0)
    assert eye.state.speed > 0
    eye.on_key("mouse1-up")
    v = eye.state.speed
    eye.step(1.0)
    assert eye.state.speed == v
    eye.on_key("home")
    assert eye.state == EyeState(pos=(0, -100, 300))
    assert not eye.on_key("r")
    assert eye.on_key("arrow_up-up")  # releases are the eye's too, and change nothing


def test_pitch_is_limited():
    eye = MouseEye(EyeState())
    for _ in range(40):
        eye.on_key("insert")
    assert eye.state.pitch == 89.0
    s = step(EyeParams(), EyeState(pitch=80, speed=10), EyeInputs(), 1.0)
    assert s.pos[2] == pytest.approx(10 * math.sin(math.radians(80)))
