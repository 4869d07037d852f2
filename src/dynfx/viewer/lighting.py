"""Light for the models, their fragments and the effects: the sun, the sky, the ground's bounce.

Fixed-function lights, per vertex (the software renderer shades every fragment on the CPU):

- the **sun**, a directional light placed by Panda3D's heading and pitch (``sun_hpr``, the same
  the terrain is lit by in the battlefield), the direct light;
- the **ambient** light, what every face receives from the sky and the ground around it;
- the **sky**, a directional light from the zenith in the sky's blue, so faces turned up are
  lighter than the sides (a hemisphere light in two terms);
- the **bounce**, a weak directional light from below in the ground's colour, so the faces turned
  down are not flat black.

:class:`LightRig` makes the four lights and lights a node with them;
:meth:`LightRig.enable_shadows` makes the sun cast shadows (a shadow map: Panda3D's
generated shaders on the lit node, per pixel), which is worth its cost in the blowup harness's
small scenes and is off by default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

RGB = tuple[float, float, float]


@dataclass(frozen=True)
class Lighting:
    """The colours and the sun's direction of a view's light (see the module's doc)."""

    sun_hpr: tuple[float, float, float] = (35.0, -55.0, 0.0)
    sun: RGB = (0.9, 0.88, 0.8)
    ambient: RGB = (0.3, 0.31, 0.34)
    sky: RGB = (0.14, 0.16, 0.2)
    bounce: RGB = (0.09, 0.08, 0.06)

    def sun_direction(self) -> np.ndarray:
        """Unit vector (world, z up) towards the sun: the light shines along its opposite."""
        h, p = math.radians(self.sun_hpr[0]), math.radians(self.sun_hpr[1])
        # Panda3D: a node of heading h and pitch p looks along (-sin h cos p, cos h cos p, sin p)
        shine = np.array([-math.sin(h) * math.cos(p), math.cos(h) * math.cos(p), math.sin(p)])
        out: np.ndarray = -shine
        return out

    def brightness(self, normal: np.ndarray) -> np.ndarray:
        """The light (rgb) a face of unit ``normal`` receives, as the fixed-function lights give
        it (for tests and for matching colours)."""
        n = np.asarray(normal, dtype=np.float64)
        up = float(n[2])
        sun = max(float(np.dot(n, self.sun_direction())), 0.0)
        light: np.ndarray = (
            np.array(self.ambient)
            + np.array(self.sun) * sun
            + np.array(self.sky) * max(up, 0.0)
            + np.array(self.bounce) * max(-up, 0.0)
        )
        return light


# Shadows: the generated shaders of Panda3D 1.10 are Cg, which Mesa's core profile cannot run,
# so the lit node gets this GLSL pair: the light per vertex as the fixed-function pipeline
# computes it, the sun's part of it split off and multiplied per pixel by the shadow map.
_SHADOW_VERT = """
#version 330
uniform mat4 p3d_ModelViewProjectionMatrix;
uniform mat4 p3d_ModelViewMatrix;
uniform mat3 p3d_NormalMatrix;
uniform struct p3d_LightSourceParameters {
    vec4 color;
    vec4 position;
    sampler2DShadow shadowMap;
    mat4 shadowViewMatrix;
} p3d_LightSource[3];
uniform struct p3d_LightModelParameters {
    vec4 ambient;
} p3d_LightModel;
uniform vec4 p3d_ColorScale;
in vec4 p3d_Vertex;
in vec3 p3d_Normal;
in vec4 p3d_Color;
in vec2 p3d_MultiTexCoord0;
out vec2 v_uv;
out vec4 v_colour;
out vec3 v_rest;
out vec3 v_sun;
out vec4 v_shadow;
void main() {
    vec4 view = p3d_ModelViewMatrix * p3d_Vertex;
    gl_Position = p3d_ModelViewProjectionMatrix * p3d_Vertex;
    vec3 n = normalize(p3d_NormalMatrix * p3d_Normal);
    v_rest = p3d_LightModel.ambient.rgb;
    for (int i = 1; i < 3; ++i) {
        v_rest += p3d_LightSource[i].color.rgb
                  * max(dot(n, normalize(p3d_LightSource[i].position.xyz)), 0.0);
    }
    v_sun = p3d_LightSource[0].color.rgb
            * max(dot(n, normalize(p3d_LightSource[0].position.xyz)), 0.0);
    v_shadow = p3d_LightSource[0].shadowViewMatrix * view;
    v_colour = p3d_Color * p3d_ColorScale;
    v_uv = p3d_MultiTexCoord0;
}
"""
_SHADOW_FRAG = """
#version 330
uniform sampler2D p3d_Texture0;
uniform struct p3d_LightSourceParameters {
    vec4 color;
    vec4 position;
    sampler2DShadow shadowMap;
    mat4 shadowViewMatrix;
} p3d_LightSource[3];
in vec2 v_uv;
in vec4 v_colour;
in vec3 v_rest;
in vec3 v_sun;
in vec4 v_shadow;
out vec4 frag;
void main() {
    vec4 base = v_colour * texture(p3d_Texture0, v_uv);
    vec4 sc = v_shadow;
    sc.z -= 0.002 * sc.w;  // bias: no acne on the lit faces
    float lit = textureProj(p3d_LightSource[0].shadowMap, sc);
    frag = vec4(base.rgb * (v_rest + v_sun * lit), base.a);
}
"""


#: the camera-mask bit of the sun's shadow camera: what is hidden from it casts no shadow
SHADOW_BIT = 5


def shadow_mask() -> Any:
    from panda3d.core import BitMask32

    return BitMask32.bit(SHADOW_BIT)


class LightRig:
    """The four lights of a :class:`Lighting` under ``parent`` (usually ``render``)."""

    def __init__(self, parent: Any, lighting: Lighting | None = None, name: str = "light") -> None:
        from panda3d.core import AmbientLight, DirectionalLight

        self.lighting = lighting or Lighting()
        lt = self.lighting
        self.root = parent.attachNewNode(f"{name}-rig")
        sun = DirectionalLight(f"{name}-sun")
        sun.setColor((*lt.sun, 1.0))
        self.sun = self.root.attachNewNode(sun)
        self.sun.setHpr(*lt.sun_hpr)
        amb = AmbientLight(f"{name}-ambient")
        amb.setColor((*lt.ambient, 1.0))
        self.ambient = self.root.attachNewNode(amb)
        sky = DirectionalLight(f"{name}-sky")
        sky.setColor((*lt.sky, 1.0))
        self.sky = self.root.attachNewNode(sky)
        self.sky.setHpr(0.0, -90.0, 0.0)  # shining straight down
        bounce = DirectionalLight(f"{name}-bounce")
        bounce.setColor((*lt.bounce, 1.0))
        self.bounce = self.root.attachNewNode(bounce)
        self.bounce.setHpr(0.0, 90.0, 0.0)  # shining straight up
        self.lights = [self.sun, self.ambient, self.sky, self.bounce]
        self.shadows = False

    def light(self, node: Any) -> Any:
        """Light ``node`` (and what hangs under it) with the rig; returns it."""
        for light in self.lights:
            node.setLight(light)
        return node

    def enable_shadows(
        self, node: Any, centre: tuple[float, float, float], extent: float, size: int = 1024
    ) -> None:
        """Shadows from the sun over a square of ``extent`` metres about ``centre``, for ``node``
        and what hangs under it (a GLSL shader there). :meth:`no_shadow` takes a node (a ground,
        the effects) out of the shadow map."""
        from panda3d.core import Shader

        sun = self.sun.node()
        sun.setCameraMask(shadow_mask())
        lens = sun.getLens()
        lens.setFilmSize(extent, extent)
        lens.setNearFar(-2.0 * extent, 2.0 * extent)
        self.sun.setPos(*centre)
        sun.setShadowCaster(True, size, size)
        # the sun first among the directional lights the shader reads (ambient comes apart)
        sun.setPriority(3)
        self.sky.node().setPriority(2)
        self.bounce.node().setPriority(1)
        node.setShader(Shader.make(Shader.SL_GLSL, _SHADOW_VERT, _SHADOW_FRAG), 1)
        self.shadows = True

    @staticmethod
    def no_shadow(node: Any) -> None:
        """``node`` casts no shadow (it is not drawn into the sun's shadow map)."""
        node.hide(shadow_mask())


__all__ = ["RGB", "SHADOW_BIT", "LightRig", "Lighting", "shadow_mask"]
