"""The viewer shell's frame loop, run offscreen as a tool runs in it: key replay, the fixed clock,
the frame phases and their stats, the overlay and message line, the screenshot of the last frame."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

pytestmark = pytest.mark.gl

SCRIPT = textwrap.dedent(
    """
    import json, sys
    from pathlib import Path
    from dynfx.viewer.shell import Tool, ViewerOptions, run_tool

    class Probe(Tool):
        title = "probe"
        stats_key = "q"
        def __init__(self):
            self.keys, self.times, self.overlay, self.messages = [], [], [], []
        def setup(self, app):
            from panda3d.core import CardMaker
            self.app = app
            cm = CardMaker("red")
            cm.setFrame(-1, 1, -1, 1)
            card = app.render.attachNewNode(cm.generate())
            card.setColor(1, 0, 0, 1)
            card.setPos(0, 6, 0)
            app.camera.setPos(0, 0, 0)
        def on_key(self, key):
            self.keys.append(key)
            if key == "m":
                self.app.message("hello")
        def simulate(self, t, dt):
            self.times.append((t, dt))
        def sync(self):
            self.overlay.append(self.app.stats_visible)
            self.messages.append(self.app.hud.message)
        def hud_lines(self):
            return [f"keys: {len(self.keys)}"]
        def counts(self):
            return {"cards": 1, "triangles": 2}
        def on_exit(self):
            Path(sys.argv[1]).write_text(json.dumps(
                {"keys": self.keys, "times": self.times, "overlay": self.overlay,
                 "messages": self.messages, "lines": self.app.hud.lines,
                 "overlay_text": self.app.hud.overlay}))

    opts = ViewerOptions(offscreen=True, frames=int(sys.argv[2]), screenshot=Path(sys.argv[3]),
                         keys=tuple(sys.argv[4].split()), stats=Path(sys.argv[5]), frame_rate=20.0,
                         size=(160, 120))
    sys.exit(run_tool(Probe(), opts))
    """
)


def run_probe(tmp_path: Path, frames: int, keys: str) -> tuple[dict, dict, Path]:
    out, shot, stats = tmp_path / "probe.json", tmp_path / "shot.png", tmp_path / "stats.json"
    r = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(out), str(frames), str(shot), keys, str(stats)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr
    return json.loads(out.read_text()), json.loads(stats.read_text()), shot


def png_pixels(path: Path):
    from panda3d.core import PNMImage

    img = PNMImage()
    assert img.read(str(path))
    return img


def test_offscreen_run_replays_keys_one_per_frame_on_a_fixed_clock(tmp_path: Path) -> None:
    probe, stats, shot = run_probe(tmp_path, frames=6, keys="a + f1 q")
    assert probe["keys"] == ["a", "+", "f1", "q"]
    # fixed clock: 1/20 s per frame, simulated time is frame count / frame rate
    assert [round(dt, 9) for _, dt in probe["times"]] == [0.05] * 6
    assert probe["times"][-1][0] == pytest.approx(0.3)
    # "q" (the probe's stats key) was pressed on frame 4: the overlay is on from then
    assert probe["overlay"] == [False, False, False, True, True, True]
    text = probe["overlay_text"]
    assert "frames/s" in text and "cull+draw" in text and "cards: 1" in text
    assert len(stats["frames"]) == 6
    frame = stats["frames"][-1]
    for phase in ("network", "input", "simulate", "sync", "draw"):
        assert frame[f"{phase}_ms"] >= 0.0
    assert frame["counts"] == {"cards": 1, "triangles": 2}
    assert "llvmpipe" in stats["renderer"] or stats["renderer"]
    img = png_pixels(shot)
    assert (img.getXSize(), img.getYSize()) == (160, 120)
    r, g, b = img.getXel(80, 60)
    assert r > 0.9 and g < 0.1 and b < 0.1, "the red card in front of the eye is drawn"
    r, g, b = img.getXel(2, 118)
    assert b > r, "the sky background surrounds it"


def test_escape_ends_the_run_before_frames_are_done(tmp_path: Path) -> None:
    probe, stats, _ = run_probe(tmp_path, frames=50, keys="m escape")
    assert probe["keys"] == ["m", "escape"]
    assert len(stats["frames"]) == 2
    assert probe["messages"] == ["hello", "hello"]
    assert probe["lines"] == "keys: 2"
