"""Text on screen: the parameter lines, the statistics overlay and the transient message line."""

from __future__ import annotations

import pytest

from dynfx.viewer.hud import overlay_lines

LAST = {
    "frame_ms": 25.0,
    "network_ms": 0.5,
    "input_ms": 0.1,
    "simulate_ms": 4.0,
    "sync_ms": 2.0,
    "draw_ms": 18.4,
}


def test_the_overlay_shows_the_rate_the_phases_and_the_counts() -> None:
    assert overlay_lines(40.0, LAST, {"puffs": 2000, "triangles": 4000}) == [
        "  40.0 frames/s",
        "  25.0 ms/frame",
        "sim 4.0  sync 2.0  cull+draw 18.4 ms",
        "net 0.5  input 0.1 ms",
        "puffs: 2,000",
        "triangles: 4,000",
    ]


def test_the_overlay_before_the_first_frame() -> None:
    assert overlay_lines(0.0, None, {}) == ["   0.0 frames/s"]


def test_hud_texts_and_the_message_that_expires() -> None:
    pytest.importorskip("panda3d")
    from panda3d.core import NodePath

    from dynfx.viewer.hud import Hud

    hud = Hud(NodePath("top-left"), NodePath("top-right"), NodePath("bottom"))
    hud.set_lines(["dynfx", "keys: 1"])
    assert hud.lines == "dynfx\nkeys: 1"
    hud.set_overlay(overlay_lines(40.0, LAST, {}))
    assert hud.overlay.startswith("  40.0 frames/s")
    hud.set_overlay(None)
    assert hud.overlay == ""
    hud.show_message("hit tank at 12.0 m", until=3.0)
    hud.expire_message(2.9)
    assert hud.message == "hit tank at 12.0 m"
    hud.expire_message(3.0)
    assert hud.message == ""
