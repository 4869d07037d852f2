"""Draw an explodable form's fragments from arrays.

``FragmentNode(parent, form)`` builds one Geom per polygon set -- its own vertices per polygon,
colours in the set's binding expanded to the vertices, texture coordinates and texture kept -- and
``update(pose)`` copies the fragments' corners and normals for a pose (either motion model's state,
or :class:`RestPose` for the intact model) into the vertex buffer in one block copy per set. Nothing
of the simulation lives on the scene node: it only reads the pose it is given.

The intact model and its fragments are the same node, so they are lit the same way, keep the same
colours and textures, and are shaded from the polygons' normals by the scene's lights
(:mod:`dynfx.viewer.lighting`). A set with no colour, or only black (``tank.FLT``'s OpenFlight
faces are black, to be multiplied by a desert texture that does not exist), is drawn white under
its texture when the texture loads and in :data:`NEUTRAL` when it does not: a model is never a
black silhouette (:func:`display_colours`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from dynfx.explosions.form import Binding, ExplodableForm, PolygonSet
from dynfx.explosions.pose import Pose, fragment_normals, fragment_vertices, identity

F32 = np.float32

#: the material of a model that has no colour of its own: a light warm grey (a vehicle's paint)
NEUTRAL = (0.52, 0.5, 0.43)
#: a set whose colours are all darker than this (every channel) has no colour of its own
DARK = 0.03


class RestPose:
    """The intact model: every fragment at its rest centre, unrotated."""

    def __init__(self, form: ExplodableForm) -> None:
        self.centres = form.centroids()
        self.orientations = identity(len(self.centres))


def _expand_colours(s: PolygonSet) -> np.ndarray:
    n, k = len(s), s.corners
    if s.colors is None or s.color_binding is Binding.OFF:
        return np.ones((n, k, 4), dtype=F32)
    if s.color_binding is Binding.OVERALL:
        return np.broadcast_to(s.colors.astype(F32), (n, k, 4)).copy()
    if s.color_binding is Binding.PER_PRIMITIVE:
        return np.repeat(s.colors.astype(F32)[:, None, :], k, axis=1)
    return s.colors.astype(F32).reshape(n, k, 4)


def texture_file(s: PolygonSet) -> str | None:
    """The set's texture file when it exists (and the set has texture coordinates), else None."""
    if s.texture and s.texcoords is not None and Path(s.texture).is_file():
        return s.texture
    return None


def display_colours(s: PolygonSet) -> np.ndarray:
    """(n, k, 4) the colours a set is drawn in: its own, expanded to its corners; white under a
    texture that loads, or :data:`NEUTRAL` without one, when it has none but black."""
    c = _expand_colours(s)
    uncoloured = s.colors is None or s.color_binding is Binding.OFF
    if uncoloured or float(c[..., 0:3].max(initial=0.0)) < DARK:
        c[..., 0:3] = (1.0, 1.0, 1.0) if texture_file(s) is not None else NEUTRAL
    return c


def _two_sided_light() -> Any:
    """A material that only turns on two-sided lighting (a face seen from behind is lit as if
    its normal faced the eye: a plate lying face down is not black from above); the colours
    stay the vertices' own (no ambient or diffuse colour set)."""
    from panda3d.core import Material

    m = Material("two-sided")
    m.setTwoside(True)
    return m


def _format() -> Any:
    """Two arrays: positions and normals (rewritten every frame), colours and texture
    coordinates (written once)."""
    from panda3d.core import Geom, GeomVertexArrayFormat, GeomVertexFormat, InternalName

    dynamic = GeomVertexArrayFormat()
    dynamic.addColumn(InternalName.getVertex(), 3, Geom.NTFloat32, Geom.CPoint)
    dynamic.addColumn(InternalName.getNormal(), 3, Geom.NTFloat32, Geom.CNormal)
    static = GeomVertexArrayFormat()
    static.addColumn(InternalName.getColor(), 4, Geom.NTFloat32, Geom.CColor)
    static.addColumn(InternalName.getTexcoord(), 2, Geom.NTFloat32, Geom.CTexcoord)
    fmt = GeomVertexFormat()
    fmt.addArray(dynamic)
    fmt.addArray(static)
    return GeomVertexFormat.registerFormat(fmt)


class FragmentNode:
    """A scene node drawing ``form``'s fragments; ``update(pose)`` moves them."""

    def __init__(self, parent: Any, form: ExplodableForm, name: str = "fragments") -> None:
        from panda3d.core import Geom, GeomEnums, GeomNode, GeomTriangles, GeomVertexData

        self.form = form
        self.node = GeomNode(name)
        self.path = parent.attachNewNode(self.node)
        self.path.setTwoSided(True)  # tumbling fragments show both faces,
        self.path.setMaterial(_two_sided_light(), 1)  # each lit on the side it shows
        fmt = _format()
        self._vdata: list[Any] = []
        for s in form.sets:
            n, k = len(s), s.corners
            vdata = GeomVertexData(name, fmt, Geom.UHDynamic)
            vdata.setNumRows(n * k)
            static = np.zeros((n, k, 6), dtype=F32)
            static[..., 0:4] = display_colours(s)
            if s.texcoords is not None:
                static[..., 4:6] = s.texcoords
            vdata.modifyArray(1).modifyHandle().copyDataFrom(np.ascontiguousarray(static))
            prim = GeomTriangles(Geom.UHStatic)
            if k == 3:
                prim.addConsecutiveVertices(0, n * 3)
            else:  # a quad draws as two triangles of its own four vertices
                base = (np.arange(n, dtype=np.uint32) * 4)[:, None]
                idx = (base + np.array([0, 1, 2, 0, 2, 3], dtype=np.uint32)).reshape(-1)
                prim.setIndexType(GeomEnums.NT_uint32)
                arr = prim.modifyVertices()
                arr.setNumRows(len(idx))
                arr.modifyHandle().copyDataFrom(np.ascontiguousarray(idx))
            geom = Geom(vdata)
            geom.addPrimitive(prim)
            state = self._state(s)
            self.node.addGeom(geom, state)
            self._vdata.append(vdata)
        self.update(RestPose(form))

    @staticmethod
    def _state(s: PolygonSet) -> Any:
        """Vertex colours on; the set's texture when its file loads."""
        from panda3d.core import ColorAttrib, RenderState, TextureAttrib, TexturePool

        attribs = [ColorAttrib.makeVertex()]
        name = texture_file(s)
        if name is not None:
            tex = TexturePool.loadTexture(name)
            if tex is not None:
                attribs.append(TextureAttrib.make(tex))
        return RenderState.make(*attribs)

    def update(self, pose: Pose) -> None:
        """Place every fragment as ``pose`` says (one block copy per polygon set)."""
        verts = fragment_vertices(self.form, pose)
        normals = fragment_normals(self.form, pose)
        for vdata, v, nrm in zip(self._vdata, verts, normals, strict=True):
            n, k = v.shape[0], v.shape[1]
            block = np.empty((n, k, 6), dtype=F32)
            block[..., 0:3] = v
            block[..., 3:6] = nrm[:, None, :]
            vdata.modifyArray(0).modifyHandle().copyDataFrom(block)

    def remove(self) -> None:
        self.path.removeNode()

    @property
    def triangles(self) -> int:
        return self.form.num_triangles + 2 * self.form.num_quads
