"""The sky: a gradient dome with the sun's disc, behind everything.

:class:`SkyNode` is a dome around the camera (it moves with the camera but keeps the world's
orientation) coloured by direction: the haze colour at the horizon (the
fog colour :func:`dynfx.viewer.atmosphere.apply_atmosphere` sets, so the fogged far ground meets
the sky without a seam), a deeper blue towards the zenith, below the horizon the haze, and the sun:
a disc, its aureole and a wide glow, at the sun's direction (the one that lights the clouds,
:func:`dynfx.clouds.puff.sun_direction` of the design's light). Under or inside a stratus layer, or
in thick fog, the sky is overcast: the fog's colour, without the sun.

Software GL shades every pixel on the CPU, so the sky is cheap per pixel: the dome's colour is
computed at its few hundred vertices and interpolated, only the sun's small square computes its
disc and aureole per pixel, and both are drawn at the far plane after the opaque scene (a bin
between the opaque and the transparent ones, depth test less-or-equal, no depth writes), so that
only the pixels where the sky shows are drawn at all. :func:`apply_atmosphere` updates it every
frame once it is installed (``SkyNode(base, sun)`` registers itself on ``base``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt

from dynfx.clouds.atmosphere import Atmosphere

RGB = tuple[float, float, float]

#: the sun's disc: angular radius (degrees; the real sun is 0.27, drawn larger to be seen)
SUN_RADIUS_DEG = 0.8
#: the zenith's colour is the atmosphere's sky colour times this (deeper than the flat sky was)
ZENITH_TINT: RGB = (0.72, 0.84, 1.0)
SUN_DISC: RGB = (1.0, 0.98, 0.92)
#: the dome's radius (metres): beyond any camera's near plane (it is drawn at the far plane)
CUBE_M = 20.0

# The dome: its colour is computed per vertex (a few hundred; llvmpipe shades every pixel on the
# CPU, so the pixels only interpolate). Drawn at the far plane (z = w) after the opaque scene with
# a less-or-equal depth test, so only the pixels where the sky shows are drawn at all.
_DOME_VERT = """
#version 330
uniform mat4 p3d_ModelViewProjectionMatrix;
uniform vec3 sky_zenith;
uniform vec3 sky_horizon;
uniform vec3 sun_dir;
uniform vec3 sun_color;
uniform float overcast;     // 0 clear .. 1 overcast (the fog's colour, no sun)
uniform vec4 fog_color;
uniform int at_far;
in vec4 p3d_Vertex;
out vec3 v_color;
void main() {
    vec3 d = normalize(p3d_Vertex.xyz);  // the dome keeps the world's orientation
    // the haze thins fast above the horizon, then the blue deepens to the zenith
    vec3 c = mix(sky_horizon, sky_zenith, pow(max(d.z, 0.0), 0.45));
    c += sun_color * (0.10 * pow(max(dot(d, sun_dir), 0.0), 6.0));  // the sun's wide glow
    v_color = mix(c, fog_color.rgb, overcast);
    vec4 p = p3d_ModelViewProjectionMatrix * p3d_Vertex;
    gl_Position = at_far == 1 ? p.xyww : p;
}
"""
_DOME_FRAG = """
#version 330
in vec3 v_color;
out vec4 frag;
void main() {
    frag = vec4(v_color, 1.0);
}
"""
# The sun: a small square about its direction, blended over the dome: its aureole and its disc.
_SUN_VERT = """
#version 330
uniform mat4 p3d_ModelViewProjectionMatrix;
uniform int at_far;
in vec4 p3d_Vertex;
out vec3 v_dir;
void main() {
    v_dir = p3d_Vertex.xyz;
    vec4 p = p3d_ModelViewProjectionMatrix * p3d_Vertex;
    gl_Position = at_far == 1 ? p.xyww : p;
}
"""
_SUN_FRAG = """
#version 330
uniform vec3 sun_dir;
uniform vec3 sun_color;
uniform vec2 sun_edge;      // cos of the disc's outer and inner edge angles
uniform float overcast;
in vec3 v_dir;
out vec4 frag;
void main() {
    float mu = dot(normalize(v_dir), sun_dir);
    float a = 0.35 * pow(max(mu, 0.0), 90.0) + smoothstep(sun_edge.x, sun_edge.y, mu);
    frag = vec4(sun_color, clamp(a, 0.0, 1.0) * (1.0 - overcast));
}
"""
#: the sun's square reaches this far from its middle (degrees): its aureole's extent
SUN_SQUARE_DEG = 14.0
#: the dome's rings (elevation, degrees) and segments: fine near the horizon, where it changes
DOME_RINGS = (-90.0, -8.0, -2.0, 0.0, 1.5, 4.0, 8.0, 14.0, 22.0, 32.0, 45.0, 60.0, 75.0, 90.0)
DOME_SEGMENTS = 36


def sky_colours(atmosphere: Atmosphere, haze: RGB) -> tuple[RGB, RGB]:
    """(zenith, horizon) colours of a clear sky whose horizon is ``haze`` (the fog's colour)."""
    z = atmosphere.sky_color
    zenith = (z[0] * ZENITH_TINT[0], z[1] * ZENITH_TINT[1], min(1.0, z[2] * ZENITH_TINT[2]))
    return zenith, haze


def sky_colour(
    direction: npt.ArrayLike,
    atmosphere: Atmosphere,
    sun: npt.ArrayLike,
    haze: RGB | None = None,
    sun_color: RGB = SUN_DISC,
) -> npt.NDArray[np.float64]:
    """The clear sky's colour (n, 3) in world ``direction`` (n, 3), as the shaders compute it
    (the dome's per vertex: between its vertices the screen interpolates; the reference for
    tests)."""
    d = np.atleast_2d(np.asarray(direction, dtype=np.float64))
    d = d / np.linalg.norm(d, axis=1, keepdims=True)
    s = np.asarray(sun, dtype=np.float64)
    s = s / np.linalg.norm(s)
    zenith, horizon = sky_colours(atmosphere, haze or atmosphere.haze_color)
    up = np.maximum(d[:, 2], 0.0) ** 0.45
    c = np.asarray(horizon) + (np.asarray(zenith) - np.asarray(horizon)) * up[:, None]
    mu = d @ s
    m = np.maximum(mu, 0.0)
    c = c + np.asarray(sun_color) * (0.10 * m**6)[:, None]
    lo, hi = sun_edge()
    t = np.clip((mu - lo) / (hi - lo), 0.0, 1.0)
    a = np.clip(0.35 * m**90 + t * t * (3.0 - 2.0 * t), 0.0, 1.0)
    out: npt.NDArray[np.float64] = c + (np.asarray(sun_color) - c) * a[:, None]
    return out


def sun_edge() -> tuple[float, float]:
    """Cosines of the angles of the disc's soft edge (outer, inner): 0.15 degrees either side."""
    return (
        math.cos(math.radians(SUN_RADIUS_DEG + 0.15)),
        math.cos(math.radians(SUN_RADIUS_DEG - 0.15)),
    )


def _geom_node(name: str, verts: npt.NDArray[np.float32], tris: npt.NDArray[np.int32]) -> Any:
    from panda3d.core import Geom, GeomNode, GeomTriangles, GeomVertexData, GeomVertexFormat

    vdata = GeomVertexData(name, GeomVertexFormat.getV3(), Geom.UHStatic)
    vdata.uncleanSetNumRows(len(verts))
    memoryview(vdata.modifyArray(0)).cast("B")[:] = np.ascontiguousarray(verts).tobytes()
    prim = GeomTriangles(Geom.UHStatic)
    for a, b, c in tris.tolist():
        prim.addVertices(a, b, c)
    geom = Geom(vdata)
    geom.addPrimitive(prim)
    node = GeomNode(name)
    node.addGeom(geom)
    return node


def dome_mesh(radius: float) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.int32]]:
    """Vertices (v, 3) and triangles (t, 3) of the sky's sphere of ``radius`` (rings of
    :data:`DOME_RINGS`, :data:`DOME_SEGMENTS` segments)."""
    el = np.radians(np.array(DOME_RINGS))
    az = np.linspace(0.0, 2.0 * math.pi, DOME_SEGMENTS, endpoint=False)
    E, A = np.meshgrid(el, az, indexing="ij")
    verts = np.stack([np.cos(E) * np.cos(A), np.cos(E) * np.sin(A), np.sin(E)], axis=-1)
    n = DOME_SEGMENTS
    tris = []
    for r in range(len(el) - 1):
        for k in range(n):
            a, b = r * n + k, r * n + (k + 1) % n
            tris += [(a, b, b + n), (a, b + n, a + n)]
    out = (verts.reshape(-1, 3) * radius).astype(np.float32)
    return out, np.array(tris, dtype=np.int32)


