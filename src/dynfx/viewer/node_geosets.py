"""A Panda3D model's scene graph read into :class:`~dynfx.explosions.form.GeoSet` s.

- every GeomNode's geometry, with its transform relative to the model's root applied;
- ``GeomTriangles`` / ``GeomTristrips`` / ``GeomTrifans`` by their indices (strip connectors taken
  out: Panda3D keeps two unused vertices between strips), points and lines counted;
- colours per vertex from the vertex data, or the colour Panda3D keeps in the render state
  (a flat ``ColorAttrib`` -- single-colour models such as ``tank.FLT`` -- or else a material's
  base/diffuse colour) as an overall colour; a ``ColorScaleAttrib`` multiplies either;
- texture coordinates and the first texture's file name.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from dynfx.explosions.form import Binding, GeoSet, Primitive
from dynfx.explosions.geometry import transform_points

_PRIMITIVES = {
    "GeomTriangles": Primitive.TRIANGLES,
    "GeomTristrips": Primitive.TRISTRIPS,
    "GeomTrifans": Primitive.TRIFANS,
    "GeomPoints": Primitive.POINTS,
    "GeomLines": Primitive.LINES,
    "GeomLinestrips": Primitive.LINESTRIPS,
}


def read_format() -> Any:
    """The vertex format every vertex table is converted to before it is read: position (3),
    normal (3), colour (4), texture coordinates (2), all float32, in one array."""
    from panda3d.core import Geom, GeomVertexArrayFormat, GeomVertexFormat, InternalName

    arr = GeomVertexArrayFormat()
    arr.addColumn(InternalName.getVertex(), 3, Geom.NTFloat32, Geom.CPoint)
    arr.addColumn(InternalName.getNormal(), 3, Geom.NTFloat32, Geom.CNormal)
    arr.addColumn(InternalName.getColor(), 4, Geom.NTFloat32, Geom.CColor)
    arr.addColumn(InternalName.getTexcoord(), 2, Geom.NTFloat32, Geom.CTexcoord)
    return GeomVertexFormat.registerFormat(arr)


def _state_colour(state: Any, vertex_colours: bool) -> tuple[Binding, np.ndarray | None, bool]:
    """(binding, overall colour, use vertex colours) from a net render state."""
    from panda3d.core import ColorAttrib, MaterialAttrib

    ca = state.getAttrib(ColorAttrib)
    if ca is not None and ca.getColorType() == ColorAttrib.TFlat:
        c = ca.getColor()
        return Binding.OVERALL, np.array([c[0], c[1], c[2], c[3]], dtype=np.float32), False
    if ca is not None and ca.getColorType() == ColorAttrib.TOff:
        vertex_colours = False
    if vertex_colours:
        return Binding.PER_VERTEX, None, True
    ma = state.getAttrib(MaterialAttrib)
    if ma is not None and ma.getMaterial() is not None:
        mat = ma.getMaterial()
        c = (
            mat.getBaseColor()
            if mat.hasBaseColor()
            else mat.getDiffuse()
            if mat.hasDiffuse()
            else None
        )
        if c is not None:
            return Binding.OVERALL, np.array([c[0], c[1], c[2], c[3]], dtype=np.float32), False
    return Binding.OFF, None, False


def _colour_scale(state: Any) -> np.ndarray | None:
    from panda3d.core import ColorScaleAttrib

    cs = state.getAttrib(ColorScaleAttrib)
    if cs is None or not cs.hasScale():
        return None
    s = cs.getScale()
    return np.array([s[0], s[1], s[2], s[3]], dtype=np.float32)


def _texture_name(state: Any) -> str | None:
    from panda3d.core import TextureAttrib

    ta = state.getAttrib(TextureAttrib)
    if ta is None or ta.getNumOnStages() == 0:
        return None
    tex = ta.getOnTexture(ta.getOnStage(0))
    if tex is None:
        return None
    full = tex.getFullpath()
    return str(full.toOsSpecific()) if not full.empty() else str(tex.getName())


def _stream(prim: Any) -> tuple[np.ndarray, np.ndarray | None]:
    """The primitive's vertex stream (indices) and strip lengths, strip connectors removed."""
    from panda3d.core import GeomEnums

    p = prim.makeCopy()
    p.makeIndexed()
    p.setIndexType(GeomEnums.NT_uint32)
    index = np.frombuffer(memoryview(p.getVertices()), dtype=np.uint32).astype(np.int64)
    if not p.isComposite():
        return index, None
    ends = np.array(p.getEnds(), dtype=np.int64)
    unused = int(p.getNumUnusedVerticesPerPrimitive())
    starts = np.concatenate([[0], ends[:-1] + unused]).astype(np.int64)
    lengths = ends - starts
    keep = np.zeros(len(index), dtype=bool)
    for s, e in zip(starts, ends, strict=True):
        keep[s:e] = True
    return index[keep], lengths


def geosets_from_node(root: Any) -> list[GeoSet]:
    """Every drawable primitive under ``root`` as a geo-set, in model coordinates."""
    from panda3d.core import GeomEnums, InternalName

    fmt = read_format()
    out: list[GeoSet] = []
    for gnp in root.findAllMatches("**/+GeomNode"):
        node = gnp.node()
        m = np.array([[gnp.getMat(root).getCell(r, c) for c in range(4)] for r in range(4)])
        net = gnp.getNetState()
        for i in range(node.getNumGeoms()):
            geom = node.getGeom(i)
            state = net.compose(node.getGeomState(i))
            vdata = geom.getVertexData()
            src = vdata.getFormat()
            has_colour = src.hasColumn(InternalName.getColor())
            has_normal = src.hasColumn(InternalName.getNormal())
            has_tex = src.hasColumn(InternalName.getTexcoord())
            conv = vdata.convertTo(fmt)
            raw = np.frombuffer(memoryview(conv.getArray(0)), dtype=np.float32).reshape(-1, 12)
            coords = transform_points(raw[:, 0:3].astype(np.float64), m.T)  # row-vector matrix
            binding, overall, use_vertex = _state_colour(state, has_colour)
            colours: np.ndarray | None = overall
            if use_vertex:
                colours = raw[:, 6:10].copy()
            scale = _colour_scale(state)
            if scale is not None and colours is not None:
                colours = (colours * scale).astype(np.float32)
            normals = None
            if has_normal:
                inv_t = np.eye(4)
                inv_t[:3, :3] = np.linalg.inv(m[:3, :3].T).T  # normals: the inverse transpose
                n = transform_points(raw[:, 3:6].astype(np.float64), inv_t)
                normals = n / np.maximum(np.linalg.norm(n, axis=1), 1e-30)[:, None]
            texcoords = raw[:, 10:12].astype(np.float64) if has_tex else None
            texture = _texture_name(state)
            for prim in geom.getPrimitives():
                kind = _PRIMITIVES.get(type(prim).__name__)
                if kind is None:
                    continue
                index, lengths = _stream(prim)
                out.append(
                    GeoSet(
                        primitive=kind,
                        coords=coords,
                        index=index,
                        lengths=lengths,
                        colors=colours,
                        color_binding=binding,
                        normals=normals,
                        normal_binding=Binding.PER_VERTEX if has_normal else Binding.OFF,
                        texcoords=texcoords,
                        flat_first=prim.getShadeModel() == GeomEnums.SM_flat_first_vertex,
                        texture=texture,
                    )
                )
    return out
