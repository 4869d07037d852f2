"""FragmentNode: the vertex buffer holds exactly the fragments' corners, normals and colours."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("panda3d")

from dynfx.explosions.form import Binding, GeoSet, Primitive, convert  # noqa: E402
from dynfx.explosions.physical import EventId, PhysicalParams, advance_to, detonate  # noqa: E402
from dynfx.explosions.pose import fragment_normals, fragment_vertices  # noqa: E402
from dynfx.viewer.fragments import FragmentNode  # noqa: E402


def buffers(node: FragmentNode) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    out = []
    for i in range(node.node.getNumGeoms()):
        geom = node.node.getGeom(i)
        vdata = geom.getVertexData()
        dyn = np.frombuffer(memoryview(vdata.getArray(0)), dtype=np.float32).reshape(-1, 6)
        sta = np.frombuffer(memoryview(vdata.getArray(1)), dtype=np.float32).reshape(-1, 6)
        prim = geom.getPrimitive(0).makeCopy()
        prim.makeIndexed()
        idx = np.array(prim.getVertexList(), dtype=np.int64)
        out.append((dyn[:, 0:3], dyn[:, 3:6], sta[:, 0:4], idx))
    return out


def test_buffers_follow_the_pose_with_colours_in_each_binding() -> None:
    from panda3d.core import NodePath

    tri = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 1], [2, 0, 0], [3, 0, 0], [2, 0, 1]], float)
    quads = np.array([[0, 1, 0], [1, 1, 0], [1, 1, 1], [0, 1, 1]], float)
    form = convert(
        [
            GeoSet(
                Primitive.TRIANGLES,
                tri,
                colors=np.array([[1, 0, 0, 1], [0, 1, 0, 1]]),
                color_binding=Binding.PER_PRIMITIVE,
            ),
            GeoSet(
                Primitive.QUADS,
                quads,
                colors=np.array([0.2, 0.3, 0.4, 1.0]),
                color_binding=Binding.OVERALL,
            ),
        ]
    )
    root = NodePath("root")
    node = FragmentNode(root, form)
    p = PhysicalParams()
    state = advance_to(p, detonate(form, (1, -1, 0.5), EventId(1, 1, 1), p), 0.4)
    node.update(state)
    verts, norms = fragment_vertices(form, state), fragment_normals(form, state)
    (v0, n0, c0, i0), (v1, n1, c1, i1) = buffers(node)
    assert np.allclose(v0, verts[0].reshape(-1, 3), atol=1e-5)
    assert np.allclose(n0, np.repeat(norms[0], 3, axis=0), atol=1e-6)
    assert np.allclose(c0, [[1, 0, 0, 1]] * 3 + [[0, 1, 0, 1]] * 3)
    assert np.array_equal(i0, np.arange(6))
    assert np.allclose(v1, verts[1].reshape(-1, 3), atol=1e-5)
    assert np.allclose(c1, [[0.2, 0.3, 0.4, 1.0]] * 4)
    assert np.array_equal(i1, [0, 1, 2, 0, 2, 3])  # a quad draws as two triangles of its corners
    assert node.triangles == 4
