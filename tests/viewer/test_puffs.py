"""The instanced puff renderer: back-to-front order, instance data, both forms drawn, lit, fogged."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

pytestmark = pytest.mark.gl

SCRIPT = textwrap.dedent(
    """
    import json, sys
    from pathlib import Path
    import numpy as np
    from panda3d.core import loadPrcFileData, PNMImage
    loadPrcFileData("", "window-type offscreen\\nload-display p3headlessgl\\nwin-size 160 120\\n"
                    "audio-library-name null\\nframebuffer-alpha false\\nnotify-level error")
    from direct.showbase.ShowBase import ShowBase
    base = ShowBase()
    base.setBackgroundColor(0, 0, 1, 1)
    from dynfx.clouds.atmosphere import Atmosphere, StratusLayer
    from dynfx.clouds.puff import Light, Material
    from dynfx.viewer.atmosphere import apply_atmosphere
    from dynfx.viewer.puffs import NodePerPuff, PuffField

    out = {}
    base.camLens.setFov(60)
    base.camLens.setNearFar(0.5, 10000)
    base.camera.setPos(0, 0, 0)

    def shot():
        base.graphicsEngine.renderFrame()
        base.graphicsEngine.renderFrame()
        img = PNMImage()
        base.win.getScreenshot(img)
        return [list(img.getXel(x, y)) for (x, y) in ((80, 60), (5, 5), (52, 60), (108, 60))]

    white = Material(ambient=(1, 1, 1), diffuse=(1, 1, 1), alpha=1.0)
    for form in ("sprite", "classic"):
        f = PuffField(base.render, 2, form=form)
        centres = np.array([[0, 50, 0], [0, 150, 0], [30, 100, 0], [0, 20, 0]], np.float32)
        f.update(centres, [5, 5, 5, 5], white, Light())
        data = f.instances()
        out[form] = {"order": f.order.tolist(), "data": data.tolist(), "count": f.count,
                     "triangles": f.triangle_count, "px": shot()}
        f.update(centres[:1], [5], Material(alpha=0.0), Light())
        out[form]["px_clear"] = shot()
        f.update(np.array([[0, 1, 0], [0, 50, 0]], np.float32), [5, 5], white, Light())
        out[form]["inside"] = {"count": f.count, "given": f.given, "order": f.order.tolist()}
        f.remove()

    # whole clouds: three copies of a two-puff cloud, ordered by cloud, rows written in place
    from dynfx.winds.instances import PuffInstances
    def shades_held(f):
        return np.frombuffer(bytes(f._shade_buffer.getRamImage()), np.float32).reshape(-1, 4)[: f.count, 3].tolist()
    f = PuffField(base.render, 2, form="sprite")
    two = PuffInstances.copies(np.array([[-3.0, 0, 0], [3.0, 0, 0]]), [5.0, 5.0], 3, shades=[1.0, 0.5])
    f.update_clouds(np.array([[0, 50, 0], [0, 150, 0], [0, 100, 0]], float), two, white, Light(), eye=(0, 0, 0))
    out["clouds"] = {"order": f.clouds_order.order.tolist(), "data": f.instances().tolist(),
                     "count": f.count, "given": f.given, "shades": shades_held(f), "px": shot()}
    f.update_clouds(np.array([[0, 50, 0], [0, 150, 0], [3, 1, 0]], float), two, eye=(0, 0, 0))
    out["clouds_inside"] = {"order": f.clouds_order.order.tolist(), "data": f.instances().tolist(),
                            "count": f.count, "given": f.given, "shades": shades_held(f)}
    f.update_clouds(np.array([[0, 50, 0], [0, 150, 0], [0, 100, 0]], float), two, eye=(0, 0, 0))
    out["clouds_again"] = {"count": f.count, "shades": shades_held(f)}
    f.remove()

    f = PuffField(base.render, 4, form="sprite")
    f.update(np.array([[-12, 60, 0], [12, 60, 0]], np.float32), [8, 8], white, Light(), shades=[1.0, 0.3])
    out["shaded"] = shot()
    f.update(np.array([[0, 60, 0]], np.float32), [10], white, Light(), shades=[1.0])
    atm = Atmosphere(stratus=StratusLayer(shown=True, bottom=-100, top=100, bottom_color=(1, 0, 0), top_color=(1, 0, 0)))
    out["visibility"] = apply_atmosphere(base, atm, 0.0)
    out["fogged"] = shot()
    f.remove()

    # the half-resolution pass: the same puff drawn off-screen, hidden by an opaque card in front
    from panda3d.core import CardMaker
    from dynfx.viewer.puffs import LowResolutionPass
    base.render.setShaderInput("fog_on", 0)
    base.render.clearFog()
    base.setBackgroundColor(0, 0, 1, 1)
    low = LowResolutionPass(base, 0.5)
    f = low.attach(PuffField(base.render, 4, form="sprite"))
    f.update(np.array([[0, 60, 0]], np.float32), [10], white, Light())
    out["low_open"] = shot()
    cm = CardMaker("wall"); cm.setFrame(-3, 3, -3, 3)
    wall = base.render.attachNewNode(cm.generate()); wall.setY(30); wall.setColor(0, 1, 0, 1)
    wall.setShaderOff(1)
    out["low_hidden"] = shot()
    wall.removeNode(); f.remove(); low.remove()

    n = NodePerPuff(base.render)
    n.update(np.array([[0, 50, 0], [5, 80, 0]]), [5, 5])
    base.render.clearFog()
    base.render.setShaderInput("fog_on", 0)
    out["nodes"] = {"children": n.root.findAllMatches("dcs-*").getNumPaths(), "triangles": n.triangle_count, "px": shot()}
    Path(sys.argv[1]).write_text(json.dumps(out))
    """
)


@pytest.fixture(scope="module")
def probe(tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("puffs") / "probe.json"
    r = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(out)], capture_output=True, text=True, timeout=180
    )
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(out.read_text())


@pytest.mark.parametrize("form", ["sprite", "classic"])
def test_instances_uploaded_far_to_near(probe, form):
    p = probe[form]
    assert p["order"] == [1, 2, 0, 3]  # distances 150, 104, 50, 20 from the eye at the origin
    ys = [row[1] for row in p["data"]]
    assert ys == [150, 100, 50, 20]
    assert all(row[3] == 5 for row in p["data"])
    assert p["count"] == 4  # the buffer grew past its capacity of 2


@pytest.mark.parametrize(("form", "tris"), [("sprite", 6), ("classic", 18)])
def test_triangle_count_per_form(probe, form, tris):
    assert probe[form]["triangles"] == 4 * tris


@pytest.mark.parametrize("form", ["sprite", "classic"])
def test_both_forms_draw_lit_white_puffs_where_they_are(probe, form):
    centre, corner, _, _ = probe[form]["px"]
    assert (
        min(centre) > 0.5 and centre[2] - centre[0] < 0.5
    )  # white-ish puff over the blue background
    assert corner == [0.0, 0.0, 1.0]  # nothing drawn far from the puffs
    clear_centre = probe[form]["px_clear"][0]
    assert clear_centre == [0.0, 0.0, 1.0]  # alpha 0: the puff vanishes


def test_fog_inside_the_layer_hides_the_puff(probe):
    assert probe["visibility"] == pytest.approx(15.0)
    centre = probe["fogged"][0]
    assert centre == pytest.approx([1.0, 0.0, 0.0], abs=0.02)  # fully fog-coloured at 60 m


def test_node_per_puff_baseline_draws_one_node_per_puff(probe):
    n = probe["nodes"]
    assert n["children"] == 2 and n["triangles"] == 36
    assert min(n["px"][0]) > 0.4


@pytest.mark.parametrize("form", ["sprite", "classic"])
def test_a_puff_the_eye_is_inside_is_not_drawn(probe, form):
    # the puff 1 m away has radius 5: the eye is inside it; the one 50 m away is drawn
    assert probe[form]["inside"] == {"count": 1, "given": 2, "order": [1]}


def test_per_puff_shade_darkens_only_that_puff(probe):
    _, corner, left, right = probe["shaded"]
    assert corner == [0.0, 0.0, 1.0]
    assert sum(left) > sum(right) + 0.3  # the puff with shade 0.3 is the darker one


def test_half_resolution_pass_draws_the_puff_and_keeps_occlusion(probe):
    centre, corner, _, _ = probe["low_open"]
    assert min(centre) > 0.5 and corner == [0.0, 0.0, 1.0]  # the puff, composited over the sky
    hidden = probe["low_hidden"][0]
    assert hidden == pytest.approx([0.0, 1.0, 0.0], abs=0.02)  # the wall in front hides it


def test_whole_clouds_go_far_to_near_with_their_puffs_in_design_order(probe):
    c = probe["clouds"]
    assert c["order"] == [1, 2, 0]  # clouds 150, 100 and 50 m away
    assert [row[:2] for row in c["data"]] == [
        [-3, 150], [3, 150], [-3, 100], [3, 100], [-3, 50], [3, 50]
    ]  # fmt: skip
    assert all(row[3] == 5 for row in c["data"]) and c["count"] == c["given"] == 6
    assert c["shades"] == [1.0, 0.5] * 3  # the light rows of copies, written once
    centre = c["px"][0]
    assert min(centre) > 0.5  # drawn: white over the blue background


def test_whole_clouds_drop_the_puff_the_eye_is_inside_and_get_it_back(probe):
    c = probe["clouds_inside"]
    assert c["order"] == [1, 0, 2]
    # the nearest cloud's first puff is 1 m from the eye (radius 5): gone, its second stays
    assert c["count"] == 5 and c["given"] == 6
    assert c["data"][-1][:3] == [6, 1, 0] and c["shades"] == [1.0, 0.5, 1.0, 0.5, 0.5]
    assert probe["clouds_again"] == {"count": 6, "shades": [1.0, 0.5] * 3}
