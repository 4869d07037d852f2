"""The puff (thesis IV.B.1-3): geometry in two forms, its material and the light that shines on it.

The classic form is the thesis's: three mutually perpendicular 8-sided polygons, each one triangle
strip, one normal per polygon, texture coordinates covering each polygon (the texture is clamped).
The sprite form is one camera-facing square carrying the same texture, material and light; renderers
draw it with hardware instancing for large cloud fields.

Both forms have unit radius: a puff of size ``s`` is the unit puff scaled by ``s`` metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
import numpy.typing as npt

F32 = npt.NDArray[np.float32]
I32 = npt.NDArray[np.int32]

POLYGON_SIDES = 8
RGB = tuple[float, float, float]


def _octagon_strip_order(n: int = POLYGON_SIDES) -> list[int]:
    """Perimeter indices of a convex n-gon in triangle-strip (zig-zag) order: 0, 1, n-1, 2, n-2 ..."""
    order = [0]
    lo, hi = 1, n - 1
    while lo <= hi:
        order.append(lo)
        if lo != hi:
            order.append(hi)
        lo += 1
        hi -= 1
    return order


@dataclass(frozen=True)
class PuffGeometry:
    """Vertex arrays of one puff form (unit radius).

    vertices : (v, 3) float32, normals : (v, 3) float32, texcoords : (v, 2) float32,
    strips : (s, k) int32 vertex indices of each triangle strip,
    triangles : (t, 3) int32 the strips decomposed, counter-clockwise seen along each normal.
    """

    vertices: F32
    normals: F32
    texcoords: F32
    strips: I32
    triangles: I32

    @property
    def triangle_count(self) -> int:
        return int(self.triangles.shape[0])


def _strip_triangles(strip: list[int], vertices: F32, normal: F32) -> list[tuple[int, int, int]]:
    tris = []
    for i in range(len(strip) - 2):
        a, b, c = strip[i], strip[i + 1], strip[i + 2]
        if i % 2:  # a strip alternates winding; flip every other triangle back
            a, b = b, a
        cross = np.cross(vertices[b] - vertices[a], vertices[c] - vertices[a])
        if float(np.dot(cross, normal)) < 0:
            b, c = c, b
        tris.append((a, b, c))
    return tris


def classic_puff() -> PuffGeometry:
    """Three perpendicular octagons (normals +Z, +Y, +X), one strip and one normal each."""
    angles = np.arange(POLYGON_SIDES) * (2.0 * math.pi / POLYGON_SIDES)
    cu, sv = np.cos(angles), np.sin(angles)
    # (u axis, v axis, normal) of each polygon: horizontal, then the two vertical ones
    frames = [
        ((1, 0, 0), (0, 1, 0), (0, 0, 1)),
        ((1, 0, 0), (0, 0, 1), (0, -1, 0)),
        ((0, 1, 0), (0, 0, 1), (1, 0, 0)),
    ]
    verts, norms, uvs, strips, tris = [], [], [], [], []
    order = _octagon_strip_order()
    for p, (u, v, n) in enumerate(frames):
        uu, vv, nn = np.array(u, float), np.array(v, float), np.array(n, float)
        ring = cu[:, None] * uu + sv[:, None] * vv
        base = p * POLYGON_SIDES
        verts.append(ring)
        norms.append(np.tile(nn, (POLYGON_SIDES, 1)))
        uvs.append(np.stack([0.5 + 0.5 * cu, 0.5 + 0.5 * sv], axis=1))
        strips.append([base + i for i in order])
    vertices = np.concatenate(verts).astype(np.float32)
    normals = np.concatenate(norms).astype(np.float32)
    for s, strip in enumerate(strips):
        tris += _strip_triangles(strip, vertices, normals[s * POLYGON_SIDES])
    return PuffGeometry(
        vertices=vertices,
        normals=normals,
        texcoords=np.concatenate(uvs).astype(np.float32),
        strips=np.array(strips, dtype=np.int32),
        triangles=np.array(tris, dtype=np.int32),
    )


def sprite_puff() -> PuffGeometry:
    """One octagon in the plane of the screen facing the camera (+Z), its sides tangent to the unit
    circle: it covers the round texture whole with 17 % fewer pixels than a square would (the
    software renderer is fill-bound)."""
    angles = (np.arange(POLYGON_SIDES) + 0.5) * (2.0 * math.pi / POLYGON_SIDES)
    r = 1.0 / math.cos(math.pi / POLYGON_SIDES)
    ring = np.stack([r * np.cos(angles), r * np.sin(angles), np.zeros(POLYGON_SIDES)], axis=1)
    vertices = ring.astype(np.float32)
    normals = np.tile(np.array([0, 0, 1], np.float32), (POLYGON_SIDES, 1))
    strip = _octagon_strip_order()
    return PuffGeometry(
        vertices=vertices,
        normals=normals,
        texcoords=((vertices[:, :2] + 1.0) * 0.5).astype(np.float32),
        strips=np.array([strip], dtype=np.int32),
        triangles=np.array(_strip_triangles(strip, vertices, normals[0]), dtype=np.int32),
    )


def step_component(value: float, delta: float) -> float:
    """A colour or alpha component after one 0.1 step, clamped to 0..1 and kept on the 0.1 grid."""
    return round(min(1.0, max(0.0, value + delta)), 1)


@dataclass(frozen=True)
class Material:
    """The puff's material (pfMtl): ambient and diffuse reflectance, alpha; texture blends (PFTE_BLEND)."""

    ambient: RGB = (0.7, 0.7, 0.7)
    diffuse: RGB = (0.8, 0.8, 0.8)
    alpha: float = 0.6
    texture_only: bool = False  # the `o` key: the texture alone, no material or light
    # Wang's per-cloud shading: the lit colour of the cloud's lowest puffs is multiplied by this,
    # its highest by 1, the puffs between by a linear blend (flat, darker bases like cumulus)
    bottom_shade: float = 0.7

    def stepped(self, what: str, channel: int, delta: float) -> Material:
        """``what`` is ``ambient``, ``diffuse``, ``alpha`` or ``bottom_shade``; ``channel`` 0..2 for
        R, G, B."""
        if what in ("alpha", "bottom_shade"):
            kw1: dict[str, Any] = {what: step_component(getattr(self, what), delta)}
            return replace(self, **kw1)
        rgb = list(getattr(self, what))
        rgb[channel] = step_component(rgb[channel], delta)
        kw: dict[str, Any] = {what: (rgb[0], rgb[1], rgb[2])}
        return replace(self, **kw)


