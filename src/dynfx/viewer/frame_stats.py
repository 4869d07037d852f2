"""Frame statistics: per-frame timings of each phase, for ``--stats``, the overlay and reports.

The phases of the architecture, in frame order: network -> input -> simulate -> sync -> draw
(Panda3D culls and draws in one ``renderFrame`` call in its single-threaded pipeline, so "draw" is
cull + draw together). Times are milliseconds. Nothing here imports Panda3D.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

PHASES = ("network", "input", "simulate", "sync", "draw")
WARM_UP_FRAMES = (
    5  # the first frames compile shaders and upload textures: the summary leaves them out
)


@dataclass
class FrameStats:
    """Per-frame timings, in milliseconds, for ``--stats`` and the overlay."""

    frames: list[dict[str, Any]] = field(default_factory=list)
    recent: deque[float] = field(default_factory=lambda: deque(maxlen=30))

    def add(self, record: dict[str, Any]) -> None:
        self.frames.append(record)
        self.recent.append(record["frame_ms"])

    def record(
        self,
        frame: int,
        t: float,
        frame_ms: float,
        phase_ms: Mapping[str, float],
        counts: Mapping[str, int],
        cpu_ms: float | None = None,
    ) -> dict[str, Any]:
        """Add one frame: its number, simulated time, wall time and each phase's time; and
        ``cpu_ms``, the processor time the process spent on it (every thread: the renderer's
        too), which a busy machine does not stretch as it stretches the wall time."""
        rec: dict[str, Any] = {"frame": frame, "t": round(t, 9), "frame_ms": frame_ms}
        rec.update({f"{k}_ms": phase_ms.get(k, 0.0) for k in PHASES})
        if cpu_ms is not None:
            rec["cpu_ms"] = cpu_ms
        rec["counts"] = dict(counts)
        self.add(rec)
        return rec

    @property
    def last(self) -> dict[str, Any] | None:
        return self.frames[-1] if self.frames else None

    def fps(self) -> float:
        """Frames per second over the last 30 frames."""
        if not self.recent:
            return 0.0
        mean = sum(self.recent) / len(self.recent)
        return 1000.0 / mean if mean > 0 else 0.0

    def summary(self) -> dict[str, float]:
        # the first frames include shader compilation and texture upload: report them apart
        steady = self.frames[min(WARM_UP_FRAMES, len(self.frames) - 1) :] if self.frames else []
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
            **_cpu_summary(steady),
        }


def _cpu_summary(frames: list[dict[str, Any]]) -> dict[str, float]:
    """Mean, p95 and worst processor time per frame, where the frames have it."""
    cpu = sorted(f["cpu_ms"] for f in frames if "cpu_ms" in f)
    if not cpu:
        return {}
    return {
        "mean_cpu_ms": sum(cpu) / len(cpu),
        "p95_cpu_ms": cpu[min(len(cpu) - 1, int(0.95 * len(cpu)))],
        "worst_cpu_ms": cpu[-1],
    }


#: a frame longer than this is a spike (the view's target: none after its first second)
SPIKE_MS = 100.0


def spikes(samples: list[dict[str, Any]], over_ms: float = SPIKE_MS, after_s: float = 1.0) -> int:
    """How many of ``samples`` (frame records, on the clock of their ``wall_s``, else ``t``)
    took longer than ``over_ms``, counting from ``after_s`` seconds after the first one."""
    if not samples:
        return 0
    key = "wall_s" if "wall_s" in samples[0] else "t"
    start = samples[0][key] + after_s
    return sum(1 for f in samples if f[key] >= start and f["frame_ms"] > over_ms)


def stats_document(
    tool: str,
    offscreen: bool,
    size: tuple[int, int],
    frame_rate: float,
    renderer: str | None,
    stats: FrameStats,
) -> dict[str, Any]:
    """What ``--stats PATH`` writes (as JSON)."""
    return {
        "tool": tool,
        "offscreen": offscreen,
        "size": list(size),
        "frame_rate": frame_rate,
        "renderer": renderer,
        "summary": stats.summary(),
        "frames": stats.frames,
    }
