"""The layered atmosphere on screen: fog from ``visibility(altitude)`` and the stratus layer.

:func:`apply_atmosphere` sets the scene's fog (Panda3D linear fog, fully opaque at the visibility
range for the eye's altitude, in the fog colour of that altitude) and the background colour, every
frame the eye moves: flying into the layer closes the view smoothly because the visibility does.
:class:`StratusNode` draws what pfEarthSky drew: the ground (its colour broken up by the terrain's
grass-and-soil detail texture), and the cloud layer's bottom and top as two wide sheets in their
colours, which the fog hides or reveals. A :class:`dynfx.viewer.sky.SkyNode`, once installed, is
updated here too: its horizon takes the fog's colour, and it is overcast under the layer.
"""

from __future__ import annotations

from typing import Any

from dynfx.clouds.atmosphere import Atmosphere

SHEET_HALF_WIDTH_M = 120_000.0
#: visibility (metres) below which fog hides the sky (the sky is the fog's colour at a quarter)
THICK_FOG_M = 2000.0

# The sheets are a few huge triangles: fixed-function fog, computed per vertex, would fog them
# completely, so they are fogged per fragment here, from the same inputs the puffs read.
_SHEET_VERT = """
#version 330
uniform mat4 p3d_ModelViewProjectionMatrix;
uniform mat4 p3d_ModelViewMatrix;
in vec4 p3d_Vertex;
out vec3 pos_view;
void main() {
    pos_view = (p3d_ModelViewMatrix * p3d_Vertex).xyz;
    gl_Position = p3d_ModelViewProjectionMatrix * p3d_Vertex;
}
"""
_SHEET_FRAG = """
#version 330
uniform vec4 fog_color;
uniform vec2 fog_range;  // start, end (metres from the eye)
uniform vec4 sheet_color;
uniform int fog_on;
in vec3 pos_view;
out vec4 frag;
void main() {
    vec4 c = sheet_color;
    if (fog_on == 1) {
        float f = clamp((fog_range.y - length(pos_view)) / max(fog_range.y - fog_range.x, 1e-3), 0.0, 1.0);
        c.rgb = mix(fog_color.rgb, c.rgb, f);
    }
    frag = c;
}
"""


# The ground card: the sheets' fog, the terrain's grass-and-soil detail (terrain_node.DETAIL_GLSL),
# unlit as before (its colour is the atmosphere's ground colour).
_GROUND_VERT = """
#version 330
uniform mat4 p3d_ModelViewProjectionMatrix;
uniform mat4 p3d_ModelViewMatrix;
uniform mat4 p3d_ModelMatrix;
in vec4 p3d_Vertex;
out vec3 pos_view;
out vec2 v_xy;
void main() {
    pos_view = (p3d_ModelViewMatrix * p3d_Vertex).xyz;
    v_xy = (p3d_ModelMatrix * p3d_Vertex).xy;
    gl_Position = p3d_ModelViewProjectionMatrix * p3d_Vertex;
}
"""
_GROUND_FRAG = """
#version 330
uniform vec4 fog_color;
uniform vec2 fog_range;
uniform vec4 sheet_color;
uniform int fog_on;
in vec3 pos_view;
in vec2 v_xy;
out vec4 frag;
%(detail)s
void main() {
    vec3 c = ground_albedo(sheet_color.rgb, v_xy);
    if (fog_on == 1) {
        float f = clamp((fog_range.y - length(pos_view)) / max(fog_range.y - fog_range.x, 1e-3), 0.0, 1.0);
        c = mix(fog_color.rgb, c, f);
    }
    frag = vec4(c, 1.0);
}
"""


def default_fog_inputs(render: Any) -> None:
    """Give ``render`` the fog shader inputs (fog off) unless an atmosphere has set them."""
    if render.getShaderInput("fog_on").getValueType() == 0:  # M_invalid: not set yet
        render.setShaderInput("fog_on", 0)
        render.setShaderInput("fog_color", (0.0, 0.0, 0.0, 1.0))
        render.setShaderInput("fog_range", (0.0, 1.0))


def _base_of(app_or_base: Any) -> Any:
    return getattr(app_or_base, "base", app_or_base)


