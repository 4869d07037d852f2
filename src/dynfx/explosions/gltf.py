"""A small glTF 2.0 reader straight to :class:`GeoSet` s (numpy and the standard library only).

Engines that embed the core read their models their own way; this reader exists because glTF keeps
the primitive types the explodable conversion is about (triangle strips and fans, points, lines),
whereas most loaders turn everything into triangles on the way in -- and panda3d-gltf refuses files
with a ``LINE_LOOP`` such as Khronos's ``MeshPrimitiveModes``. It reads ``.gltf`` (embedded or side
``.bin`` buffers) and ``.glb``; node matrices and TRS; POSITION, NORMAL, COLOR_0, TEXCOORD_0 and
indices; a material's ``baseColorFactor`` as an overall colour.
"""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dynfx.explosions.form import Binding, GeoSet, Primitive
from dynfx.explosions.geometry import compose, transform_points

_COMPONENT = {
    5120: np.int8,
    5121: np.uint8,
    5122: np.int16,
    5123: np.uint16,
    5125: np.uint32,
    5126: np.float32,
}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_MODES = {
    0: Primitive.POINTS,
    1: Primitive.LINES,
    2: Primitive.LINESTRIPS,  # a line loop: a strip that closes; either way no surface
    3: Primitive.LINESTRIPS,
    4: Primitive.TRIANGLES,
    5: Primitive.TRISTRIPS,
    6: Primitive.TRIFANS,
}
#: glTF is y-up; Panda3D and the thesis's Performer are z-up
Y_UP_TO_Z_UP = np.array([[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]], dtype=np.float64)


class GltfError(ValueError):
    """The file is not glTF this reader understands (the message names what)."""


