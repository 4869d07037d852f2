"""Fire, smoke, dust, scorch marks and missiles on screen.

The puffs of every effect in a view -- fireballs, smoke columns, dust, missile trails, motor
flames -- are drawn by one :class:`EffectPuffs`, a :class:`dynfx.viewer.puffs.PuffField` (one
instanced draw of camera-facing sprites, the puff texture, sorted back to front every frame) whose
shader reads each puff's colour, opacity, glow and additive share from two more buffer textures.
Lit puffs (smoke, dust) take the view's sun and ambient light on a sphere's normals, as the
clouds do; emissive puffs (fire) are their colour, brighter than white can show; the blend is
premultiplied (``one, one - alpha``), so one sorted draw mixes puffs that cover what is behind
(smoke) with puffs that add to it (fire).

:class:`EffectsLayer` keeps a view's effects: :class:`dynfx.explosions.effects.DetonationEffects`
advanced to their age every frame and dropped when they end (their scorch marks stay), and
missile :class:`~dynfx.explosions.particles.Trail` s fed with the missiles' positions.
:class:`ScorchNode` is a scorch mark draped on the ground; :func:`missile_geom` a missile's body.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from dynfx.explosions.effects import DetonationEffects, Scorch
from dynfx.explosions.particles import PuffFrame, Trail
from dynfx.viewer.lighting import Lighting
from dynfx.viewer.puffs import NEAR_CUT, PuffField

HeightFn = Callable[[np.ndarray, np.ndarray], np.ndarray]  # ground height at arrays x, y
#: the share of the puff texture's radius drawn (its alpha is under 0.05 beyond it)
SHRINK = 0.85

_VERT = """
#version 330
#define NEAR_CUT %(near)s
#define SHRINK %(shrink)s
uniform mat4 p3d_ModelViewMatrix;
uniform mat4 p3d_ProjectionMatrix;
uniform mat4 p3d_ModelViewMatrixInverse;
uniform samplerBuffer puff_data;
uniform samplerBuffer fx_colour;
uniform samplerBuffer fx_look;
uniform vec3 fx_sun_dir;
uniform vec3 fx_sun;
uniform vec3 fx_ambient;
uniform int fog_on;
uniform vec2 fog_range;
in vec4 p3d_Vertex;
in vec2 p3d_MultiTexCoord0;
out vec2 uv;
out vec4 v_colour;
out vec3 v_light;
out float v_glow;
out float v_add;
out float fog_f;
void main() {
    vec4 d = texelFetch(puff_data, gl_InstanceID);
    vec4 col = texelFetch(fx_colour, gl_InstanceID);
    vec4 look = texelFetch(fx_look, gl_InstanceID);
    // the texture's rim (alpha under 0.05 beyond 0.85 of its radius) is not drawn: less to fill
    uv = 0.5 + (p3d_MultiTexCoord0 - 0.5) * SHRINK;
    vec4 c = p3d_ModelViewMatrix * vec4(d.xyz, 1.0);
    float dc = length(c.xyz);
    float near_fade = clamp((dc - NEAR_CUT * d.w) / ((1.0 - NEAR_CUT) * d.w), 0.0, 1.0);
    // each puff turned by its own angle: no two look alike
    float ca = cos(look.z), sa = sin(look.z);
    vec2 xy = vec2(ca * p3d_Vertex.x - sa * p3d_Vertex.y, sa * p3d_Vertex.x + ca * p3d_Vertex.y);
    // pulled half a radius towards the eye: less of the sprite is cut off by the ground
    c.xyz += (-c.xyz / max(dc, 1e-3)) * min(0.5 * d.w, 0.5 * dc);
    c.xy += xy * (d.w * SHRINK);
    gl_Position = p3d_ProjectionMatrix * c;
    // lit as the sphere it stands for (corner normals bulge towards the eye), wrapped light
    vec3 n = normalize(mat3(p3d_ModelViewMatrixInverse) * normalize(vec3(0.7 * xy, 0.5)));
    float l = dot(n, fx_sun_dir);
    v_light = fx_ambient + fx_sun * (0.7 * max(l, 0.0) + 0.3 * (0.5 * l + 0.5));
    v_colour = vec4(col.rgb, col.a * near_fade);
    v_glow = look.x;
    v_add = look.y;
    fog_f = 1.0;
    if (fog_on == 1) {
        fog_f = clamp((fog_range.y - dc) / max(fog_range.y - fog_range.x, 1e-3), 0.0, 1.0);
    }
}
"""

_FRAG = """
#version 330
uniform sampler2D p3d_Texture0;
uniform vec4 fog_color;
in vec2 uv;
in vec4 v_colour;
in vec3 v_light;
in float v_glow;
in float v_add;
in float fog_f;
out vec4 frag;
void main() {
    vec4 tex = texture(p3d_Texture0, uv);
    float grain = clamp((tex.r - 0.29) / 0.31, 0.0, 1.0);  // the texture's grey: its noise
    float a = v_colour.a * tex.a;
    if (a < 0.02) {
        discard;  // nothing to blend: the framebuffer is not read
    }
    vec3 lit = v_colour.rgb * v_light * (0.7 + 0.6 * grain);
    vec3 hot = v_colour.rgb * (0.8 + 0.5 * grain) * (1.0 + 0.2 * v_glow);
    vec3 rgb = mix(lit, hot, v_glow);
    rgb = mix(fog_color.rgb, rgb, fog_f);
    frag = vec4(rgb * a, a * (1.0 - v_add));
}
"""


class EffectPuffs(PuffField):
    """A puff field of coloured puffs (see the module's doc); :meth:`show` draws a frame."""

    def __init__(
        self, parent: Any, max_puffs: int = 256, camera: Any = None, texture: Any = None
    ) -> None:
        from panda3d.core import ColorBlendAttrib, Shader

        from dynfx.viewer.puffs import load_puff_texture

        # bilinear, no mipmaps: fire and smoke are seen close, magnified, and the software
        # renderer fetches half the texels
        tex = texture if texture is not None else load_puff_texture(mipmaps=False)
        super().__init__(parent, max_puffs, texture=tex, form="sprite", camera=camera)
        np_ = self.nodepath
        np_.setName("effect-puffs")
        vert = _VERT % {"near": repr(NEAR_CUT), "shrink": repr(SHRINK)}
        np_.setShader(Shader.make(Shader.SL_GLSL, vert, _FRAG), 10)
        np_.setAttrib(
            ColorBlendAttrib.make(
                ColorBlendAttrib.MAdd,
                ColorBlendAttrib.OOne,
                ColorBlendAttrib.OOneMinusIncomingAlpha,
            ),
            10,
        )
        np_.setBin("fixed", 10)  # after the clouds (the transparent bin), far above
        self.set_light(Lighting())

    def _grow(self, capacity: int) -> None:
        from panda3d.core import GeomEnums, Texture

        super()._grow(capacity)
        colour = Texture("fx-colour")
        colour.setupBufferTexture(capacity, Texture.T_float, Texture.F_rgba32, GeomEnums.UH_dynamic)
        look = Texture("fx-look")
        look.setupBufferTexture(capacity, Texture.T_float, Texture.F_rgba32, GeomEnums.UH_dynamic)
        self._colour_buffer, self._look_buffer = colour, look
        self.nodepath.setShaderInput("fx_colour", colour)
        self.nodepath.setShaderInput("fx_look", look)

    def draw_through(self, low: Any) -> None:
        """Draw through a :class:`dynfx.viewer.puffs.LowResolutionPass` (a fraction of the
        window's pixels: what a fireball that fills the view costs on a software renderer). The
        pass's blend is replaced by this field's premultiplied one, into a premultiplied buffer
        (colour: one, one - alpha; alpha: one, one - alpha), which the pass lays over the scene."""
        from panda3d.core import ColorBlendAttrib

        low.attach(self)
        self.nodepath.setAttrib(
            ColorBlendAttrib.make(
                ColorBlendAttrib.MAdd,
                ColorBlendAttrib.OOne,
                ColorBlendAttrib.OOneMinusIncomingAlpha,
                ColorBlendAttrib.MAdd,
                ColorBlendAttrib.OOne,
                ColorBlendAttrib.OOneMinusIncomingAlpha,
            ),
            101,
        )

    def set_light(self, lighting: Lighting) -> None:
        """Light the lit puffs by ``lighting``'s sun, and its ambient and sky light."""
        from panda3d.core import LVecBase3f

        sun = lighting.sun_direction()
        amb = tuple(a + s for a, s in zip(lighting.ambient, lighting.sky, strict=True))
        self.nodepath.setShaderInput("fx_sun_dir", LVecBase3f(*map(float, sun)))
        self.nodepath.setShaderInput("fx_sun", LVecBase3f(*map(float, lighting.sun)))
        self.nodepath.setShaderInput("fx_ambient", LVecBase3f(*map(float, amb)))

    def show(self, frame: PuffFrame, turns: npt.ArrayLike | None = None) -> None:
        """Draw ``frame``'s puffs this frame (far ones first)."""
        self.update(frame.centres, frame.radii)
        o = self.order
        n = len(o)
        if not n:
            return
        look = np.zeros((len(frame), 4), dtype=np.float32)
        look[:, 0] = frame.glow
        look[:, 1] = frame.additive
        look[:, 2] = frame.turns if turns is None else np.asarray(turns, np.float32)
        for buf, arr in ((self._colour_buffer, frame.colours), (self._look_buffer, look)):
            data = np.ascontiguousarray(arr[o], dtype=np.float32)
            memoryview(buf.modifyRamImage()).cast("B")[: data.nbytes] = data.tobytes()

    def looks(self) -> npt.NDArray[np.float32]:
        """What the colour buffer holds now: (count, 4), in drawing order."""
        ram = np.frombuffer(bytes(self._colour_buffer.getRamImage()), np.float32).reshape(-1, 4)
        return ram[: self.count].copy()


def _float_format(normals: bool) -> Any:
    """Position (and normal) and an RGBA colour, all float32, in one array."""
    from panda3d.core import Geom, GeomVertexArrayFormat, GeomVertexFormat, InternalName

    arr = GeomVertexArrayFormat()
    arr.addColumn(InternalName.getVertex(), 3, Geom.NTFloat32, Geom.CPoint)
    if normals:
        arr.addColumn(InternalName.getNormal(), 3, Geom.NTFloat32, Geom.CNormal)
    arr.addColumn(InternalName.getColor(), 4, Geom.NTFloat32, Geom.CColor)
    return GeomVertexFormat.registerFormat(arr)


# ----- scorch marks --------------------------------------------------------------------------
#: rings of a scorch mark's mesh, as shares of the outline, and their opacity
_SCORCH_RINGS = (0.0, 0.35, 0.7, 1.0, 1.25, 1.5)
_SCORCH_ALPHA = (0.78, 0.72, 0.58, 0.36, 0.14, 0.0)
SCORCH_COLOUR = (0.045, 0.04, 0.035)
SINGED_COLOUR = (0.16, 0.13, 0.09)


def scorch_arrays(scorch: Scorch, height: HeightFn) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(vertices (v, 3), colours (v, 4), triangles (t, 3)) of a mark draped on the ground."""
    corners = len(scorch.outline)
    ang = 2.0 * math.pi * np.arange(corners) / corners
    out = np.array(scorch.outline)
    cx, cy, _ = scorch.centre
    verts, cols = [], []
    for ring, alpha in zip(_SCORCH_RINGS, _SCORCH_ALPHA, strict=True):
        r = scorch.radius * ring * out
        x, y = cx + r * np.cos(ang), cy + r * np.sin(ang)
        verts.append(np.stack([x, y, height(x, y) + 0.04], axis=1))
        c = SCORCH_COLOUR if ring <= 1.0 else SINGED_COLOUR
        cols.append(np.tile((*c, alpha), (corners, 1)))
    v = np.concatenate(verts)
    tris = []
    for i in range(len(_SCORCH_RINGS) - 1):
        a0, b0 = i * corners, (i + 1) * corners
        for j in range(corners):
            k = (j + 1) % corners
            tris += [(a0 + j, b0 + j, b0 + k), (a0 + j, b0 + k, a0 + k)]
    return v, np.concatenate(cols), np.array(tris, dtype=np.int32)


class ScorchNode:
    """A scorch mark draped on the ground, charcoal at its heart, singed at its edge."""

    def __init__(self, parent: Any, scorch: Scorch, height: HeightFn) -> None:
        from panda3d.core import (
            Geom,
            GeomNode,
            GeomTriangles,
            GeomVertexData,
            TransparencyAttrib,
        )

        v, c, t = scorch_arrays(scorch, height)
        vdata = GeomVertexData("scorch", _float_format(False), Geom.UHStatic)
        vdata.uncleanSetNumRows(len(v))
        block = np.concatenate([v, c], axis=1).astype(np.float32)
        memoryview(vdata.modifyArray(0)).cast("B")[:] = block.tobytes()
        prim = GeomTriangles(Geom.UHStatic)
        for a, b, d in t.tolist():
            prim.addVertices(a, b, d)
        geom = Geom(vdata)
        geom.addPrimitive(prim)
        node = GeomNode("scorch")
        node.addGeom(geom)
        self.path = parent.attachNewNode(node)
        self.path.setLightOff(1)
        self.path.setTwoSided(True)
        self.path.setTransparency(TransparencyAttrib.MAlpha)
        self.path.setDepthWrite(False)
        self.path.setDepthOffset(2)
        self.path.setBin("transparent", 0)

    def remove(self) -> None:
        self.path.removeNode()


# ----- missiles ------------------------------------------------------------------------------
MISSILE_LENGTH_M = 1.8  # about a Hellfire's
MISSILE_COLOUR = (0.42, 0.44, 0.38, 1.0)


def missile_geom(sides: int = 10) -> Any:
    """A missile's body along +y, ``MISSILE_LENGTH_M`` long, tail at 0: a cylinder, an ogive
    nose and four fins, with outward normals (lit by the scene's lights)."""
    from panda3d.core import Geom, GeomNode, GeomTriangles, GeomVertexData

    length, radius = MISSILE_LENGTH_M, 0.09
    body = 0.78 * length
    rows: list[tuple[float, ...]] = []
    tris: list[tuple[int, int, int]] = []

    def quad(
        a: tuple[float, ...],
        b: tuple[float, ...],
        c: tuple[float, ...],
        d: tuple[float, ...],
        n: tuple[float, float, float],
    ) -> None:
        base = len(rows)
        for p in (a, b, c, d):
            rows.append((*p, *n, *MISSILE_COLOUR))
        tris.extend([(base, base + 1, base + 2), (base, base + 2, base + 3)])

    rings = [(0.0, radius), (body, radius), (body + 0.12 * length, 0.8 * radius)]
    rings += [(body + 0.18 * length, 0.45 * radius), (length, 0.05 * radius)]
    for i in range(sides):
        a0, a1 = 2 * math.pi * i / sides, 2 * math.pi * (i + 1) / sides
        for (y0, r0), (y1, r1) in zip(rings, rings[1:], strict=False):
            am = 0.5 * (a0 + a1)
            slope = (r0 - r1) / max(y1 - y0, 1e-6)
            nv = np.array([math.cos(am), slope, math.sin(am)])
            n = tuple(float(x) for x in nv / np.linalg.norm(nv))
            quad(  # counter-clockwise seen from outside
                (r0 * math.cos(a0), y0, r0 * math.sin(a0)),
                (r1 * math.cos(a0), y1, r1 * math.sin(a0)),
                (r1 * math.cos(a1), y1, r1 * math.sin(a1)),
                (r0 * math.cos(a1), y0, r0 * math.sin(a1)),
                (n[0], n[1], n[2]),
            )
    span = 0.25
    for k in range(4):  # fins at the tail, both faces
        a = math.pi / 4 + k * math.pi / 2
        ca, sa = math.cos(a), math.sin(a)
        p0, p1 = (radius * ca, 0.0, radius * sa), (radius * ca, 0.25 * length, radius * sa)
        p2 = ((radius + span) * ca, 0.05 * length, (radius + span) * sa)
        p3 = ((radius + span) * ca, 0.0, (radius + span) * sa)
        side = (-sa, 0.0, ca)
        quad(p0, p3, p2, p1, side)
        quad(p0, p1, p2, p3, (sa, 0.0, -ca))
    vdata = GeomVertexData("missile", _float_format(True), Geom.UHStatic)
    vdata.uncleanSetNumRows(len(rows))
    memoryview(vdata.modifyArray(0)).cast("B")[:] = np.array(rows, np.float32).tobytes()
    prim = GeomTriangles(Geom.UHStatic)
    for a, b, c in tris:
        prim.addVertices(a, b, c)
    geom = Geom(vdata)
    geom.addPrimitive(prim)
    node = GeomNode("missile")
    node.addGeom(geom)
    return node


def motor_flame(tail: np.ndarray, back: np.ndarray, scale: float, t: float, key: int) -> PuffFrame:
    """Three emissive puffs from a missile's nozzle (``tail``; ``back``: unit vector from the
    nose to the tail), white-hot to orange, flickering: the motor's flame (``scale``: the body's)."""
    flicker = 0.85 + 0.15 * math.sin(37.0 * t + key) * math.sin(23.0 * t + 2 * key)
    along = np.array([0.12, 0.35, 0.7]) * scale
    centres = (tail[None, :] + back[None, :] * along[:, None]).astype(np.float32)
    radii = (np.array([0.2, 0.28, 0.36]) * scale * flicker).astype(np.float32)
    colours = np.array(
        [[1.0, 0.97, 0.85, 1.0], [1.0, 0.8, 0.4, 0.9], [1.0, 0.55, 0.2, 0.6]], dtype=np.float32
    )
    one = np.ones(3, dtype=np.float32)
    return PuffFrame(centres, radii, colours, one, one * 0.6, (t * 3.0 + key + np.arange(3)) * one)


# ----- the layer ------------------------------------------------------------------------------
@dataclass
class _Active:
    effects: DetonationEffects
    started: float  # the view's clock at the detonation


class EffectsLayer:
    """A view's effects (see the module's doc), drawn under ``parent``; ``height`` is the
    ground's height (for scorch marks); ``lighting`` lights the smoke and dust."""

    def __init__(
        self,
        parent: Any,
        height: HeightFn,
        lighting: Lighting | None = None,
        camera: Any = None,
        low_resolution: Any = None,
    ) -> None:
        """``low_resolution``: a :class:`dynfx.viewer.puffs.LowResolutionPass` to draw the puffs
        through (None: at the window's resolution)."""
        self.root = parent.attachNewNode("effects")
        self.height = height
        self.puffs = EffectPuffs(self.root, 256, camera=camera)
        if lighting is not None:
            self.puffs.set_light(lighting)
        if low_resolution is not None:
            self.puffs.draw_through(low_resolution)
        self.active: dict[Hashable, _Active] = {}
        self.scorches: dict[Hashable, ScorchNode] = {}
        self.trails: dict[Hashable, Trail] = {}
        self.extra: list[PuffFrame] = []
        self.finished = 0  # effects that ended and were dropped
        self.seen: set[Hashable] = set()

    def add(self, key: Hashable, effects: DetonationEffects, started: float) -> None:
        """Start ``effects`` (once per key) at the view's time ``started``; its scorch now."""
        if key in self.seen:
            return
        self.seen.add(key)
        self.active[key] = _Active(effects, started)
        if effects.scorch is not None:
            self.scorches[key] = ScorchNode(self.root, effects.scorch, self.height)

    def trail(self, key: Hashable, make: Callable[[], Trail]) -> Trail:
        t = self.trails.get(key)
        if t is None:
            t = self.trails[key] = make()
        return t

    def update(self, now: float) -> PuffFrame:
        """Advance every effect to ``now`` (the view's clock), drop those that ended, and draw
        their puffs, the trails' and :attr:`extra` (this frame's motor flames)."""
        frames: list[PuffFrame] = []
        for key in list(self.active):
            a = self.active[key]
            age = now - a.started
            a.effects.advance_to(age)
            if a.effects.finished:
                del self.active[key]
                self.finished += 1
                continue
            frames.append(a.effects.frame(age))
        for key in list(self.trails):
            tr = self.trails[key]
            if tr.finished:
                del self.trails[key]
                continue
            frames.append(tr.frame(now))
        frames.extend(self.extra)
        self.extra = []
        frame = PuffFrame.join(frames)
        self.puffs.show(frame)
        return frame

    @property
    def count(self) -> int:
        """Puffs drawn in the last frame."""
        return self.puffs.count

    def remove(self) -> None:
        self.root.removeNode()


__all__ = [
    "EffectPuffs",
    "EffectsLayer",
    "ScorchNode",
    "missile_geom",
    "motor_flame",
    "scorch_arrays",
]