def sun_square(sun: npt.ArrayLike, radius: float) -> npt.NDArray[np.float32]:
    """The sun's square's four corners (4, 3) on the sphere's tangent plane at ``sun``."""
    s = np.asarray(sun, dtype=np.float64).reshape(3)
    s = s / np.linalg.norm(s)
    side = np.cross(s, [0.0, 0.0, 1.0])
    if np.linalg.norm(side) < 1e-6:
        side = np.array([1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    up = np.cross(side, s)
    h = math.tan(math.radians(SUN_SQUARE_DEG))
    mid = s * radius * 0.98  # just inside the dome
    corners = [
        mid + radius * h * (i * side + j * up) for i, j in ((-1, -1), (1, -1), (1, 1), (-1, 1))
    ]
    return np.array(corners, dtype=np.float32)


class SkyNode:
    """The sky around ``base``'s camera (see the module's doc).

    ``sun``: the unit vector towards the sun (world X east, Y north, Z up). ``camera_mask``: the
    cameras that draw it (default: the main camera's mask now; a
    :class:`~dynfx.viewer.puffs.LowResolutionPass` made before it keeps its own camera off it).
    ``behind``: draw it first, under everything (for views whose ground is drawn without depth,
    as the winds view's flat cards are) instead of after the opaque scene, where it fills only the
    pixels nothing else covered.
    """

    BIN = "dynfx-sky"

    def __init__(
        self,
        base: Any,
        sun: npt.ArrayLike,
        atmosphere: Atmosphere | None = None,
        camera_mask: Any = None,
        sun_color: RGB = SUN_DISC,
        behind: bool = False,
    ) -> None:
        from panda3d.core import (
            BitMask32,
            CullBinManager,
            DepthTestAttrib,
            Shader,
            TransparencyAttrib,
        )

        from dynfx.viewer.atmosphere import default_fog_inputs

        self.base = base
        self.behind = behind
        default_fog_inputs(base.render)
        bins = CullBinManager.getGlobalPtr()
        if bins.findBin(self.BIN) < 0:  # after the opaque scene (20), before the clouds (30)
            bins.addBin(self.BIN, CullBinManager.BT_fixed, 25)
        self.root = base.camera.attachNewNode("sky")
        self.root.setCompass()  # the camera's position, the world's orientation
        verts, tris = dome_mesh(CUBE_M)
        self.dome = self.root.attachNewNode(_geom_node("sky-dome", verts, tris))
        self.dome.setShader(Shader.make(Shader.SL_GLSL, _DOME_VERT, _DOME_FRAG), 10)
        self._sun_node: Any = None
        self.sun = np.zeros(3)
        self._sun_shader = Shader.make(Shader.SL_GLSL, _SUN_VERT, _SUN_FRAG)
        self.root.setTwoSided(True)
        self.root.setLightOff(10)
        self.root.setFogOff(10)
        self.root.setDepthWrite(False)
        self.root.setTransparency(TransparencyAttrib.MNone)
        if behind:
            self.root.setDepthTest(False)
            self.root.setShaderInput("at_far", 0)
        else:
            self.root.setAttrib(DepthTestAttrib.make(DepthTestAttrib.MLessEqual))
            self.root.setShaderInput("at_far", 1)
        self.dome.setBin("background" if behind else self.BIN, -100 if behind else 0)
        self._transparency = TransparencyAttrib.MAlpha
        mask = base.cam.node().getCameraMask() if camera_mask is None else camera_mask
        self.root.hide(BitMask32.allOn())
        self.root.show(mask)
        self.root.setShaderInput("sun_color", tuple(float(v) for v in sun_color))
        self.root.setShaderInput("sun_edge", sun_edge())
        self.set_sun(sun)
        atm = atmosphere or Atmosphere()
        self.update(atm, atm.haze_color, 0.0)
        base._dynfx_sky = self

    def set_sun(self, sun: npt.ArrayLike) -> None:
        """Put the sun (its disc and glow) towards ``sun``."""
        from panda3d.core import TransparencyAttrib

        s = np.asarray(sun, dtype=np.float64).reshape(3)
        s = s / max(float(np.linalg.norm(s)), 1e-12)
        if self._sun_node is not None and np.allclose(s, self.sun):
            return
        self.sun = s
        self.root.setShaderInput("sun_dir", (float(s[0]), float(s[1]), float(s[2])))
        if self._sun_node is not None:
            self._sun_node.removeNode()
        quad = np.array([[0, 1, 2], [0, 2, 3]], dtype=np.int32)
        self._sun_node = self.root.attachNewNode(_geom_node("sky-sun", sun_square(s, CUBE_M), quad))
        self._sun_node.setShader(self._sun_shader, 10)
        self._sun_node.setTransparency(TransparencyAttrib.MAlpha, 20)
        self._sun_node.setBin("background" if self.behind else self.BIN, -99 if self.behind else 1)

    def update(self, atmosphere: Atmosphere, haze: RGB, overcast: float) -> None:
        """The sky for ``atmosphere`` with the horizon ``haze`` (the fog's colour at the eye's
        altitude) and ``overcast`` (0 clear .. 1 the fog's colour everywhere)."""
        zenith, horizon = sky_colours(atmosphere, haze)
        self.root.setShaderInput("sky_zenith", zenith)
        self.root.setShaderInput("sky_horizon", horizon)
        self.root.setShaderInput("overcast", float(min(1.0, max(0.0, overcast))))

    def remove(self) -> None:
        if getattr(self.base, "_dynfx_sky", None) is self:
            del self.base._dynfx_sky
        self.root.removeNode()


def sun_hpr(sun: npt.ArrayLike) -> tuple[float, float, float]:
    """The heading, pitch and roll of a Panda3D ``DirectionalLight`` that shines from ``sun``
    (a vector towards the sun): so that a scene's light and its sky's sun agree."""
    s = np.asarray(sun, dtype=np.float64).reshape(3)
    s = s / np.linalg.norm(s)
    d = -s  # the light travels away from the sun
    heading = math.degrees(math.atan2(-d[0], d[1]))
    pitch = math.degrees(math.atan2(d[2], math.hypot(d[0], d[1])))
    return (heading, pitch, 0.0)


__all__ = ["SkyNode", "sky_colour", "sky_colours", "sun_hpr"]
