"""The viewer shell every graphical dynfx tool runs in.

A tool is a :class:`Tool` subclass; the shell owns the Panda3D window (or offscreen buffer), the frame
loop and everything the command-line contract promises for every graphical tool:

- ``--offscreen`` renders into an offscreen buffer (``p3headlessgl`` on Mesa llvmpipe when there is no
  display), ``--frames N`` stops after N frames, ``--screenshot PATH`` saves the last frame as PNG,
  ``--keys "K1 K2 ..."`` replays key presses one per frame, ``--stats PATH`` writes per-frame timings.
- A fixed clock offscreen: each frame advances simulated time by ``1 / --frame-rate`` seconds, so the
  same command gives the same pictures; a windowed run follows the wall clock.
- Honest timings: offscreen, Mesa only rasterises a frame that something waits for, so when timings
  are kept (``--stats``, or a tool's report) every frame is finished before the next (``gl-finish``)
  and "draw" is the real cost of drawing it.
- The frame phases of the architecture, each timed: network -> input -> simulate -> sync -> draw
  (Panda3D culls and draws in one ``renderFrame`` call in its single-threaded pipeline, so "draw" here is
  cull + draw together).
- A statistics overlay (frames/s, frame time, the phase split, the tool's object and triangle counts)
  toggled by the tool's ``stats_key`` (the thesis: ``q`` in the modeler, ``f1`` elsewhere), the tool's
  parameter lines (always on screen) and a transient message line.

Drawing never changes simulation state: tools copy their arrays to the scene in :meth:`Tool.sync`.
"""

from __future__ import annotations

import argparse
import json
import os
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from dynfx.errors import UserError

if TYPE_CHECKING:  # pragma: no cover - typing only
    from direct.showbase.ShowBase import ShowBase
    from panda3d.core import NodePath

PHASES = ("network", "input", "simulate", "sync", "draw")
MODIFIERS = frozenset(
    {"shift", "control", "alt", "meta", "lshift", "rshift", "lcontrol", "rcontrol", "lalt", "ralt"}
)


@dataclass(frozen=True)
class ViewerOptions:
    """The shared options of every graphical tool (validated)."""

    offscreen: bool = False
    frames: int | None = None
    screenshot: Path | None = None
    keys: tuple[str, ...] = ()
    stats: Path | None = None
    frame_rate: float = 30.0
    size: tuple[int, int] = (1280, 720)
    finish_frames: bool = False  # wait for every frame to be drawn (honest offscreen timings)

    @property
    def measures(self) -> bool:
        """Whether frame timings are kept for someone (``--stats`` or a report) and must be real."""
        return self.stats is not None or self.finish_frames

    def __post_init__(self) -> None:
        if self.frames is not None and self.frames < 1:
            raise UserError(f"--frames must be a positive whole number, got {self.frames}")
        if not self.frame_rate > 0:
            raise UserError(f"--frame-rate must be positive, got {self.frame_rate}")
        w, h = self.size
        if not (16 <= w <= 8192 and 16 <= h <= 8192):
            raise UserError(f"--size must be WxH with each side 16..8192, got {w}x{h}")


def _parse_size(text: str) -> tuple[int, int]:
    try:
        w, h = text.lower().split("x")
        return int(w), int(h)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WxH such as 1280x720, got {text!r}") from None


