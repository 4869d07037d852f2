"""The modeler's preset keys: p 1..4 load a natural cloud, p + / p - its neighbours, w writes it."""

from __future__ import annotations

from dataclasses import replace

from dynfx.clouds import cloudfile as cf
from dynfx.clouds.distributions import Distribution
from dynfx.clouds.modeler import Modeler
from dynfx.clouds.presets import preset


def test_p_keys_load_each_preset_and_w_writes_it(tmp_path) -> None:
    for key, kind in (
        ("1", Distribution.CUMULUS_HUMILIS),
        ("2", Distribution.CUMULUS_CONGESTUS),
        ("3", Distribution.STRATOCUMULUS),
        ("4", Distribution.FAIR_WEATHER),
    ):
        path = tmp_path / f"{kind.value}.json"
        m = Modeler(path)
        fb = m.press_all(f"p {key} w")
        assert fb[1].changed and fb[1].message == f"preset {kind.value.replace('_', ' ')}"
        assert fb[2].message == f"wrote {path}"
        assert cf.load(path) == preset(kind.value)
        assert kind.value.replace("_", " ") in m.status_lines()[0]


def test_p_plus_and_minus_step_the_seed_and_undo_goes_back() -> None:
    m = Modeler(None)
    m.press_all("p 1 p + p +")
    assert m.design.seed == 2 and "seed 2" in m.status_lines()[0]
    m.press_all("p -")
    assert m.design.seed == 1
    m.press("backspace")
    assert m.design.seed == 2


def test_a_preset_keeps_the_stratus_layer_and_the_scale_keys_still_work() -> None:
    m = Modeler(None)
    m.press_all("x o x m +")
    layer = m.design.atmosphere.stratus
    m.press_all("p 3")
    assert m.design.atmosphere.stratus == layer and m.design.rows == 4
    m.press_all("s f8")
    assert m.design.scale == 100.0 and m.design.distribution is Distribution.STRATOCUMULUS
    m.press_all("c f8")  # a new count puts the puffs back in a row, as the thesis's did
    assert m.design.distribution is Distribution.ROW


def test_p_plus_on_a_thesis_cloud_is_refused_and_says_why() -> None:
    m = Modeler(None, replace(cf.CloudDesign(), puff_count=30))
    fb = m.press_all("p +")[-1]
    assert fb.refused and "no variants" in (fb.message or "")
    assert m.design.seed == 0