QUADRANT_NAMES = {
    1: "I (north-east)",
    2: "II (north-west)",
    3: "III (south-west)",
    4: "IV (south-east)",
}


def sun_direction(quadrant: int, elevation_deg: float = 35.0) -> F32:
    """Unit vector pointing towards the sun, which shines from ``quadrant`` (1..4) of the X-Y plane."""
    if quadrant not in QUADRANT_NAMES:
        raise ValueError(f"quadrant must be 1..4, got {quadrant}")
    azimuth = math.radians(45.0 + 90.0 * (quadrant - 1))
    el = math.radians(elevation_deg)
    return np.array(
        [math.cos(el) * math.cos(azimuth), math.cos(el) * math.sin(azimuth), math.sin(el)],
        dtype=np.float32,
    )


@dataclass(frozen=True)
class Light:
    """The infinite sun light (pfLight) and the light model (pfLModel, two-sided)."""

    sun_ambient: RGB = (0.2, 0.2, 0.2)
    sun_color: RGB = (1.0, 1.0, 0.9)
    quadrant: int = 3  # the thesis's example light comes from the south-west
    model_ambient: RGB = (0.3, 0.3, 0.3)
    two_sided: bool = field(default=True)

    def stepped(self, what: str, channel: int, delta: float) -> Light:
        """``what`` is ``sun_ambient``, ``sun_color`` or ``model_ambient``."""
        rgb = list(getattr(self, what))
        rgb[channel] = step_component(rgb[channel], delta)
        kw: dict[str, Any] = {what: (rgb[0], rgb[1], rgb[2])}
        return replace(self, **kw)

    def next_quadrant(self, step: int) -> Light:
        """I -> II -> III -> IV -> I for ``step=+1``; the reverse for ``-1``."""
        return replace(self, quadrant=(self.quadrant - 1 + step) % 4 + 1)


