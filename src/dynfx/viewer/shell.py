"""The viewer shell every graphical dynfx tool runs in: :class:`ViewerApp` and its frame loop.

A tool is a :class:`~dynfx.viewer.tool.Tool` subclass; the shell owns the Panda3D window (or
offscreen buffer), the frame loop and everything the command-line contract promises for every
graphical tool (:mod:`dynfx.viewer.options`):

- a fixed clock offscreen: each frame advances simulated time by ``1 / --frame-rate`` seconds, so the
  same command gives the same pictures; a windowed run follows the wall clock;
- the frame phases of the architecture, each timed (:mod:`dynfx.viewer.frame_stats`):
  network -> input -> simulate -> sync -> draw;
- key presses translated and replayed one per frame (:mod:`dynfx.viewer.keys`), the parameter
  lines, the statistics overlay and the message line (:mod:`dynfx.viewer.hud`), screenshots
  (:mod:`dynfx.viewer.screenshots`) and the window or offscreen buffer (:mod:`dynfx.viewer.display`).

The names the tools and commands use are all importable from here.
"""

from __future__ import annotations

import gc
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dynfx.errors import UserError
from dynfx.viewer.display import configure_panda, has_display
from dynfx.viewer.frame_stats import FrameStats, stats_document
from dynfx.viewer.hud import Hud, overlay_lines
from dynfx.viewer.keys import KeyInput, is_down, mouse_xy
from dynfx.viewer.options import ViewerOptions, add_viewer_arguments, options_from_args
from dynfx.viewer.screenshots import Screenshots
from dynfx.viewer.tool import Tool

if TYPE_CHECKING:  # pragma: no cover - typing only
    from direct.showbase.ShowBase import ShowBase
    from panda3d.core import NodePath

__all__ = [
    "Tool",
    "ViewerApp",
    "ViewerOptions",
    "add_viewer_arguments",
    "has_display",
    "options_from_args",
    "run_tool",
]


