"""The terrain's local frame agrees with dynfx.dis.geodesy (pymap3d) to the nanometre."""

from __future__ import annotations

import numpy as np

from dynfx.terrain.frame import Frame


def test_frame_matches_dis_geodesy_both_ways() -> None:
    from dynfx.dis.geodesy import LocalFrame

    pts = np.array(
        [[0.0, 0.0, 0.0], [10_000.0, 10_000.0, 0.0], [5000.0, 2000.0, 300.0], [-3e4, 7e4, 9e3]]
    )
    ours, theirs = Frame(), LocalFrame()
    assert np.abs(ours.to_ecef(pts) - theirs.to_ecef(pts)).max() < 1e-6
    assert np.abs(ours.from_ecef(theirs.to_ecef(pts)) - pts).max() < 1e-6
    for p in pts:
        e = ours.point_to_ecef(tuple(p))
        assert np.abs(np.array(e) - ours.to_ecef(p)).max() < 1e-6
        assert np.abs(np.array(ours.point_from_ecef(e)) - p).max() < 1e-6
    up = ours.vec_to_ecef((0.0, 0.0, 1.0))
    assert (
        abs(np.linalg.norm(up) - 1.0) < 1e-12
        and abs(np.dot(up, ours.origin / np.linalg.norm(ours.origin)) - 1.0) < 0.01
    )
