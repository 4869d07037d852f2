"""The Cloud Modeler driven by keys offscreen, as a person would: the file and the screenshot."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from dynfx.clouds import cloudfile as cf
from dynfx.clouds.distributions import Distribution
from dynfx.clouds.modeler import PREFIXES, SEQUENCES, UNDO_KEYS
from dynfx.viewer.cloudmodeler import PANEL

pytestmark = pytest.mark.gl

# Runs the real tool in its own process (one ShowBase per process) and dumps what a person would see.
PROBE = textwrap.dedent(
    """
    import json, sys
    from pathlib import Path
    from dynfx.cli import build_parser
    from dynfx.viewer.cloudmodeler import CloudModelerTool
    from dynfx.viewer import cloudmodeler as cm
    from dynfx.viewer.shell import options_from_args, run_tool
    from dynfx.viewer.eye import EyeState

    out = Path(sys.argv[1])
    args = build_parser("cloudmodeler").parse_args(["cloudmodeler", *sys.argv[2:]])

    class Probe(CloudModelerTool):
        def on_exit(self):
            s = self.eye.state
            out.write_text(json.dumps({
                "hud": self.hud_lines(), "messages": self.messages, "eye": list(s.pos),
                "speed": s.speed, "visibility": self.visibility, "counts": self.counts(),
                "writes": self.modeler.writes,
                "panel": None if self.panel is None else not self.panel.isHidden(),
            }))

    eye = None
    if args.eye:
        x, y, z, h, p = args.eye
        eye = EyeState(pos=(x, y, z), heading=h, pitch=p)
    panel = None if args.panel is None else args.panel == "on"
    tool = Probe(args.file, None, eye=eye, panel=panel, resolution=args.cloud_resolution)
    sys.exit(run_tool(tool, options_from_args(args)))
    """
)


def run_modeler(
    tmp_path: Path,
    keys: str,
    frames: int | None = None,
    *extra: str,
    name: str = "shot",
    size: str = "320x180",
):
    cloud, shot, out = tmp_path / "cloud.json", tmp_path / f"{name}.png", tmp_path / f"{name}.json"
    frames = frames or len(keys.split()) + 2
    argv = [
        "-w",
        str(cloud),
        "--offscreen",
        "--size",
        size,
        "--frames",
        str(frames),
        "--keys",
        keys,
        "--screenshot",
        str(shot),
        *extra,
    ]
    r = subprocess.run(
        [sys.executable, "-c", PROBE, str(out), *argv], capture_output=True, text=True, timeout=180
    )
    assert r.returncode == 0, r.stderr[-2000:]
    return cloud, json.loads(out.read_text()), _pixels(shot)


def _pixels(path: Path):
    import numpy as np
    from panda3d.core import PNMImage

    img = PNMImage()
    assert img.read(str(path))
    w, h = img.getXSize(), img.getYSize()
    return np.array([[tuple(img.getXel(x, y)) for x in range(w)] for y in range(h)])


def _cloud_fraction(px, region=(slice(70, 160), slice(60, 260))):
    """Share of pixels in the picture's middle that are cloud-white (bright, unsaturated)."""
    sub = px[region]
    bright = sub.min(axis=2) > 0.6
    grey = (sub.max(axis=2) - sub.min(axis=2)) < 0.12
    return float((bright & grey).mean())


def test_issue_keys_write_the_file_and_draw_the_cloud(tmp_path):
    cloud, state, px = run_modeler(tmp_path, "c f8 u 4 f3 w")
    d = cf.load(cloud)
    assert (d.puff_count, d.distribution, d.rows, d.depth) == (100, Distribution.UNIFORM, 4, 3)
    assert state["writes"] == 1 and f"wrote {cloud}" in state["messages"]
    assert state["counts"]["puffs"] == 100
    assert state["counts"]["triangles"] >= 200
    # the cloud is drawn: the middle of the picture is mostly cloud, the corners sky
    assert _cloud_fraction(px) > 0.3
    assert px[175, 315, 2] > px[175, 315, 0] or px[2, 318, 2] > px[2, 318, 0]
    # and the parameters are on screen: the HUD card (darkened, with light text) at the top left
    hud = px[2:50, 2:150]
    assert hud.mean() < px[2:50, 200:318].mean()
    assert hud.std() > 0.05
    assert state["hud"][0].startswith("puffs 100   scale 10 m   uniform, 4 rows, depth 3")


