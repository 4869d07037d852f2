"""The Cloud Modeler's key sequences (appendix A), undo and file writing, without a renderer."""

from __future__ import annotations

import pytest

from dynfx.clouds import cloudfile as cf
from dynfx.clouds.distributions import Distribution
from dynfx.clouds.modeler import PUFF_COUNTS, SCALES, SEQUENCES, Modeler


def _m(tmp_path=None) -> Modeler:
    return Modeler(tmp_path / "cloud.json" if tmp_path else None)


def test_material_sequences_step_by_a_tenth():
    m = _m()
    base = m.design.material
    m.press_all("r a + g a - b d -")
    mat = m.design.material
    assert mat.ambient == pytest.approx(
        (base.ambient[0] + 0.1, base.ambient[1] - 0.1, base.ambient[2])
    )
    assert mat.diffuse == pytest.approx((base.diffuse[0], base.diffuse[1], base.diffuse[2] - 0.1))
    m.press_all("t + t +")
    assert m.design.material.alpha == pytest.approx(base.alpha + 0.2)


def test_light_sequences():
    m = _m()
    light = m.design.light
    m.press_all("l r m + l g h - b y +")
    assert m.design.light.sun_ambient[0] == pytest.approx(light.sun_ambient[0] + 0.1)
    assert m.design.light.sun_color[1] == pytest.approx(light.sun_color[1] - 0.1)
    assert m.design.light.model_ambient[2] == pytest.approx(light.model_ambient[2] + 0.1)
    q = [m.design.light.quadrant]
    for _ in range(4):
        m.press_all("l p +")
        q.append(m.design.light.quadrant)
    assert q == [3, 4, 1, 2, 3]
    m.press_all("l p -")
    assert m.design.light.quadrant == 2


@pytest.mark.parametrize("i", range(10))
def test_count_and_scale_f_keys(i):
    m = _m()
    m.press_all(f"c f{i + 1} s f{i + 1}")
    assert m.design.puff_count == PUFF_COUNTS[i]
    assert m.design.scale == SCALES[i]


def test_issue_example_c_f8_u_4_f3_w(tmp_path):
    m = _m(tmp_path)
    out = m.press_all("c f8 u 4 f3 w")
    assert out[-1].message == f"wrote {tmp_path / 'cloud.json'}"
    d = cf.load(tmp_path / "cloud.json")
    assert (d.puff_count, d.distribution, d.rows, d.depth) == (100, Distribution.UNIFORM, 4, 3)


def test_uniform_zero_means_ten_rows_and_distributions():
    m = _m()
    m.press_all("c f10 u 0 f5")
    assert (m.design.rows, m.design.depth) == (10, 5)
    m.press_all("n f10")
    assert (m.design.distribution, m.design.depth) == (Distribution.NORMAL, 10)
    m.press_all("z f3")
    assert (m.design.distribution, m.design.depth) == (Distribution.SYMMETRICAL_NORMAL, 3)


def test_refused_depth_says_why_and_changes_nothing():
    m = _m()
    m.press_all("c f6")  # 50 puffs
    before = m.design
    fb = m.press_all("n f10")[-1]
    assert fb.refused and "depth 10 needs at least 100 puffs" in (fb.message or "")
    assert m.design == before
    assert not m.press_all("n f5")[-1].refused


def test_texture_alone_toggles():
    m = _m()
    m.press("o")
    assert m.design.material.texture_only
    m.press("o")
    assert not m.design.material.texture_only


def test_stratus_controls_only_while_shown_and_within_limits():
    m = _m()
    fb = m.press_all("x m +")[-1]
    assert fb.refused and "hidden" in (fb.message or "")
    m.press_all("x o")
    s0 = m.design.atmosphere.stratus
    assert s0.shown
    m.press_all("x m + x k +")
    s = m.design.atmosphere.stratus
    assert (s.bottom, s.top) == (s0.bottom + 50 - 50, s0.top + 50 + 50)
    for _ in range(30):
        m.press_all("x m +")
    assert m.design.atmosphere.stratus.top == 1980
    m.press_all("x l")  # battlefield limits off: the layer may go higher
    m.press_all("x m +")
    assert m.design.atmosphere.stratus.top == 2030
    m.press_all("x r t - x z b +")
    assert m.design.atmosphere.stratus.top_color[0] == pytest.approx(0.8)
    assert m.design.atmosphere.stratus.zone_below == 200


def test_undo_reverts_changes_in_order():
    m = _m()
    d0 = m.design
    m.press_all("c f8 u 4 f3 r a +")
    d2 = m.design
    m.press("backspace")
    assert m.design.material == d0.material and m.design.distribution is Distribution.UNIFORM
    m.press("control-z")
    assert m.design.puff_count == 100 and m.design.distribution is Distribution.ROW
    m.press("backspace")
    assert m.design == d0
    assert m.press("backspace").message == "nothing to undo"
    assert d2 != d0


def test_pending_sequence_shown_and_wrong_key_restarts():
    m = _m()
    m.press("l")
    m.press("r")
    assert m.pending == ("l", "r")
    assert "keys: l r _" in m.status_lines()[-1]
    fb = m.press("j")
    assert fb.refused and m.pending == ()
    m.press("r")
    m.press("c")  # not a continuation of "r", but starts "c ..."
    assert m.pending == ("c",)
    m.press("q")  # the statistics key never breaks a sequence
    m.press("f8")
    assert m.design.puff_count == 100


def test_every_parameter_is_on_screen():
    m = _m()
    text = "\n".join(m.status_lines())
    d = m.design
    for needle in (
        "puffs 1",
        "scale 10",
        "ambient 0.7 0.7 0.7",
        "opacity 0.6",
        "quadrant III",
        "light model",
        "stratus hidden",
        "thickness 500 m",
        "zones 150/150",
        "fog 4000",
    ):
        assert needle in text, needle
    assert d.material.diffuse == (0.8, 0.8, 0.8)


def test_every_appendix_sequence_exists():
    letters = {"r", "g", "b"}
    for c in letters:
        for w in ("a", "d", "y"):
            for s in "+-":
                assert (c, w, s) in SEQUENCES
        for w in ("m", "h"):
            for s in "+-":
                assert ("l", c, w, s) in SEQUENCES
    for s in "+-":
        assert ("t", s) in SEQUENCES and ("l", "p", s) in SEQUENCES
    for i in range(1, 11):
        assert ("s", f"f{i}") in SEQUENCES and ("c", f"f{i}") in SEQUENCES
    for f in ("f1", "f3", "f5", "f10"):
        assert ("n", f) in SEQUENCES and ("z", f) in SEQUENCES
        for r in "1234567890":
            assert ("u", r, f) in SEQUENCES
    assert ("o",) in SEQUENCES and ("w",) in SEQUENCES


def test_write_without_file_is_reported():
    assert "no file" in (_m().press("w").message or "")


def test_modifier_presses_never_break_a_sequence():
    # what a window reports when a person types "r a +": shift is held for the "+"
    m = _m()
    before = m.design.material.ambient[0]
    m.press_all("r a shift shift-= +")
    assert m.design.material.ambient[0] == pytest.approx(before + 0.1)
    m.press_all("l lcontrol p +")
    assert m.design.light.quadrant == 4


def test_bottom_shade_keys():
    m = _m()
    b = m.design.material.bottom_shade
    m.press_all("k - k -")
    assert m.design.material.bottom_shade == pytest.approx(b - 0.2)
    assert f"bottom shade {b - 0.2:.1f}" in m.status_lines()[1]
