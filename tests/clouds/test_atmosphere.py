"""The layered atmosphere, visibility(altitude) and the stratus layer's thickness algorithm."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from dynfx.clouds.atmosphere import (
    BATTLEFIELD_LIMITS,
    FREE_LIMITS,
    Atmosphere,
    LayerHidden,
    StratusLayer,
    change_color,
    change_thickness,
    change_zone,
    constrain,
    move_layer,
)

LAYER = StratusLayer(shown=True, bottom=700.0, top=1200.0)
ATM = Atmosphere(stratus=LAYER)


def test_visibility_layers_from_the_ground_up():
    a = ATM
    assert a.visibility(0) == pytest.approx(a.fog_visibility)
    assert a.fog_visibility < a.visibility(100) < a.general_visibility  # fog thins with altitude
    assert a.visibility(300) == a.general_visibility
    assert a.general_visibility > a.visibility(620) > LAYER.visibility  # lower transition zone
    assert a.visibility(900) == LAYER.visibility  # inside: near zero
    assert LAYER.visibility < a.visibility(1280) < a.clear_visibility  # upper transition zone
    assert a.visibility(3000) == a.clear_visibility


def test_without_the_layer_general_visibility_goes_on_up():
    a = Atmosphere(stratus=StratusLayer(shown=False))
    assert a.visibility(900) == a.visibility(10000) == a.general_visibility


@given(st.floats(min_value=0, max_value=3000), st.floats(min_value=0, max_value=3000))
def test_visibility_is_continuous(h, dh):
    # no jumps anywhere: a small climb changes the range by a small factor
    h2 = h + min(dh, 0.5)
    v1, v2 = ATM.visibility(h), ATM.visibility(h2)
    assert 0.9 < v2 / v1 < 1.1


def test_visibility_descends_monotonically_into_the_layer():
    hs = [300 + i for i in range(0, 401)]
    vs = [ATM.visibility(h) for h in hs]
    assert all(b <= a * (1 + 1e-12) for a, b in zip(vs, vs[1:], strict=False))
    assert vs[0] / vs[-1] > 1000


def test_fog_colour_blends_between_bottom_and_top_inside():
    a = Atmosphere(
        stratus=StratusLayer(
            shown=True, bottom=700, top=1200, bottom_color=(0, 0, 0), top_color=(1, 1, 1)
        )
    )
    assert a.fog_color(700)[0] == pytest.approx(0)
    assert a.fog_color(950)[0] == pytest.approx(0.5)
    assert a.fog_color(1200)[0] == pytest.approx(1)
    assert a.fog_color(100) == a.haze_color


def test_thickness_change_split_equally_between_boundaries():
    out = change_thickness(StratusLayer(shown=True, bottom=700, top=1300), 100, BATTLEFIELD_LIMITS)
    assert (out.bottom, out.top) == (650, 1350)
    out = change_thickness(out, -100, BATTLEFIELD_LIMITS)
    assert (out.bottom, out.top) == (700, 1300)


def test_thickness_change_clamped_at_the_top_limit_moves_the_bottom_more():
    layer = StratusLayer(shown=True, bottom=1380, top=1950)  # 570 m thick, top 30 m under 1980
    out = change_thickness(layer, 100, BATTLEFIELD_LIMITS)
    assert out.top == 1980  # stopped at its limit (would have been 2000)
    assert out.thickness == 670  # the requested thickness holds
    assert out.bottom == 1310  # the bottom moved by the rest: 70 m instead of 50


def test_thickness_change_clamped_at_the_bottom_limit_moves_the_top_more():
    layer = StratusLayer(shown=True, bottom=520, top=1100)
    out = change_thickness(layer, 100, BATTLEFIELD_LIMITS)
    assert out.bottom == 500 and out.thickness == 680 and out.top == 1180


def test_thickness_stays_within_500_and_1000():
    layer = StratusLayer(shown=True, bottom=700, top=1650)
    assert change_thickness(layer, 100, BATTLEFIELD_LIMITS).thickness == 1000
    thin = StratusLayer(shown=True, bottom=700, top=1250)
    assert change_thickness(thin, -100, BATTLEFIELD_LIMITS).thickness == 500


def test_moving_the_layer_keeps_thickness_and_stops_at_limits():
    layer = StratusLayer(shown=True, bottom=1300, top=1900)
    up = move_layer(layer, 200, BATTLEFIELD_LIMITS)
    assert (up.bottom, up.top) == (1380, 1980)  # top at its limit, bottom the thickness below
    down = move_layer(StratusLayer(shown=True, bottom=600, top=1200), -300, BATTLEFIELD_LIMITS)
    assert (down.bottom, down.top) == (500, 1100)
    free = move_layer(StratusLayer(shown=True, bottom=600, top=1200), -300, FREE_LIMITS)
    assert (free.bottom, free.top) == (300, 900)


def test_transition_zones_re_placed_150_m_after_every_change():
    layer = StratusLayer(shown=True, bottom=700, top=1200, zone_below=400, zone_above=20)
    for out in (
        move_layer(layer, 50, BATTLEFIELD_LIMITS),
        change_thickness(layer, 100, BATTLEFIELD_LIMITS),
        constrain(layer, BATTLEFIELD_LIMITS),
    ):
        assert (out.zone_below, out.zone_above) == (150, 150)
    assert change_zone(layer, "below", 50, BATTLEFIELD_LIMITS).zone_below == 150
    assert change_zone(layer, "below", 50, FREE_LIMITS).zone_below == 450


@given(
    st.floats(min_value=500, max_value=1480),
    st.floats(min_value=500, max_value=1000),
    st.sampled_from([-300.0, -100.0, -50.0, 50.0, 100.0, 300.0]),
    st.booleans(),
)
def test_battlefield_limits_always_hold(bottom, thickness, delta, thicken):
    layer = constrain(
        StratusLayer(shown=True, bottom=bottom, top=bottom + thickness), BATTLEFIELD_LIMITS
    )
    out = (
        change_thickness(layer, delta, BATTLEFIELD_LIMITS)
        if thicken
        else move_layer(layer, delta, BATTLEFIELD_LIMITS)
    )
    assert out.bottom >= 500 - 1e-6 and out.top <= 1980 + 1e-6
    assert 500 - 1e-6 <= out.thickness <= 1000 + 1e-6
    expected = min(1000, max(500, layer.thickness + delta)) if thicken else layer.thickness
    assert out.thickness == pytest.approx(expected)


def test_layer_changes_only_while_shown():
    hidden = StratusLayer(shown=False)
    for change in (
        lambda: move_layer(hidden, 50, BATTLEFIELD_LIMITS),
        lambda: change_thickness(hidden, 100, BATTLEFIELD_LIMITS),
        lambda: change_color(hidden, "top", 0, 0.1),
        lambda: change_zone(hidden, "above", 50, FREE_LIMITS),
    ):
        with pytest.raises(LayerHidden):
            change()


def test_colour_steps():
    out = change_color(StratusLayer(shown=True, top_color=(0.9, 0.9, 0.9)), "top", 2, 0.1)
    assert out.top_color == (0.9, 0.9, 1.0)
    assert change_color(out, "top", 2, 0.1).top_color == (0.9, 0.9, 1.0)


def test_a_layer_down_in_the_fog_still_closes_the_view():
    a = Atmosphere(fog_top=400, stratus=StratusLayer(shown=True, bottom=100, top=300))
    assert a.visibility(200) == a.stratus.visibility
    assert a.visibility(20) < a.fog_visibility * 1.5  # under the layer, the ground fog limits
