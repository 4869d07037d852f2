"""Text on screen: the tool's parameter lines (top left, always on), the statistics overlay (top right,
toggled by the tool's stats key) and a transient message line (bottom centre).

:func:`overlay_lines` writes the overlay from frame statistics (no Panda3D); :class:`Hud` holds the
three text nodes and only sets a text when it changed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any


def overlay_lines(
    fps: float, last: Mapping[str, Any] | None, counts: Mapping[str, int]
) -> list[str]:
    """The statistics overlay: frames/s, the last frame's time and phase split, then the counts."""
    lines = [f"{fps:6.1f} frames/s"]
    if last is not None:
        lines.append(f"{last['frame_ms']:6.1f} ms/frame")
        lines.append(
            "sim {simulate_ms:.1f}  sync {sync_ms:.1f}  cull+draw {draw_ms:.1f} ms".format(**last)
        )
        lines.append("net {network_ms:.1f}  input {input_ms:.1f} ms".format(**last))
    for name, value in counts.items():
        lines.append(f"{name}: {value:,}")
    return lines


def _text_node(name: str, align: int, pos: tuple[float, float], parent: Any) -> Any:
    from panda3d.core import TextNode

    node = TextNode(name)
    node.setAlign(align)
    node.setTextColor(1, 1, 1, 1)
    node.setShadow(0.06, 0.06)
    node.setShadowColor(0, 0, 0, 1)
    node.setCardColor(0, 0, 0, 0.45)
    node.setCardAsMargin(0.3, 0.3, 0.2, 0.2)
    np_ = parent.attachNewNode(node)
    np_.setScale(0.045)
    np_.setPos(pos[0], 0, pos[1])
    np_.setBin("fixed", 100)
    np_.setDepthTest(False)
    np_.setDepthWrite(False)
    return node


class Hud:
    """The three text nodes, under ShowBase's ``a2dTopLeft``, ``a2dTopRight`` and
    ``a2dBottomCenter`` (any NodePaths will do)."""

    def __init__(self, top_left: Any, top_right: Any, bottom_centre: Any) -> None:
        from panda3d.core import TextNode

        self._lines = _text_node("dynfx-hud", TextNode.ALeft, (0.04, -0.07), top_left)
        self._overlay = _text_node("dynfx-stats", TextNode.ARight, (-0.04, -0.07), top_right)
        self._message = _text_node("dynfx-message", TextNode.ACenter, (0.0, 0.1), bottom_centre)
        self._message.setTextColor(1, 1, 0.4, 1)
        self._lines_text = ""
        self._overlay_text = ""
        self._message_until = 0.0

    @property
    def lines(self) -> str:
        """The parameter lines on screen now."""
        return self._lines_text

    @property
    def overlay(self) -> str:
        """The statistics overlay on screen now ("" when hidden)."""
        return self._overlay_text

    @property
    def message(self) -> str:
        """The message line on screen now ("" when none)."""
        return str(self._message.getText())

    def set_lines(self, lines: Sequence[str]) -> None:
        text = "\n".join(lines)
        if text != self._lines_text:
            self._lines.setText(text)
            self._lines_text = text

    def set_overlay(self, lines: Sequence[str] | None) -> None:
        """Show the overlay's ``lines``; None hides it."""
        text = "\n".join(lines or ())
        if text != self._overlay_text:
            self._overlay.setText(text)
            self._overlay_text = text

    def show_message(self, text: str, until: float) -> None:
        """Show ``text`` on the message line until the (simulated) time ``until``."""
        self._message.setText(text)
        self._message_until = until

    def expire_message(self, now: float) -> None:
        """Clear the message line once its time is up."""
        if self._message_until and now >= self._message_until:
            self._message.setText("")
            self._message_until = 0.0