class ViewerApp:
    """Runs one :class:`Tool`: owns ShowBase, the frame loop, the overlay, screenshots and stats."""

    def __init__(self, tool: Tool, options: ViewerOptions) -> None:
        if not options.offscreen and not has_display():
            raise UserError("no display found (DISPLAY is not set): run with --offscreen")
        self.tool = tool
        self.options = options
        configure_panda(options, tool.title)
        from direct.showbase.ShowBase import ShowBase

        self.base: ShowBase = ShowBase()
        if self.base.win is None:
            raise UserError(
                "could not open an OpenGL window or offscreen buffer (is Mesa installed?)"
            )
        self.base.disableMouse()
        self.base.setBackgroundColor(0.53, 0.70, 0.92, 1.0)
        self.render: NodePath = self.base.render
        self.camera: NodePath = self.base.camera
        self.aspect2d: NodePath = self.base.aspect2d
        self.stats = FrameStats()
        self.t = 0.0
        self.frame = 0  # frames drawn so far
        self._running = True
        self._keys = KeyInput(options.keys)
        self._show_stats = False
        self._draw_start = 0.0
        self._frame_wall_start = time.perf_counter()
        self._frame_cpu_start = time.process_time()
        self._last_wall = time.perf_counter()
        self._phase: dict[str, float] = {}
        self._screenshots = Screenshots()
        base = self.base
        self.hud = Hud(base.a2dTopLeft, base.a2dTopRight, base.a2dBottomCenter)
        self._keys.listen(base)

    # ----- text on screen -------------------------------------------------------------------
    def message(self, text: str, seconds: float = 3.0) -> None:
        """Show a transient message line at the bottom of the screen."""
        self.hud.show_message(text, self.t + seconds)

    def set_stats_visible(self, visible: bool) -> None:
        self._show_stats = visible
        if not visible:
            self.hud.set_overlay(None)

    @property
    def stats_visible(self) -> bool:
        return self._show_stats

    # ----- input ----------------------------------------------------------------------------
    def is_down(self, key: str) -> bool:
        """Whether ``key`` (a Panda3D button name) is held down now (windowed runs)."""
        return is_down(self.base, key)

    def mouse_xy(self) -> tuple[float, float] | None:
        """The mouse position in -1..1 window coordinates, or None (offscreen, outside the window)."""
        return mouse_xy(self.base)

    def send_key(self, key: str) -> None:
        """Queue a key press as if the user had pressed it (the mouse panel uses this)."""
        self._keys.send(key)

    # ----- the frame ------------------------------------------------------------------------
    def quit(self) -> None:
        self._running = False

    def screenshot(self, path: Path | str, wait: bool = True) -> Path:
        """Save the last rendered frame as PNG (parent folders are made).

        ``wait=False`` copies the frame now and encodes the PNG on a background thread, so that a
        tool photographing a live exercise does not stall its frame; the run waits for every such
        file before it ends. In a tool's phases "the last rendered frame" is the previous one:
        frame ``app.frame - 1``.
        """
        return self._screenshots.save(self.base.win, path, wait)

    def renderer(self) -> str | None:
        """The OpenGL renderer and version that draw (``llvmpipe ...``), or None."""
        gsg = self.base.win.getGsg()
        return f"{gsg.getDriverRenderer()} {gsg.getDriverVersion()}" if gsg else None

    def _frame_task(self, task: Any) -> int:
        from direct.task import Task

        opts = self.options
        now = time.perf_counter()
        if opts.offscreen:
            dt = 1.0 / opts.frame_rate
        else:
            dt = min(max(now - self._last_wall, 1e-4), 0.25)
        self._last_wall = now
        phase: dict[str, float] = {}

        def timed(name: str, fn: Callable[[], None]) -> None:
            t0 = time.perf_counter()
            fn()
            phase[name] = (time.perf_counter() - t0) * 1000.0

        timed("network", lambda: self.tool.network(self.t))
        timed("input", self._deliver_keys)
        self.t += dt
        timed("simulate", lambda: self.tool.simulate(self.t, dt))
        timed("sync", self._sync)
        self._phase = phase
        return int(Task.cont)

    def _deliver_keys(self) -> None:
        for key in self._keys.take():
            if key == self.tool.stats_key:
                self.set_stats_visible(not self._show_stats)
            self.tool.on_key(key)
            if key == "escape":
                self.quit()

    def _sync(self) -> None:
        self.tool.sync()
        self.hud.set_lines(self.tool.hud_lines())
        self.hud.expire_message(self.t)
        if self._show_stats:
            self.hud.set_overlay(
                overlay_lines(self.stats.fps(), self.stats.last, self.tool.counts())
            )

    def _before_draw(self, task: Any) -> int:
        from direct.task import Task

        self._draw_start = time.perf_counter()
        return int(Task.cont)

    def _after_draw(self, task: Any) -> int:
        from direct.task import Task

        end = time.perf_counter()
        phase = dict(self._phase)
        phase["draw"] = (end - self._draw_start) * 1000.0
        frame_ms = (end - self._frame_wall_start) * 1000.0 if self.frame else sum(phase.values())
        self._frame_wall_start = end
        cpu = time.process_time()
        cpu_ms = (cpu - self._frame_cpu_start) * 1000.0
        self._frame_cpu_start = cpu
        self.stats.record(self.frame, self.t, frame_ms, phase, self.tool.counts(), cpu_ms)
        self.frame += 1
        if self.options.frames is not None and self.frame >= self.options.frames:
            self.quit()
        return int(Task.cont)

    def run(self) -> int:
        """Run frames until ``--frames`` is reached, ``escape`` is pressed or the tool quits."""
        self.tool.setup(self)
        settle_garbage()
        tm = self.base.taskMgr
        # ShowBase's igLoop (sort 50) culls and draws; our phases run after the event manager.
        tm.add(self._frame_task, "dynfx-frame", sort=10)
        tm.add(self._before_draw, "dynfx-before-draw", sort=49)
        tm.add(self._after_draw, "dynfx-after-draw", sort=51)
        self._frame_wall_start = time.perf_counter()
        self._frame_cpu_start = time.process_time()
        try:
            while self._running:
                tm.step()
            if self.options.screenshot is not None:
                self.screenshot(self.options.screenshot)
            self._screenshots.join()
            if self.options.stats is not None:
                self.write_stats(self.options.stats)
            self.tool.on_exit()
        finally:
            gc.unfreeze()  # what the run leaves is garbage like any other again
            self.base.destroy()
        return 0

    def write_stats(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        o = self.options
        doc = stats_document(
            self.tool.title, o.offscreen, o.size, o.frame_rate, self.renderer(), self.stats
        )
        path.write_text(json.dumps(doc, indent=1))


def settle_garbage() -> None:
    """Collect what set-up left and freeze the rest: Python's full collection then walks only
    what the frames made since, not every object of Panda3D, the models and the tool (a 40-90 ms
    pause in the middle of a frame otherwise, every few seconds of a busy view)."""
    gc.collect()
    gc.freeze()


def run_tool(tool: Tool, options: ViewerOptions) -> int:
    """Run ``tool`` in a new viewer; returns the exit status."""
    return ViewerApp(tool, options).run()