def _load(path: Path) -> tuple[dict[str, Any], list[bytes]]:
    raw = path.read_bytes()
    chunks: list[bytes] = []
    if raw[:4] == b"glTF":
        if len(raw) < 20:
            raise GltfError(f"{path}: truncated GLB header")
        length = struct.unpack_from("<I", raw, 8)[0]
        pos = 12
        doc: dict[str, Any] | None = None
        while pos + 8 <= min(length, len(raw)):
            size, kind = struct.unpack_from("<II", raw, pos)
            body = raw[pos + 8 : pos + 8 + size]
            if kind == 0x4E4F534A:
                doc = json.loads(body)
            elif kind == 0x004E4942:
                chunks.append(body)
            pos += 8 + size
        if doc is None:
            raise GltfError(f"{path}: GLB without a JSON chunk")
    else:
        try:
            doc = json.loads(raw)
        except (UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise GltfError(f"{path}: not glTF JSON ({exc})") from None
    buffers: list[bytes] = []
    for i, buf in enumerate(doc.get("buffers", [])):
        uri = buf.get("uri")
        if uri is None:
            if not chunks:
                raise GltfError(f"{path}: buffer {i} has no uri and there is no GLB chunk")
            buffers.append(chunks[0])
        elif uri.startswith("data:"):
            buffers.append(base64.b64decode(uri.split(",", 1)[1]))
        else:
            side = path.parent / uri
            if not side.is_file():
                raise GltfError(f"{path}: buffer file {uri} not found")
            buffers.append(side.read_bytes())
    return doc, buffers


def _accessor(doc: dict[str, Any], buffers: list[bytes], i: int) -> NDArray[Any]:
    acc = doc["accessors"][i]
    dtype = np.dtype(_COMPONENT[acc["componentType"]]).newbyteorder("<")
    width = _WIDTH[acc["type"]]
    count = int(acc["count"])
    if "bufferView" not in acc:
        return np.zeros((count, width), dtype=dtype)
    view = doc["bufferViews"][acc["bufferView"]]
    data = buffers[view["buffer"]]
    start = int(view.get("byteOffset", 0)) + int(acc.get("byteOffset", 0))
    stride = int(view.get("byteStride", 0)) or dtype.itemsize * width
    end = start + stride * (count - 1) + dtype.itemsize * width
    if count and end > len(data):
        raise GltfError(f"accessor {i} runs past its buffer ({end} > {len(data)} bytes)")
    arr = np.ndarray(
        (count, width), dtype=dtype, buffer=data, offset=start, strides=(stride, dtype.itemsize)
    )
    out = arr.astype(np.float64)
    if acc.get("normalized") and dtype.kind in "ui":
        out = out / float(2 ** (8 * dtype.itemsize - (1 if dtype.kind == "i" else 0)) - 1)
    return out


def _node_matrix(node: dict[str, Any]) -> NDArray[np.float64]:
    if "matrix" in node:
        return np.array(node["matrix"], dtype=np.float64).reshape(4, 4).T
    t = np.array(node.get("translation", [0, 0, 0]), dtype=np.float64)
    x, y, z, w = (float(v) for v in node.get("rotation", [0, 0, 0, 1]))
    s = np.array(node.get("scale", [1, 1, 1]), dtype=np.float64)
    r = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
    m = np.eye(4)
    m[:3, :3] = r * s[None, :]
    m[:3, 3] = t
    return m


def read_gltf(path: str | Path, z_up: bool = True) -> list[GeoSet]:
    """Read a glTF file's drawable geometry as geo-sets, in scene order, node transforms applied.

    ``z_up`` turns glTF's y-up axes into z-up ones as Panda3D's glTF loader does.
    """
    path = Path(path)
    doc, buffers = _load(path)
    meshes = doc.get("meshes", [])
    nodes = doc.get("nodes", [])
    scenes = doc.get("scenes", [])
    if scenes:
        roots = scenes[int(doc.get("scene", 0))].get("nodes", [])
    else:
        children = {c for n in nodes for c in n.get("children", [])}
        roots = [i for i in range(len(nodes)) if i not in children]
    out: list[GeoSet] = []
    stack: list[tuple[int, NDArray[np.float64]]] = [
        (r, Y_UP_TO_Z_UP if z_up else np.eye(4)) for r in reversed(roots)
    ]
    visited = 0
    while stack:
        visited += 1
        if visited > 100_000:
            raise GltfError(f"{path}: node graph has a cycle")
        i, parent = stack.pop()
        node = nodes[i]
        m = compose(parent, _node_matrix(node))
        if "mesh" in node:
            for prim in meshes[node["mesh"]]["primitives"]:
                g = _primitive(doc, buffers, prim, m)
                if g is not None:
                    out.append(g)
        for c in reversed(node.get("children", [])):
            stack.append((c, m))
    return out


def _primitive(
    doc: dict[str, Any], buffers: list[bytes], prim: dict[str, Any], m: NDArray[np.float64]
) -> GeoSet | None:
    attrs = prim.get("attributes", {})
    if "POSITION" not in attrs:
        return None
    kind = _MODES[int(prim.get("mode", 4))]
    pos = _accessor(doc, buffers, attrs["POSITION"])
    coords = transform_points(pos, m)
    index = None
    if "indices" in prim:
        index = _accessor(doc, buffers, prim["indices"])[:, 0].astype(np.int64)
    stream = len(coords) if index is None else len(index)
    if int(prim.get("mode", 4)) == 2 and stream:  # close the loop
        index = np.concatenate(
            [np.arange(stream) if index is None else index, [0 if index is None else index[0]]]
        )
        stream += 1
    lengths = (
        np.array([stream])
        if kind in (Primitive.TRISTRIPS, Primitive.TRIFANS, Primitive.LINESTRIPS)
        else None
    )
    normals = None
    normal_binding = Binding.OFF
    if "NORMAL" in attrs:
        inv_t = np.eye(4)
        inv_t[:3, :3] = np.linalg.inv(m[:3, :3]).T  # normals: the inverse transpose
        n = transform_points(_accessor(doc, buffers, attrs["NORMAL"]), inv_t)
        normals = n / np.maximum(np.linalg.norm(n, axis=1), 1e-30)[:, None]
        normal_binding = Binding.PER_VERTEX
    colors = None
    color_binding = Binding.OFF
    if "COLOR_0" in attrs:
        c = _accessor(doc, buffers, attrs["COLOR_0"])
        if c.shape[1] == 3:
            c = np.concatenate([c, np.ones((len(c), 1))], axis=1)
        colors, color_binding = c.astype(np.float32), Binding.PER_VERTEX
    elif "material" in prim:
        mat = doc.get("materials", [])[prim["material"]]
        factor = mat.get("pbrMetallicRoughness", {}).get("baseColorFactor")
        if factor is not None:
            colors, color_binding = np.array(factor, dtype=np.float32), Binding.OVERALL
    texcoords = _accessor(doc, buffers, attrs["TEXCOORD_0"]) if "TEXCOORD_0" in attrs else None
    return GeoSet(
        primitive=kind,
        coords=coords,
        index=index,
        lengths=lengths,
        colors=colors,
        color_binding=color_binding,
        normals=normals,
        normal_binding=normal_binding,
        texcoords=texcoords,
    )