def add_viewer_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the shared options of every graphical tool to ``parser``."""
    g = parser.add_argument_group("viewer")
    g.add_argument(
        "--offscreen", action="store_true", help="render without a window (tests, CI, reports)"
    )
    g.add_argument("--frames", type=int, metavar="N", help="stop after N frames")
    g.add_argument("--screenshot", type=Path, metavar="PATH", help="save the last frame as PNG")
    g.add_argument(
        "--keys",
        default="",
        metavar='"K1 K2 ..."',
        help="replay key presses in order, one per frame (Panda3D names: a, +, f1, escape, arrow_up ...)",
    )
    g.add_argument("--stats", type=Path, metavar="PATH", help="write per-frame timings as JSON")
    g.add_argument(
        "--frame-rate",
        type=float,
        default=30.0,
        metavar="HZ",
        help="offscreen runs advance simulated time by 1/HZ per frame (default 30)",
    )
    g.add_argument(
        "--size", type=_parse_size, default=(1280, 720), metavar="WxH", help="window size"
    )


def options_from_args(args: argparse.Namespace) -> ViewerOptions:
    """Build validated :class:`ViewerOptions` from parsed arguments."""
    return ViewerOptions(
        offscreen=bool(args.offscreen),
        frames=args.frames,
        screenshot=args.screenshot,
        keys=tuple(str(args.keys).split()),
        stats=args.stats,
        frame_rate=float(args.frame_rate),
        size=tuple(args.size),
    )


class Tool:
    """A graphical tool. Override what you need; every method has a harmless default."""

    title: str = "dynfx"
    stats_key: str = "f1"

    def setup(self, app: ViewerApp) -> None:
        """Build the scene under ``app.render`` / ``app.aspect2d``."""

    def on_key(self, key: str) -> None:
        """A key press, by Panda3D's name (``a``, ``+``, ``f1``, ``escape``, ``mouse1``, ``mouse1-up``)."""

    def network(self, now: float) -> None:
        """Phase 1: move datagrams in and out."""

    def simulate(self, t: float, dt: float) -> None:
        """Phase 3: advance the simulation by ``dt`` to time ``t``."""

    def sync(self) -> None:
        """Phase 4: copy state arrays to scene nodes / GPU buffers."""

    def hud_lines(self) -> list[str]:
        """Parameter lines shown at all times (top left)."""
        return []

    def counts(self) -> dict[str, int]:
        """Object and triangle counts for the statistics overlay."""
        return {}

    def on_exit(self) -> None:
        """Called once when the run ends (after the screenshot)."""


