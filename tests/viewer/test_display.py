"""The Panda3D configuration a run's options give: a window, or an offscreen buffer."""

from __future__ import annotations

import pytest

from dynfx.viewer.display import has_display, prc_lines
from dynfx.viewer.options import ViewerOptions


def test_a_window_run_names_its_title_and_size() -> None:
    lines = prc_lines(ViewerOptions(size=(320, 200)), "dynfx probe", display=True)
    assert "window-title dynfx probe" in lines and "win-size 320 200" in lines
    assert not any(line.startswith("window-type") for line in lines)


def test_offscreen_without_a_display_uses_headless_gl() -> None:
    lines = prc_lines(ViewerOptions(offscreen=True), "t", display=False)
    assert {"window-type offscreen", "load-display p3headlessgl"} <= set(lines)
    assert "gl-finish true" not in lines, "nobody measures: Mesa may skip unread frames"


def test_offscreen_with_a_display_keeps_the_display() -> None:
    lines = prc_lines(ViewerOptions(offscreen=True), "t", display=True)
    assert "window-type offscreen" in lines and "load-display p3headlessgl" not in lines


@pytest.mark.parametrize("options", [{"stats": "s.json"}, {"finish_frames": True}])
def test_measured_offscreen_runs_finish_every_frame(options: dict[str, object]) -> None:
    lines = prc_lines(ViewerOptions(offscreen=True, **options), "t", display=False)  # type: ignore[arg-type]
    assert "gl-finish true" in lines


def test_has_display_reads_the_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert not has_display()
    monkeypatch.setenv("WAYLAND_DISPLAY", "wayland-0")
    assert has_display()
