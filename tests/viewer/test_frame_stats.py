"""Frame statistics: one record per frame, frames/s of the recent ones, a summary without warm-up."""

from __future__ import annotations

import pytest

from dynfx.viewer.frame_stats import PHASES, WARM_UP_FRAMES, FrameStats, stats_document


def filled(frame_ms: list[float]) -> FrameStats:
    stats = FrameStats()
    for i, ms in enumerate(frame_ms):
        stats.record(i, i / 30, ms, {p: ms / len(PHASES) for p in PHASES}, {"puffs": 10})
    return stats


def test_a_record_holds_every_phase_and_the_counts() -> None:
    stats = FrameStats()
    rec = stats.record(0, 1 / 3, 12.0, {"network": 1.0, "draw": 5.0}, {"puffs": 3})
    assert rec == {
        "frame": 0,
        "t": round(1 / 3, 9),
        "frame_ms": 12.0,
        "network_ms": 1.0,
        "input_ms": 0.0,
        "simulate_ms": 0.0,
        "sync_ms": 0.0,
        "draw_ms": 5.0,
        "counts": {"puffs": 3},
    }
    assert stats.last == rec and stats.frames == [rec]


def test_fps_is_over_the_last_30_frames() -> None:
    assert FrameStats().fps() == 0.0
    stats = filled([1000.0] * 10 + [20.0] * 30)
    assert stats.fps() == pytest.approx(50.0)


def test_the_summary_leaves_the_warm_up_frames_out() -> None:
    assert FrameStats().summary() == {}
    stats = filled([500.0] * WARM_UP_FRAMES + [10.0, 20.0, 30.0, 40.0])
    s = stats.summary()
    assert s["frames"] == WARM_UP_FRAMES + 4
    assert s["mean_frame_ms"] == pytest.approx(25.0)
    assert s["worst_frame_ms"] == 40.0 and s["median_frame_ms"] == 30.0
    assert s["mean_fps"] == pytest.approx(40.0) and s["worst_fps"] == pytest.approx(25.0)
    assert s["mean_draw_ms"] == pytest.approx(25.0 / len(PHASES))


def test_a_single_frame_is_its_own_summary() -> None:
    assert filled([8.0]).summary()["mean_frame_ms"] == 8.0


def test_the_stats_document() -> None:
    stats = filled([10.0, 12.0])
    doc = stats_document("probe", True, (160, 120), 20.0, "llvmpipe", stats)
    assert doc == {
        "tool": "probe",
        "offscreen": True,
        "size": [160, 120],
        "frame_rate": 20.0,
        "renderer": "llvmpipe",
        "summary": stats.summary(),
        "frames": stats.frames,
    }


def test_spikes_count_the_long_frames_after_the_first_second() -> None:
    from dynfx.viewer.frame_stats import spikes

    ms = [900.0, 150.0] + [30.0] * 8 + [101.0, 100.0, 30.0, 250.0]
    frames = [{"wall_s": 3.0 + i * 0.1, "frame_ms": v} for i, v in enumerate(ms)]
    # the start's 900 and 150 ms are in the first second; 100 ms is not over 100
    assert spikes(frames) == 2
    assert spikes(frames, over_ms=200.0, after_s=0.0) == 2  # 900 and 250
    assert spikes(frames, over_ms=200.0) == 1
    assert spikes([]) == 0


def test_the_processor_time_of_each_frame_is_summarised_where_it_was_measured() -> None:
    stats = FrameStats()
    for i in range(25):
        stats.record(i, i / 30, 20.0, {"draw": 10.0}, {}, cpu_ms=float(i))
    s = stats.summary()
    assert s["worst_cpu_ms"] == 24.0 and s["mean_cpu_ms"] == sum(range(5, 25)) / 20
    plain = FrameStats()
    plain.record(0, 0.0, 20.0, {}, {})
    assert "cpu_ms" not in plain.frames[0] and "mean_cpu_ms" not in plain.summary()
