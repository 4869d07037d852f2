"""Key presses: Panda3D's button events translated to the tools' key names, and the keys of a frame.

A tool receives one name per key press, Panda3D's own (``a``, ``+``, ``f1``, ``escape``,
``page_up``, ``mouse1``) with these translations:

- printable keys come from the keystroke event, so ``shift`` + ``=`` is the one key ``+`` and
  letters are lower case; the button events of printable keys (``=``, ``shift-=``) are dropped;
- modifiers alone (``shift``, ``lcontrol`` ...) are not key presses;
- the release of a mouse button, an arrow or a page key is a key too (``mouse1-up``,
  ``arrow_up-up``), for tools that act while it is held.

:class:`KeyInput` collects them between frames and adds one replayed key (``--keys``) per frame.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterable
from typing import Any

MODIFIERS = frozenset(
    {"shift", "control", "alt", "meta", "lshift", "rshift", "lcontrol", "rcontrol", "lalt", "ralt"}
)


def _printable(char: str) -> bool:
    return len(char) == 1 and char.isprintable() and char != " "


def key_from_button_down(name: str) -> str | None:
    """The key a button-down event names, or None (a modifier alone, or a printable key, which
    comes through :func:`key_from_keystroke` instead; ``shift-=`` is the keystroke ``+``)."""
    base_name = name.rsplit("-", 1)[-1] if "-" in name[1:] else name
    if name in MODIFIERS or _printable(base_name):
        return None
    return name


def key_from_button_up(name: str) -> str | None:
    """``NAME-up`` for the release of a mouse button, an arrow or a page key; None otherwise."""
    held = name.startswith(("mouse", "arrow")) or name in ("page_up", "page_down")
    return f"{name}-up" if held else None


def key_from_keystroke(char: str) -> str | None:
    """A typed printable character as a key (letters in lower case), or None."""
    if not _printable(char):
        return None
    return char.lower() if char.isalpha() else char


class KeyInput:
    """The keys each frame delivers: those pressed (or sent) since the last frame, then the next
    replayed key, one per frame."""

    def __init__(self, replay: Iterable[str] = ()) -> None:
        self._pending: list[str] = []
        self._replay = deque(replay)

    def listen(self, base: Any) -> None:
        """Receive ShowBase's button events (nothing to do when it has no keyboard: offscreen)."""
        if not base.buttonThrowers:
            return
        thrower = base.buttonThrowers[0].node()
        thrower.setButtonDownEvent("dynfx-button-down")
        thrower.setButtonUpEvent("dynfx-button-up")
        thrower.setKeystrokeEvent("dynfx-keystroke")
        base.accept("dynfx-button-down", self.button_down)
        base.accept("dynfx-button-up", self.button_up)
        base.accept("dynfx-keystroke", self.keystroke)

    def button_down(self, name: str) -> None:
        self._add(key_from_button_down(name))

    def button_up(self, name: str) -> None:
        self._add(key_from_button_up(name))

    def keystroke(self, char: str) -> None:
        self._add(key_from_keystroke(char))

    def send(self, key: str) -> None:
        """Queue ``key`` as if it had been pressed (a tool's mouse panel uses this)."""
        self._pending.append(key)

    def _add(self, key: str | None) -> None:
        if key is not None:
            self._pending.append(key)

    def take(self) -> list[str]:
        """This frame's keys, in order; the queue starts empty again."""
        keys, self._pending = self._pending, []
        if self._replay:
            keys.append(self._replay.popleft())
        return keys


def is_down(base: Any, key: str) -> bool:
    """Whether ``key`` (a Panda3D button name) is held down now (windowed runs)."""
    from panda3d.core import ButtonHandle, KeyboardButton, MouseButton

    watcher = base.mouseWatcherNode
    if watcher is None:
        return False
    if key.startswith("mouse") and key[5:].isdigit():
        handle = MouseButton.button(int(key[5:]) - 1)
    else:
        handle = KeyboardButton.asciiKey(key) if len(key) == 1 else ButtonHandle(key)
    return bool(watcher.isButtonDown(handle))


def mouse_xy(base: Any) -> tuple[float, float] | None:
    """The mouse position in -1..1 window coordinates, or None (offscreen, outside the window)."""
    watcher = base.mouseWatcherNode
    if watcher is None or not watcher.hasMouse():
        return None
    m = watcher.getMouse()
    return float(m.x), float(m.y)