def test_an_invisible_cloud_draws_no_cloud(tmp_path):
    _, _, px = run_modeler(tmp_path, "c f8 u 4 f3 " + "t - " * 7)
    assert _cloud_fraction(px) < 0.05  # only the hazy horizon line is that pale


def test_hud_shows_the_changed_parameter(tmp_path):
    _, a, pa = run_modeler(tmp_path, "c f8 u 4 f3", name="a")
    _, b, pb = run_modeler(tmp_path, "c f8 u 4 f3 r a - r a - l p +", name="b")
    assert "ambient 0.5 0.7 0.7" in b["hud"][1] and "quadrant IV" in b["hud"][2]
    import numpy as np

    assert np.abs(pa[2:50, 2:180] - pb[2:50, 2:180]).max() > 0.2  # the text changed on screen


def test_refused_depth_is_shown_and_not_written(tmp_path):
    cloud, state, _ = run_modeler(tmp_path, "c f6 n f10 w")
    assert any("depth 10 needs at least 100 puffs" in m for m in state["messages"])
    d = cf.load(cloud)
    assert d.puff_count == 50 and d.distribution is Distribution.ROW


def test_drive_through_the_middle_of_the_cloud(tmp_path):
    # four speed steps forward from the framing view, then let it fly on: the eye passes the centre
    _, state, _ = run_modeler(tmp_path, "c f8 u 4 f3 arrow_up arrow_up arrow_up arrow_up", 150)
    assert state["speed"] == pytest.approx(40.0)
    assert state["eye"][1] > 20  # beyond the cloud's middle (y = 0), seen from behind now
    assert abs(state["eye"][0]) < 1e-6


def test_stratus_from_below_and_inside(tmp_path):
    _, below, pb = run_modeler(tmp_path, "x o", None, "--eye", "0,-400,300,0,10", name="below")
    _, inside, pi = run_modeler(tmp_path, "x o", None, "--eye", "0,-400,900,0,0", name="inside")
    assert below["visibility"] == pytest.approx(30000)
    assert inside["visibility"] == pytest.approx(15)
    # inside: the view is closed, one even fog colour; below: a grey ceiling over a lit ground
    body_i = pi[60:140, :]  # below the HUD, above the message line
    assert body_i.std(axis=(0, 1)).max() < 0.02
    assert pb[170:, :].mean(axis=(0, 1))[1] < pb[60:80, :].mean(axis=(0, 1))[1]


def test_undo_by_key_before_writing(tmp_path):
    cloud, _, _ = run_modeler(tmp_path, "c f8 u 4 f3 c f2 backspace w")
    assert cf.load(cloud).puff_count == 100


def test_existing_corrupt_file_is_refused_untouched(tmp_path):
    p = tmp_path / "cloud.json"
    p.write_text('{"format": "dynfx-cloud", "version": 1, "material": {"alpha": 7}}')
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "dynfx",
            "cloudmodeler",
            "-w",
            str(p),
            "--offscreen",
            "--frames",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2
    assert (
        "material.alpha: expected a number 0..1, got 7" in r.stderr and "Traceback" not in r.stderr
    )
    assert p.read_text().endswith('{"alpha": 7}}')


def test_every_panel_button_is_a_modeler_key_sequence():
    for _, buttons in PANEL:
        for _, seq in buttons:
            keys = tuple(seq.split())
            assert keys in SEQUENCES or (len(keys) == 1 and keys[0] in UNDO_KEYS), seq
            assert keys not in PREFIXES