@dataclass
class FrameStats:
    """Per-frame timings, in milliseconds, for ``--stats`` and the overlay."""

    frames: list[dict[str, Any]] = field(default_factory=list)
    recent: deque[float] = field(default_factory=lambda: deque(maxlen=30))

    def add(self, record: dict[str, Any]) -> None:
        self.frames.append(record)
        self.recent.append(record["frame_ms"])

    def fps(self) -> float:
        if not self.recent:
            return 0.0
        mean = sum(self.recent) / len(self.recent)
        return 1000.0 / mean if mean > 0 else 0.0

    def summary(self) -> dict[str, float]:
        # the first frames include shader compilation and texture upload: report them apart
        steady = self.frames[min(5, len(self.frames) - 1) :] if self.frames else []
        times = sorted(f["frame_ms"] for f in steady)
        if not times:
            return {}
        mean = sum(times) / len(times)
        return {
            "frames": float(len(self.frames)),
            "mean_frame_ms": mean,
            "median_frame_ms": times[len(times) // 2],
            "p95_frame_ms": times[min(len(times) - 1, int(0.95 * len(times)))],
            "worst_frame_ms": times[-1],
            "mean_fps": 1000.0 / mean if mean > 0 else 0.0,
            "worst_fps": 1000.0 / times[-1] if times[-1] > 0 else 0.0,
            **{f"mean_{p}_ms": sum(f[f"{p}_ms"] for f in steady) / len(steady) for p in PHASES},
        }


def has_display() -> bool:
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _configure_panda(options: ViewerOptions, title: str) -> None:
    from panda3d.core import loadPrcFileData

    w, h = options.size
    lines = [
        f"window-title {title}",
        f"win-size {w} {h}",
        "audio-library-name null",
        "notify-level warning",
        "notify-level-device fatal",  # no /dev/input in containers: not an error for us
        "notify-level-display error",
        "default-directnotify-level warning",
        "textures-power-2 none",
        "framebuffer-alpha false",
    ]
    if options.offscreen:
        lines += ["window-type offscreen", "sync-video false"]
        if options.measures:
            # Mesa draws an offscreen frame only when something reads it back or waits for it: a
            # frame nobody looks at is cleared by the next one undrawn, and its time would be a lie
            lines.append("gl-finish true")
        if not has_display():
            lines += ["load-display p3headlessgl", "aux-display p3headlessgl"]
    loadPrcFileData("dynfx-viewer", "\n".join(lines))


class ViewerApp:
    """Runs one :class:`Tool`: owns ShowBase, the frame loop, the overlay, screenshots and stats."""

    def __init__(self, tool: Tool, options: ViewerOptions) -> None:
        if not options.offscreen and not has_display():
            raise UserError("no display found (DISPLAY is not set): run with --offscreen")
        self.tool = tool
        self.options = options
        _configure_panda(options, tool.title)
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
        self.frame = 0
        self._running = True
        self._pending: list[str] = []
        self._replay = deque(options.keys)
        self._message_until = 0.0
        self._show_stats = False
        self._draw_start = 0.0
        self._frame_wall_start = time.perf_counter()
        self._hud_text = ""
        self._overlay_text = ""
        self._last_wall = time.perf_counter()
        self._phase: dict[str, float] = {}
        self._writers: list[threading.Thread] = []
        self._failed_writes: list[Path] = []
        self._make_text()
        self._listen_keys()

    # ----- text on screen -------------------------------------------------------------------
    def _make_text(self) -> None:
        from panda3d.core import TextNode

        def text(name: str, align: int, pos: tuple[float, float], parent: NodePath) -> TextNode:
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

        base = self.base
        self._hud = text("dynfx-hud", TextNode.ALeft, (0.04, -0.07), base.a2dTopLeft)
        self._overlay = text("dynfx-stats", TextNode.ARight, (-0.04, -0.07), base.a2dTopRight)
        self._message = text("dynfx-message", TextNode.ACenter, (0.0, 0.1), base.a2dBottomCenter)
        self._message.setTextColor(1, 1, 0.4, 1)

    def message(self, text: str, seconds: float = 3.0) -> None:
        """Show a transient message line at the bottom of the screen."""
        self._message.setText(text)
        self._message_until = self.t + seconds

    def set_stats_visible(self, visible: bool) -> None:
        self._show_stats = visible
        if not visible:
            self._overlay.setText("")
            self._overlay_text = ""

    @property
    def stats_visible(self) -> bool:
        return self._show_stats

    # ----- input ----------------------------------------------------------------------------
    def _listen_keys(self) -> None:
        if not self.base.buttonThrowers:
            return
        thrower = self.base.buttonThrowers[0].node()
        thrower.setButtonDownEvent("dynfx-button-down")
        thrower.setButtonUpEvent("dynfx-button-up")
        thrower.setKeystrokeEvent("dynfx-keystroke")
        self.base.accept("dynfx-button-down", self._on_button_down)
        self.base.accept("dynfx-button-up", self._on_button_up)
        self.base.accept("dynfx-keystroke", self._on_keystroke)

    def _on_button_down(self, name: str) -> None:
        # printable keys come through the keystroke event (so shift+= gives "+"); others by name.
        # Modifiers alone are not key presses, and "shift-=" is the keystroke "+" again.
        base_name = name.rsplit("-", 1)[-1] if "-" in name[1:] else name
        if name in MODIFIERS or (
            len(base_name) == 1 and base_name.isprintable() and base_name != " "
        ):
            return
        self._pending.append(name)

    def _on_button_up(self, name: str) -> None:
        if name.startswith("mouse") or name.startswith("arrow") or name in ("page_up", "page_down"):
            self._pending.append(f"{name}-up")

    def _on_keystroke(self, char: str) -> None:
        if len(char) == 1 and char.isprintable() and char != " ":
            self._pending.append(char.lower() if char.isalpha() else char)

    def is_down(self, key: str) -> bool:
        """Whether ``key`` (a Panda3D button name) is held down now (windowed runs)."""
        from panda3d.core import ButtonHandle, KeyboardButton, MouseButton

        watcher = self.base.mouseWatcherNode
        if watcher is None:
            return False
        if key.startswith("mouse") and key[5:].isdigit():
            handle = MouseButton.button(int(key[5:]) - 1)
        else:
            handle = KeyboardButton.asciiKey(key) if len(key) == 1 else ButtonHandle(key)
        return bool(watcher.isButtonDown(handle))

    def mouse_xy(self) -> tuple[float, float] | None:
        """The mouse position in -1..1 window coordinates, or None (offscreen, outside the window)."""
        watcher = self.base.mouseWatcherNode
        if watcher is None or not watcher.hasMouse():
            return None
        m = watcher.getMouse()
        return float(m.x), float(m.y)

    def send_key(self, key: str) -> None:
        """Queue a key press as if the user had pressed it (the mouse panel uses this)."""
        self._pending.append(key)

    # ----- the frame ------------------------------------------------------------------------
    def quit(self) -> None:
        self._running = False

    def screenshot(self, path: Path | str, wait: bool = True) -> Path:
        """Save the last rendered frame as PNG (parent folders are made).

        ``wait=False`` copies the frame now and encodes the PNG on a background thread, so that a
        tool photographing a live exercise does not stall its frame; the run waits for every such
        file before it ends.
        """
        from panda3d.core import Filename, PNMImage

        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tex = self.base.win.getScreenshot()
        image = PNMImage()
        if tex is None or not tex.store(image):
            raise UserError(f"could not read the frame for screenshot {path}")
        name = Filename.fromOsSpecific(str(path.resolve()))

        def write() -> None:
            if not image.write(name):
                self._failed_writes.append(path)

        if wait:
            write()
            if self._failed_writes:
                raise UserError(f"could not write screenshot {path}")
        else:
            thread = threading.Thread(target=write, name=f"screenshot {path.name}")
            thread.start()
            self._writers.append(thread)
        return path

    def _join_writers(self) -> None:
        for thread in self._writers:
            thread.join()
        self._writers.clear()
        if self._failed_writes:
            raise UserError(f"could not write screenshot {self._failed_writes[0]}")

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
        keys = self._pending
        self._pending = []
        if self._replay:
            keys.append(self._replay.popleft())
        for key in keys:
            if key == self.tool.stats_key:
                self.set_stats_visible(not self._show_stats)
            self.tool.on_key(key)
            if key == "escape":
                self.quit()

    def _sync(self) -> None:
        self.tool.sync()
        hud = "\n".join(self.tool.hud_lines())
        if hud != self._hud_text:
            self._hud.setText(hud)
            self._hud_text = hud
        if self._message_until and self.t >= self._message_until:
            self._message.setText("")
            self._message_until = 0.0
        if self._show_stats:
            self._update_overlay()

    def _update_overlay(self) -> None:
        last = self.stats.frames[-1] if self.stats.frames else None
        lines = [f"{self.stats.fps():6.1f} frames/s"]
        if last is not None:
            lines.append(f"{last['frame_ms']:6.1f} ms/frame")
            lines.append(
                "sim {simulate_ms:.1f}  sync {sync_ms:.1f}  cull+draw {draw_ms:.1f} ms".format(
                    **last
                )
            )
            lines.append("net {network_ms:.1f}  input {input_ms:.1f} ms".format(**last))
        for name, value in self.tool.counts().items():
            lines.append(f"{name}: {value:,}")
        text = "\n".join(lines)
        if text != self._overlay_text:
            self._overlay.setText(text)
            self._overlay_text = text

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
        record: dict[str, Any] = {"frame": self.frame, "t": round(self.t, 9), "frame_ms": frame_ms}
        record.update({f"{k}_ms": phase.get(k, 0.0) for k in PHASES})
        record["counts"] = self.tool.counts()
        self.stats.add(record)
        self.frame += 1
        if self.options.frames is not None and self.frame >= self.options.frames:
            self.quit()
        return int(Task.cont)

    def run(self) -> int:
        """Run frames until ``--frames`` is reached, ``escape`` is pressed or the tool quits."""
        self.tool.setup(self)
        tm = self.base.taskMgr
        # ShowBase's igLoop (sort 50) culls and draws; our phases run after the event manager.
        tm.add(self._frame_task, "dynfx-frame", sort=10)
        tm.add(self._before_draw, "dynfx-before-draw", sort=49)
        tm.add(self._after_draw, "dynfx-after-draw", sort=51)
        self._frame_wall_start = time.perf_counter()
        try:
            while self._running:
                tm.step()
            if self.options.screenshot is not None:
                self.screenshot(self.options.screenshot)
            self._join_writers()
            if self.options.stats is not None:
                self.write_stats(self.options.stats)
            self.tool.on_exit()
        finally:
            self.base.destroy()
        return 0

    def write_stats(self, path: Path) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        gsg = self.base.win.getGsg()
        doc = {
            "tool": self.tool.title,
            "offscreen": self.options.offscreen,
            "size": list(self.options.size),
            "frame_rate": self.options.frame_rate,
            "renderer": f"{gsg.getDriverRenderer()} {gsg.getDriverVersion()}" if gsg else None,
            "summary": self.stats.summary(),
            "frames": self.stats.frames,
        }
        path.write_text(json.dumps(doc, indent=1))


def run_tool(tool: Tool, options: ViewerOptions) -> int:
    """Run ``tool`` in a new viewer; returns the exit status."""
    return ViewerApp(tool, options).run()
