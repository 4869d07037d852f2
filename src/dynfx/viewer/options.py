"""The options every graphical tool shares, from the command line to validated :class:`ViewerOptions`.

``--offscreen`` renders without a window, ``--frames N`` stops after N frames, ``--screenshot PATH``
saves the last frame, ``--keys "K1 K2 ..."`` replays key presses one per frame, ``--stats PATH``
writes per-frame timings, ``--frame-rate HZ`` sets the fixed clock of offscreen runs and
``--size WxH`` the window's size. Nothing here imports Panda3D.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from pathlib import Path

from dynfx.errors import UserError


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


def parse_size(text: str) -> tuple[int, int]:
    """``--size``'s ``WxH`` (``1280x720``) as (width, height)."""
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
        "--size", type=parse_size, default=(1280, 720), metavar="WxH", help="window size"
    )


def options_from_args(args: argparse.Namespace) -> ViewerOptions:
    """Build validated :class:`ViewerOptions` from parsed arguments."""
    width, height = args.size
    return ViewerOptions(
        offscreen=bool(args.offscreen),
        frames=args.frames,
        screenshot=args.screenshot,
        keys=tuple(str(args.keys).split()),
        stats=args.stats,
        frame_rate=float(args.frame_rate),
        size=(width, height),
    )
