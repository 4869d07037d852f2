"""What the benchmarks share: the machine they ran on, and an offscreen Panda3D window.

Each ``bench/bench_*.py`` runs as a script, so this sibling module imports as ``common``.
"""

from __future__ import annotations

import os
import platform
from pathlib import Path
from typing import Any

import numpy as np


def machine() -> dict[str, Any]:
    """What ran the bench: CPU model, cores, load (timings from a busy machine read slower)."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu_model": model,
        "cpu_count": os.cpu_count(),
        "cpus_usable": len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None,
        "load_average_1_5_15min": [round(v, 2) for v in os.getloadavg()],
        "python": platform.python_version(),
        "numpy": np.__version__,
    }


def open_offscreen(size: tuple[int, int], near: float = 0.5, far: float = 250_000.0) -> Any:
    """A ShowBase rendering offscreen at ``size`` (headless GL without a display), 60 deg FOV."""
    from panda3d.core import loadPrcFileData

    from dynfx.viewer.shell import has_display

    w, h = size
    lines = [
        f"win-size {w} {h}",
        "window-type offscreen",
        "audio-library-name null",
        "sync-video false",
        "framebuffer-alpha false",
        "notify-level error",
        "textures-power-2 none",
    ]
    if not has_display():
        lines.append("load-display p3headlessgl")
    loadPrcFileData("bench", "\n".join(lines))
    from direct.showbase.ShowBase import ShowBase

    base = ShowBase()
    base.disableMouse()
    base.camLens.setFov(60.0)
    base.camLens.setNearFar(near, far)
    return base
