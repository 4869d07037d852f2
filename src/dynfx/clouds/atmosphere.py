"""The layered atmosphere and its stratus layer (thesis IV.C; Performer's pfEarthSky, Figure 10).

From the ground up: the fog layer (visibility grows as it thins with altitude), general visibility,
the lower transition zone, the cloud layer (near-zero visibility), the upper transition zone and clear
sky. :meth:`Atmosphere.visibility` gives the visibility range for an eye at an altitude; viewers set
their fog from it, so flying into the layer closes the view smoothly (the zones interpolate in
log-visibility with a smoothstep, so the range is continuous and changes without kinks).

The stratus layer's controls are pure functions returning a new layer. With limits (the thesis's
NPSNET section: top <= 1980 m, bottom >= 500 m, thickness 500..1000 m, transition zones 150 m) a
change that would push a boundary past its limit stops that boundary at the limit and moves the other
so that the requested thickness holds; the transition zones are re-placed after every change.
Layer parameters change only while the layer is shown (:class:`LayerHidden` otherwise).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

RGB = tuple[float, float, float]


class LayerHidden(ValueError):
    """A stratus change was asked for while the layer is not shown."""


@dataclass(frozen=True)
class StratusLimits:
    """Bounds a stratus layer is kept within; ``transition`` fixes both zone depths when set."""

    bottom_min: float
    top_max: float
    thickness_min: float
    thickness_max: float
    transition: float | None

    def clamp_thickness(self, thickness: float) -> float:
        return min(self.thickness_max, max(self.thickness_min, thickness))


# The thesis's battlefield (NPSNET) limits.
BATTLEFIELD_LIMITS = StratusLimits(
    bottom_min=500.0, top_max=1980.0, thickness_min=500.0, thickness_max=1000.0, transition=150.0
)
# The modeler's own bounds when battlefield limits are switched off: anything physically sensible.
FREE_LIMITS = StratusLimits(
    bottom_min=0.0, top_max=20000.0, thickness_min=10.0, thickness_max=10000.0, transition=None
)


@dataclass(frozen=True)
class StratusLayer:
    """A uniform sheet of cloud between ``bottom`` and ``top`` metres, with transition zones."""

    shown: bool = False
    bottom: float = 700.0
    top: float = 1200.0
    top_color: RGB = (0.9, 0.9, 0.9)
    bottom_color: RGB = (0.6, 0.6, 0.6)
    zone_below: float = 150.0  # depth of the lower transition zone, under ``bottom``
    zone_above: float = 150.0  # depth of the upper transition zone, over ``top``
    visibility: float = 15.0  # metres, inside the layer (near zero)

    @property
    def thickness(self) -> float:
        return self.top - self.bottom


def _require_shown(layer: StratusLayer) -> None:
    if not layer.shown:
        raise LayerHidden("the stratus layer is hidden: show it first to change it")


def _place(
    layer: StratusLayer, bottom: float, thickness: float, limits: StratusLimits
) -> StratusLayer:
    """Put the layer at ``bottom`` with ``thickness``, stopping a boundary at its limit (the thesis)."""
    thickness = limits.clamp_thickness(thickness)
    top = bottom + thickness
    if top > limits.top_max:
        top = limits.top_max
        bottom = top - thickness
    if bottom < limits.bottom_min:
        bottom = limits.bottom_min
        top = min(limits.top_max, bottom + thickness)
    zones: dict[str, Any] = {}
    if limits.transition is not None:
        zones = {"zone_below": limits.transition, "zone_above": limits.transition}
    return replace(layer, bottom=round(bottom, 6), top=round(top, 6), **zones)


def constrain(layer: StratusLayer, limits: StratusLimits) -> StratusLayer:
    """The layer moved inside ``limits`` (bottom kept where possible), zones re-placed."""
    return _place(layer, layer.bottom, layer.thickness, limits)


def move_layer(layer: StratusLayer, dz: float, limits: StratusLimits) -> StratusLayer:
    """Move both boundaries by ``dz`` (thickness kept); a boundary meeting its limit stops there."""
    _require_shown(layer)
    return _place(layer, layer.bottom + dz, layer.thickness, limits)


def change_thickness(layer: StratusLayer, delta: float, limits: StratusLimits) -> StratusLayer:
    """Thicken by ``delta``, split equally: +100 m is top +50 m, bottom -50 m (then the limits)."""
    _require_shown(layer)
    thickness = limits.clamp_thickness(layer.thickness + delta)
    half = (thickness - layer.thickness) / 2.0
    top, bottom = layer.top + half, layer.bottom - half
    if top > limits.top_max:
        top = limits.top_max
        bottom = top - thickness
    if bottom < limits.bottom_min:
        bottom = limits.bottom_min
    return _place(layer, bottom, thickness, limits)


def change_zone(
    layer: StratusLayer, which: str, delta: float, limits: StratusLimits
) -> StratusLayer:
    """Deepen the ``below`` or ``above`` transition zone by ``delta`` (fixed under battlefield limits)."""
    _require_shown(layer)
    if limits.transition is not None:
        return _place(layer, layer.bottom, layer.thickness, limits)
    name = "zone_below" if which == "below" else "zone_above"
    value = max(0.0, min(5000.0, getattr(layer, name) + delta))
    if which == "below":
        value = min(value, layer.bottom)
    kw: dict[str, Any] = {name: round(value, 6)}
    return replace(layer, **kw)


def change_color(layer: StratusLayer, which: str, channel: int, delta: float) -> StratusLayer:
    """Step one RGB component of the ``top`` or ``bottom`` colour by ``delta`` (0..1, 0.1 grid)."""
    _require_shown(layer)
    name = "top_color" if which == "top" else "bottom_color"
    rgb = list(getattr(layer, name))
    rgb[channel] = round(min(1.0, max(0.0, rgb[channel] + delta)), 1)
    kw: dict[str, Any] = {name: (rgb[0], rgb[1], rgb[2])}
    return replace(layer, **kw)


def _smooth_log(a: float, b: float, f: float) -> float:
    """Between visibilities ``a`` (f=0) and ``b`` (f=1), smoothstep in log space."""
    f = min(1.0, max(0.0, f))
    s = f * f * (3.0 - 2.0 * f)
    return math.exp(math.log(a) + (math.log(b) - math.log(a)) * s)


def _mix(a: RGB, b: RGB, f: float) -> RGB:
    f = min(1.0, max(0.0, f))
    return (a[0] + (b[0] - a[0]) * f, a[1] + (b[1] - a[1]) * f, a[2] + (b[2] - a[2]) * f)


@dataclass(frozen=True)
class Atmosphere:
    """pfEarthSky's layered model. Distances and heights in metres, colours RGB 0..1."""

    fog_visibility: float = 4000.0  # at the ground
    fog_top: float = 200.0  # the fog layer thins out up to here
    general_visibility: float = 30000.0
    clear_visibility: float = 60000.0  # above the cloud layer
    haze_color: RGB = (0.72, 0.78, 0.85)
    sky_color: RGB = (0.53, 0.70, 0.92)
    ground_color: RGB = (0.36, 0.42, 0.28)
    stratus: StratusLayer = StratusLayer()

    def visibility(self, altitude: float) -> float:
        """The visibility range (metres) for an eye at ``altitude`` metres.

        The nearer of two limits: the ground fog's (thinning up to ``fog_top``) and the cloud
        layer's (general visibility below it, near zero inside, clear sky above).
        """
        h = float(altitude)
        fog = math.inf
        if h < self.fog_top:
            fog = _smooth_log(self.fog_visibility, self.general_visibility, h / self.fog_top)
        return min(fog, self._layer_visibility(h))

    def _layer_visibility(self, h: float) -> float:
        s = self.stratus
        if not s.shown:
            return self.general_visibility
        low = s.bottom - s.zone_below
        if h < low:
            return self.general_visibility
        if h < s.bottom:
            return _smooth_log(self.general_visibility, s.visibility, (h - low) / s.zone_below)
        if h <= s.top:
            return s.visibility
        if s.zone_above > 0 and h < s.top + s.zone_above:
            return _smooth_log(s.visibility, self.clear_visibility, (h - s.top) / s.zone_above)
        return self.clear_visibility

    def fog_color(self, altitude: float) -> RGB:
        """The colour distant things fade to for an eye at ``altitude``."""
        s = self.stratus
        if not s.shown:
            return self.haze_color
        h = float(altitude)
        inside = _mix(s.bottom_color, s.top_color, (h - s.bottom) / max(s.thickness, 1e-9))
        if h < s.bottom - s.zone_below:
            return self.haze_color
        if h < s.bottom:
            return _mix(
                self.haze_color, inside, (h - (s.bottom - s.zone_below)) / max(s.zone_below, 1e-9)
            )
        if h <= s.top:
            return inside
        if h < s.top + s.zone_above:
            return _mix(inside, self.haze_color, (h - s.top) / max(s.zone_above, 1e-9))
        return self.haze_color

    def with_stratus(self, layer: StratusLayer) -> Atmosphere:
        return replace(self, stratus=layer)