def apply_atmosphere(app_or_base: Any, atmosphere: Atmosphere, eye_altitude: float) -> float:
    """Set fog and sky for an eye at ``eye_altitude``; returns the visibility range (metres)."""
    from panda3d.core import Fog

    base = _base_of(app_or_base)
    render = base.render
    vis = atmosphere.visibility(eye_altitude)
    color = atmosphere.fog_color(eye_altitude)
    fog = getattr(base, "_dynfx_fog", None)
    if fog is None:
        fog = Fog("dynfx-atmosphere")
        base._dynfx_fog = fog
        render.setFog(fog)
    fog.setColor(*color)
    # near-zero visibility inside the layer: begin fogging at once; outside, keep near things clear
    start = min(0.05 * vis, 200.0)
    fog.setLinearRange(start, vis)
    # our shaders fog per fragment from these inputs (read every frame, unlike p3d_Fog)
    render.setShaderInput("fog_on", 1)
    render.setShaderInput("fog_color", (*color, 1.0))
    render.setShaderInput("fog_range", (start, vis))
    s = atmosphere.stratus
    # under or in the layer the sky is overcast: the background is the fog's colour
    overcast = s.shown and eye_altitude <= s.top + s.zone_above
    if overcast or vis < atmosphere.general_visibility * 0.5:
        base.setBackgroundColor(*color, 1.0)
    else:
        base.setBackgroundColor(*atmosphere.sky_color, 1.0)
    sky = getattr(base, "_dynfx_sky", None)
    if sky is not None:  # a SkyNode (dynfx.viewer.sky): its horizon is the fog's colour
        # overcast under or in the layer; ground fog leaves the sky blue above it unless thick
        cover = 1.0 if overcast else min(1.0, max(0.0, (THICK_FOG_M - vis) / (0.75 * THICK_FOG_M)))
        sky.update(atmosphere, color, cover)
    lens = base.camLens
    lens.setFar(max(lens.getFar(), min(2.0 * SHEET_HALF_WIDTH_M, 4.0 * vis)))
    return vis


class StratusNode:
    """The ground and the stratus layer's two sheets, updated from an :class:`Atmosphere`."""

    def __init__(self, parent: Any, atmosphere: Atmosphere, ground: bool = True) -> None:
        from panda3d.core import CardMaker, Shader

        shader = Shader.make(Shader.SL_GLSL, _SHEET_VERT, _SHEET_FRAG)
        top = parent.getTop()
        default_fog_inputs(top)
        self.root = parent.attachNewNode("stratus")
        cm = CardMaker("sheet")
        w = SHEET_HALF_WIDTH_M
        cm.setFrame(-w, w, -w, w)
        self.bottom = self.root.attachNewNode(cm.generate())
        self.top = self.root.attachNewNode(cm.generate())
        for sheet in (self.bottom, self.top):
            sheet.setP(-90)  # the card lies in X-Z; turn it flat
            sheet.setTwoSided(True)
            sheet.setLightOff(1)
            sheet.setShader(shader, 1)
        self.ground = None
        if ground:
            from dynfx.viewer.terrain_node import DETAIL_FLAT, DETAIL_GLSL, set_detail

            self.ground = parent.attachNewNode(cm.generate())
            self.ground.setP(-90)
            self.ground.setTwoSided(True)
            self.ground.setLightOff(1)
            frag = _GROUND_FRAG % {"detail": DETAIL_GLSL}
            self.ground.setShader(Shader.make(Shader.SL_GLSL, _GROUND_VERT, frag), 1)
            set_detail(self.ground, DETAIL_FLAT)
        self.update(atmosphere)

    def update(self, atmosphere: Atmosphere) -> None:
        s = atmosphere.stratus
        if s.shown:
            self.root.show()
        else:
            self.root.hide()
        self.bottom.setZ(s.bottom)
        self.top.setZ(s.top)
        self.bottom.setShaderInput("sheet_color", (*s.bottom_color, 1.0))
        self.top.setShaderInput("sheet_color", (*s.top_color, 1.0))
        if self.ground is not None:
            self.ground.setShaderInput("sheet_color", (*atmosphere.ground_color, 1.0))

    @property
    def triangle_count(self) -> int:
        return (4 if self.root.isHidden() is False else 0) + (2 if self.ground is not None else 0)
