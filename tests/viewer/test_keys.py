"""Key translation: Panda3D's button events to the tools' key names, and one replayed key per frame."""

from __future__ import annotations

import pytest

from dynfx.viewer.keys import (
    MODIFIERS,
    KeyInput,
    key_from_button_down,
    key_from_button_up,
    key_from_keystroke,
)


def test_typed_plus_is_one_key_not_shift_and_shift_equals() -> None:
    keys = KeyInput()
    for name in ("shift", "shift-=", "lshift"):
        keys.button_down(name)
    keys.keystroke("+")
    keys.button_down("f1")
    keys.button_down("shift-f1")
    keys.button_down("page_up")
    keys.keystroke("A")
    assert keys.take() == ["+", "f1", "shift-f1", "page_up", "a"]
    assert keys.take() == []


@pytest.mark.parametrize("name", sorted(MODIFIERS))
def test_modifiers_alone_are_no_key(name: str) -> None:
    assert key_from_button_down(name) is None


@pytest.mark.parametrize(
    "name, key",
    [("a", None), ("control-a", None), ("-", None), ("escape", "escape"), ("mouse1", "mouse1")],
)
def test_printable_buttons_come_through_the_keystroke_instead(name: str, key: str | None) -> None:
    assert key_from_button_down(name) == key


@pytest.mark.parametrize(
    "name, key",
    [
        ("mouse1", "mouse1-up"),
        ("arrow_up", "arrow_up-up"),
        ("page_down", "page_down-up"),
        ("a", None),
        ("escape", None),
    ],
)
def test_releases_of_held_buttons_are_keys(name: str, key: str | None) -> None:
    assert key_from_button_up(name) == key


@pytest.mark.parametrize("char, key", [("Q", "q"), ("+", "+"), (" ", None), ("\r", None)])
def test_keystrokes(char: str, key: str | None) -> None:
    assert key_from_keystroke(char) == key


def test_replayed_keys_come_one_per_frame_after_the_pressed_and_sent_ones() -> None:
    keys = KeyInput(["c", "f8", "u"])
    keys.keystroke("x")
    keys.send("w")
    assert keys.take() == ["x", "w", "c"]
    assert keys.take() == ["f8"]
    keys.button_down("f2")
    assert keys.take() == ["f2", "u"]
    assert keys.take() == []