PANEL_PROBE = textwrap.dedent(
    """
    import json, sys
    from pathlib import Path
    from dynfx.viewer.cloudmodeler import CloudModelerTool
    from dynfx.viewer.shell import ViewerOptions, run_tool

    out = Path(sys.argv[1])

    class Probe(CloudModelerTool):
        frame = 0
        def simulate(self, t, dt):
            super().simulate(t, dt)
            self.frame += 1
            clicks = {1: "puffs:100", 2: "distribution:uni 4x3", 6: "opacity:+"}
            if self.frame in clicks:
                self.panel_buttons[clicks[self.frame]].commandFunc(None)  # a mouse click
        def on_exit(self):
            d = self.modeler.design
            out.write_text(json.dumps({"panel": not self.panel.isHidden(), "count": d.puff_count,
                "distribution": d.distribution.value, "rows": d.rows, "depth": d.depth,
                "alpha": d.material.alpha}))

    opts = ViewerOptions(offscreen=True, frames=12, size=(320, 180))
    sys.exit(run_tool(Probe(Path(sys.argv[2]), panel=True), opts))
    """
)


def test_mouse_panel_buttons_drive_the_same_controls(tmp_path):
    out = tmp_path / "panel.json"
    r = subprocess.run(
        [sys.executable, "-c", PANEL_PROBE, str(out), str(tmp_path / "c.json")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    state = json.loads(out.read_text())
    assert state["panel"] is True
    assert (state["count"], state["distribution"], state["rows"], state["depth"]) == (
        100,
        "uniform",
        4,
        3,
    )
    assert state["alpha"] == pytest.approx(0.7)


def test_the_sun_lights_the_side_of_the_puff_it_shines_on(tmp_path):
    # one opaque puff straight ahead; the sun in quadrant III (south-west: behind the eye, to its
    # left) lights its left side, in quadrant IV (south-east) its right side
    keys = "t + t + t + t +"
    eye = ("--eye", "0,-40,310,0,0")
    _, s3, p3 = run_modeler(tmp_path, keys, None, *eye, name="q3", size="640x360")
    _, s4, p4 = run_modeler(tmp_path, keys + " l p +", None, *eye, name="q4", size="640x360")
    assert "quadrant III" in s3["hud"][2] and "quadrant IV" in s4["hud"][2]

    def sides(px):
        lum = px[190:260].mean(axis=2)
        return lum[:, 220:300].mean(), lum[:, 340:420].mean()

    left3, right3 = sides(p3)
    left4, right4 = sides(p4)
    assert left3 > right3 + 0.01
    assert right4 > left4 + 0.01
    # the same texture in both: only the light moved from the left side to the right
    assert left3 - left4 > 0.01 and right4 - right3 > 0.01


def test_half_resolution_puffs_give_the_same_picture(tmp_path):
    keys = "c f8 u 4 f3"
    _, _, full = run_modeler(tmp_path, keys, None, "--cloud-resolution", "1", name="full")
    _, _, half = run_modeler(tmp_path, keys, None, "--cloud-resolution", "0.5", name="half")
    import numpy as np

    assert _cloud_fraction(half) > 0.3
    body = (slice(60, 160), slice(0, 320))  # below the HUD, above the message line
    assert np.abs(full[body] - half[body]).mean() < 0.02
    assert abs(_cloud_fraction(full) - _cloud_fraction(half)) < 0.05


def test_bad_cloud_resolution_is_a_user_error(tmp_path):
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "dynfx",
            "cloudmodeler",
            "-w",
            str(tmp_path / "c.json"),
            "--offscreen",
            "--cloud-resolution",
            "2",
        ],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2 and "--cloud-resolution must be 0.05..1, got 2" in r.stderr


def test_home_goes_to_the_view_framing_the_current_cloud(tmp_path):
    from dynfx.viewer.cloudmodeler import frame_eye

    _, moved, _ = run_modeler(tmp_path, "arrow_up arrow_up c f8", 12, name="moved")
    _, home, _ = run_modeler(tmp_path, "arrow_up arrow_up c f8 home", 12, name="home")
    expected = frame_eye(cf.CloudDesign().with_count(100)).pos
    assert moved["eye"] != pytest.approx(list(expected), abs=1.0)  # flying on, not re-framed
    assert home["eye"] == pytest.approx(list(expected), abs=1e-6)
    assert home["speed"] == 0