# Natural clouds (a puff given its outward direction in its cloud, dynfx.clouds.natural): how far
# a surface puff's own normal turns towards that direction, and how much darker the side of the
# cloud away from the sun is.
CLOUD_BEND = 0.5
CLOUD_SHADOW = 0.25


def shade(
    normals: npt.ArrayLike,
    view_dirs: npt.ArrayLike,
    material: Material,
    light: Light,
    texel: npt.ArrayLike = (1.0, 1.0, 1.0, 1.0),
    height_shade: float = 1.0,
    cloud_normal: npt.ArrayLike | None = None,
) -> npt.NDArray[np.float64]:
    """The colour (n, 4) of puff surfaces, exactly as the renderers' shaders compute it.

    OpenGL's fixed-function model as Performer set it up: light-model ambient and sun ambient times
    the material ambient, plus the sun's colour times the material diffuse times ``max(N.L, 0)``;
    two-sided lighting turns each normal towards the viewer first. The texture then blends in
    (GL_BLEND with a white blend colour): ``C = C_lit (1 - C_tex) + C_tex``, ``A = alpha * A_tex``.
    ``view_dirs`` point from the surface towards the eye.

    ``cloud_normal`` (3,), the puff's outward direction in a natural cloud (length 1 at the
    cloud's surface, less inside; zero or None: the thesis's lighting, ``height_shade`` on the lit
    colour): the normal turns towards it by ``CLOUD_BEND`` times its length, and the whole
    colour, texture included, is multiplied by ``height_shade`` and by
    ``1 - CLOUD_SHADOW (1 - s)``, ``s`` going from 0 on the side away from the sun to 1 facing it
    (``0.5 + 0.5 u.L`` for the unit direction ``u``, blended towards 0.5 for buried puffs).
    """
    n = np.atleast_2d(np.asarray(normals, dtype=np.float64))
    v = np.atleast_2d(np.asarray(view_dirs, dtype=np.float64))
    tex = np.asarray(texel, dtype=np.float64)
    if material.texture_only:
        return np.tile(tex, (n.shape[0], 1))
    if light.two_sided:
        facing = np.sign(np.sum(n * v, axis=1, keepdims=True))
        n = n * np.where(facing == 0, 1.0, facing)
    sun = sun_direction(light.quadrant).astype(np.float64)
    nc = np.zeros(3) if cloud_normal is None else np.asarray(cloud_normal, dtype=np.float64)
    e = float(np.linalg.norm(nc))
    through = 1.0
    if e > 1e-6:
        u = nc / e
        m = n + (u - n) * (CLOUD_BEND * e)
        length = np.linalg.norm(m, axis=1, keepdims=True)
        n = np.where(length > 1e-4, m / np.maximum(length, 1e-12), u)
        sunward = min(1.0, max(0.0, 0.5 + 0.5 * float(u @ sun)))
        through = height_shade * (1.0 - CLOUD_SHADOW * (1.0 - (0.5 + (sunward - 0.5) * e)))
    ndotl = np.clip(n @ sun, 0.0, None)[:, None]
    amb = (np.array(light.model_ambient) + np.array(light.sun_ambient)) * np.array(material.ambient)
    lit = np.clip(amb + ndotl * np.array(light.sun_color) * np.array(material.diffuse), 0.0, 1.0)
    if e <= 1e-6:
        lit = lit * height_shade  # the puff's place in its cloud (CloudDesign.puff_shades)
    rgb = (lit * (1.0 - tex[:3]) + tex[:3]) * through
    alpha = np.full((n.shape[0], 1), material.alpha * tex[3])
    return np.concatenate([rgb, alpha], axis=1)
