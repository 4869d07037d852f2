"""A Panda3D scene graph read into geo-sets: transforms applied, strip connectors out, state colours."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("panda3d")

from dynfx.explosions.form import Binding, Primitive  # noqa: E402
from dynfx.viewer.node_geosets import geosets_from_node  # noqa: E402


def strips_node() -> object:
    """Two triangle strips of 4 and 3 vertices, and two line segments in a second Geom."""
    from panda3d.core import (
        Geom,
        GeomLines,
        GeomNode,
        GeomTristrips,
        GeomVertexData,
        GeomVertexFormat,
        GeomVertexWriter,
        NodePath,
    )

    vdata = GeomVertexData("v", GeomVertexFormat.getV3(), Geom.UHStatic)
    w = GeomVertexWriter(vdata, "vertex")
    for p in [(0, 0, 0), (1, 0, 0), (0, 0, 1), (1, 0, 1), (2, 0, 0), (3, 0, 0), (2, 0, 1)]:
        w.addData3(*p)
    strips = GeomTristrips(Geom.UHStatic)
    for strip in ([0, 1, 2, 3], [4, 5, 6]):
        for i in strip:
            strips.addVertex(i)
        strips.closePrimitive()
    lines = GeomLines(Geom.UHStatic)
    lines.addVertices(0, 1)
    lines.addVertices(2, 3)
    node = GeomNode("strips")
    for prim in (strips, lines):
        geom = Geom(vdata)
        geom.addPrimitive(prim)
        node.addGeom(geom)
    root = NodePath("root")
    child = root.attachNewNode(node)
    child.setPos(10, 0, 0)
    child.setColor(0.5, 0.25, 1.0, 1.0)  # a flat ColorAttrib
    child.setColorScale(0.5, 1.0, 1.0, 1.0)
    return root


def test_strips_lose_their_connectors_and_take_the_node_transform_and_colour() -> None:
    strips, lines = geosets_from_node(strips_node())
    assert strips.primitive is Primitive.TRISTRIPS and lines.primitive is Primitive.LINES
    assert strips.lengths is not None and list(strips.lengths) == [4, 3]
    assert strips.index is not None and list(strips.index) == [0, 1, 2, 3, 4, 5, 6]
    assert np.allclose(strips.coords[0], [10, 0, 0]) and np.allclose(strips.coords[5], [13, 0, 0])
    assert strips.color_binding is Binding.OVERALL
    assert strips.colors is not None and np.allclose(strips.colors, [0.25, 0.25, 1.0, 1.0])
    assert strips.normal_binding is Binding.OFF and strips.texcoords is None
    assert lines.index is not None and list(lines.index) == [0, 1, 2, 3]
