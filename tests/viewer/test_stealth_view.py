"""The stealth view on screen, offscreen: the VR-Forces capture (a helicopter and a destroyed
tank) replayed into the table in process, drawn at 320x180 over the flat terrain at the
exercise's origin; the entities' pixels differ from the ground's, and their labels are there.

Each render runs in its own process (one ShowBase per process); the script prints where each
entity's root falls on the screen, so that the test looks at those pixels.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from dynfx.viewer.stealth import box_arrays, framing, panda_matrices

pytestmark = pytest.mark.gl

CAPTURE = (
    Path(__file__).parents[2] / ".." / "shared" / "data" / "dis" / "kdis_vrforces310_log1_dis5.pcap"
)
SIZE = (320, 180)

RENDER = textwrap.dedent(
    """
    import json, sys
    from pathlib import Path
    from panda3d.core import Point2, Point3
    from dynfx.dis.pcap import read_capture
    from dynfx.terrain.entities import EntityListener
    from dynfx.terrain.world import World
    from dynfx.viewer.entity_models import ModelMapping
    from dynfx.viewer.shell import ViewerOptions, run_tool
    from dynfx.viewer.stealth import CaptureFeed, StealthTool

    capture, out, keys = Path(sys.argv[1]), Path(sys.argv[2]), tuple(sys.argv[3:])

    class Probed(StealthTool):
        def on_exit(self):
            base = self.app.base
            spots = {}
            for eid, node in self.nodes.items():
                p, s = base.cam.getRelativePoint(node.root, Point3(0, 0, 1)), Point2()
                base.camLens.project(p, s)
                spots[node.label.node().getName() + str(eid)] = [
                    (s[0] + 1) / 2 * 320, (1 - s[1]) / 2 * 180, node.damage]
            print(json.dumps(spots))

    listener = EntityListener(1, wall=lambda: 0.0)
    feed = CaptureFeed(listener, read_capture(capture.read_bytes()), start=17.0)
    tool = Probed(listener, feed, World.flat((36.002, -122.994, 0.0)), ModelMapping())
    run_tool(tool, ViewerOptions(offscreen=True, frames=3, screenshot=out, size=(320, 180),
                                 keys=keys))
    """
)


def render(tmp_path: Path, name: str, *keys: str) -> tuple[np.ndarray, dict[str, list]]:
    from PIL import Image

    out = tmp_path / f"{name}.png"
    r = subprocess.run(
        [sys.executable, "-c", RENDER, str(CAPTURE), str(out), *keys],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    spots = json.loads(r.stdout.strip().splitlines()[-1])
    return np.asarray(Image.open(out).convert("RGB"), np.float64), spots


def test_the_capture_s_entities_are_drawn_over_the_terrain_labelled(tmp_path: Path) -> None:
    picture, spots = render(tmp_path, "labelled")
    unlabelled, same = render(tmp_path, "unlabelled", "l")  # key l: labels off
    assert len(spots) == 2 and sorted(d for _, _, d in spots.values()) == ["destroyed", "none"]
    ground = np.median(picture[60:, :], axis=(0, 1))  # the terrain fills the lower picture
    for x, y, _ in spots.values():
        assert 0 <= x < SIZE[0] and 0 <= y < SIZE[1]
        i, j = int(y), int(x)
        patch = unlabelled[max(i - 4, 0) : i + 5, max(j - 4, 0) : j + 5]
        # the entity's own pixels stand out from the ground (the tank is darkened, destroyed)
        assert np.abs(patch - ground).sum(axis=2).max() > 60
        above = slice(max(i - 30, 0), max(i - 2, 1)), slice(max(j - 40, 0), j + 40)
        # its label: text above it that the unlabelled picture lacks
        assert np.abs(picture[above] - unlabelled[above]).sum(axis=2).max() > 100


def test_boxes_face_outwards() -> None:
    verts, tris = box_arrays((((0.0, 0.0, 0.0), (2.0, 4.0, 6.0), (1.0, 1.0, 1.0)),))
    assert verts.shape == (24, 10) and tris.shape == (12, 3)
    p = verts[:, :3]
    for a, b, c in tris:
        n = np.cross(p[b] - p[a], p[c] - p[a])
        assert np.dot(n, verts[a, 3:6]) > 0  # counter-clockwise seen from outside
    assert np.allclose(p.max(axis=0), (1.0, 2.0, 3.0))


def test_a_level_entity_heading_north_east_looks_along_its_heading() -> None:
    from dynfx.dis.deadreckon import matrix_to_euler
    from dynfx.terrain.frame import Frame

    frame = Frame()
    # body axes in ENU: nose north-east, right wing south-east, belly down
    s = np.sqrt(0.5)
    body_enu = np.array([[s, s, 0.0], [s, -s, 0.0], [0.0, 0.0, -1.0]])
    ori = matrix_to_euler(body_enu @ frame.rot)[None, :]
    m = panda_matrices(np.zeros((1, 3)), ori, frame.rot, np.array([2.0]))[0]
    assert np.allclose(m[1, :3], 2.0 * np.array([s, s, 0.0]))  # Panda's +Y: the nose
    assert np.allclose(m[2, :3], (0.0, 0.0, 2.0))  # Panda's +Z: up


def test_framing_sees_every_point() -> None:
    pts = np.array([[0.0, 0.0, 0.0], [300.0, 1500.0, 700.0]])
    eye = framing(pts, 34.0)
    mid = pts.mean(axis=0)
    to_mid = mid - np.asarray(eye.pos)
    assert eye.pitch == -30.0 and to_mid[1] > 0
    assert np.degrees(np.arctan2(-to_mid[2], to_mid[1])) == pytest.approx(30.0, abs=1e-6)
    for p in pts:  # within the half field of view of the direction to the middle
        d = p - np.asarray(eye.pos)
        angle = np.degrees(
            np.arccos(np.dot(d, to_mid) / np.linalg.norm(d) / np.linalg.norm(to_mid))
        )
        assert angle < 17.0
