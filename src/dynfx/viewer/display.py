"""Where the frames go: a window, or an offscreen buffer (``p3headlessgl`` on Mesa llvmpipe when there
is no display), and the Panda3D configuration that picks it.

Honest timings: offscreen, Mesa only rasterises a frame that something waits for, so when timings
are kept (``--stats``, or a tool's report) every frame is finished before the next (``gl-finish``).
"""

from __future__ import annotations

import os

from dynfx.viewer.options import ViewerOptions


def has_display() -> bool:
    """Whether a window can be opened (an X11 or Wayland display is named)."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def prc_lines(options: ViewerOptions, title: str, display: bool) -> list[str]:
    """Panda3D's configuration (PRC lines) for a run with ``options``; ``display``: has_display()."""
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
        if not display:
            lines += ["load-display p3headlessgl", "aux-display p3headlessgl"]
    return lines


def configure_panda(options: ViewerOptions, title: str) -> None:
    """Load :func:`prc_lines` into Panda3D (before ShowBase opens its window)."""
    from panda3d.core import loadPrcFileData

    loadPrcFileData("dynfx-viewer", "\n".join(prc_lines(options, title, has_display())))
