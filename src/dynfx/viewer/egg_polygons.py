"""The polygons of egg, OpenFlight and OBJ sources, read before Panda3D triangulates them.

OpenFlight and OBJ files are converted to egg first (``flt2egg`` / ``obj2egg``, which name the
textures they miss). Panda3D's egg library then gives every polygon as the file has it: flat convex
quads stay quads, so that they explode whole, and other polygons are triangulated by ear clipping
(concave ones too). The polygons become :class:`~dynfx.explosions.form.GeoSet` s, one per texture
and corner count.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np

from dynfx.errors import UserError
from dynfx.explosions.form import Binding, GeoSet, Primitive
from dynfx.explosions.geometry import triangulate_polygon
from dynfx.viewer.model_messages import NOT_A_MODEL, add_once, missing_texture

#: sources whose polygons Panda3D's egg library can read before they are triangulated
POLYGON_SOURCES = (".egg", ".flt", ".obj")
_CONVERTERS = {".flt": "flt2egg", ".obj": "obj2egg"}
PLANAR_COS = 1.0 - 1e-6  # a quad whose corner normals agree this well is flat and convex


def source_suffix(text: str) -> str:
    """A model file's own suffix (``.flt`` of ``tank.flt.pz``), in lower case."""
    name = text.lower()
    for ext in (".pz", ".gz"):
        if name.endswith(ext):
            name = name[: -len(ext)]
    return Path(name).suffix


def read_egg(filename: Any, text: str) -> tuple[Any, list[str]]:
    """An EggData for a polygon source (flt2egg / obj2egg first for OpenFlight and OBJ), and the
    warnings of the conversion; ``filename`` is a Panda3D Filename, ``text`` the name to report."""
    import os
    import subprocess
    import tempfile

    import panda3d
    from panda3d.core import Filename
    from panda3d.egg import EggData

    suffix = source_suffix(filename.getFullpath())
    warnings: list[str] = []
    tmp = None
    egg_name = filename
    if suffix in _CONVERTERS:
        import panda3d_tools

        tool = Path(panda3d_tools.__file__).parent / _CONVERTERS[suffix]
        tmp = tempfile.TemporaryDirectory(prefix="dynfx-egg-")
        out = Path(tmp.name) / "model.egg"
        env = dict(os.environ)
        libs = str(Path(panda3d.__file__).parent)
        env["LD_LIBRARY_PATH"] = libs + os.pathsep + env.get("LD_LIBRARY_PATH", "")
        run = subprocess.run(
            [str(tool), "-noexist", "-o", str(out), filename.toOsSpecific()],
            capture_output=True,
            text=True,
            timeout=300,
            env=env,
        )
        chatter = run.stdout + run.stderr
        for m in re.finditer(r"File does not exist: (\S+)", chatter):
            add_once(warnings, missing_texture(text, m.group(1)))
        if run.returncode != 0 or not out.is_file():
            tmp.cleanup()
            raise UserError(
                f"{text}: {_CONVERTERS[suffix]} could not convert it ({chatter.strip().splitlines()[-1] if chatter.strip() else 'no output'})"
            )
        egg_name = Filename.fromOsSpecific(str(out))
    from panda3d.core import Notify, StringStream

    data = EggData()
    captured = StringStream()
    notify = Notify.ptr()
    previous = notify.getOstreamPtr()
    notify.setOstreamPtr(captured, False)  # the egg reader reports syntax errors through Notify
    try:
        ok = data.read(egg_name)
    finally:
        notify.setOstreamPtr(previous, False)
        if tmp is not None:
            tmp.cleanup()
    if not ok:
        raise UserError(f"{text}: {NOT_A_MODEL}")
    return data, warnings


def _polygons(data: Any) -> list[Any]:
    """Every EggPolygon under ``data`` in file order (depth first, iteratively)."""
    from panda3d.egg import EggGroupNode, EggPolygon

    out: list[Any] = []
    stack = [iter(list(data.getChildren()))]
    while stack:
        child = next(stack[-1], None)
        if child is None:
            stack.pop()
        elif isinstance(child, EggPolygon):
            out.append(child)
        elif isinstance(child, EggGroupNode):
            stack.append(iter(list(child.getChildren())))
    return out


def _flat_convex_quads(q: np.ndarray) -> np.ndarray:
    """Which (n, 4, 3) quads are flat and convex (the normals at all four corners agree)."""
    corner_normals = []
    for i in range(4):
        a, b, c = q[:, (i - 1) % 4], q[:, i], q[:, (i + 1) % 4]
        n = np.cross(b - a, c - b)
        length = np.linalg.norm(n, axis=1)
        corner_normals.append(n / np.where(length > 0, length, 1.0)[:, None])
    ok = np.ones(len(q), dtype=bool)
    for i in range(1, 4):
        ok &= np.einsum("ij,ij->i", corner_normals[0], corner_normals[i]) > PLANAR_COS
    return ok


def _triangulate(verts: list[Any]) -> list[list[Any]]:
    """Triangles (lists of EggVertex) of a polygon that is not a flat convex quad, by ear
    clipping (:func:`dynfx.explosions.geometry.triangulate_polygon`): concave polygons too."""
    pos = np.array([list(v.getPos3()) for v in verts], dtype=np.float64)
    return [[verts[a], verts[b], verts[c]] for a, b, c in triangulate_polygon(pos)]


def polygon_geosets(data: Any, model_dir: Path) -> tuple[list[GeoSet], dict[str, int], set[str]]:
    """Geo-sets of an egg's polygons: flat convex quads kept as quads, the others triangulated.

    Transforms are flattened into the vertices (``<Instance>`` vertices are local). Colours: vertex colours per vertex, otherwise polygon colours per primitive (or
    overall when one colour covers all), keyed by texture.
    """
    from panda3d.core import CS_zup_right, Filename, getModelPath

    if data.getCoordinateSystem() != CS_zup_right:
        data.setCoordinateSystem(CS_zup_right)
    # egg vertices are in world space except under an <Instance> (or a <DCS> that keeps its
    # local frame); applying every transform to the vertices gives world space throughout
    data.flattenTransforms()
    counts: dict[str, int] = {}
    missing: set[str] = set()
    buckets: dict[tuple[str | None, int], dict[str, list[Any]]] = {}
    for poly in _polygons(data):
        n = poly.getNumVertices()
        if n < 3:
            continue
        key_name = {3: "triangles", 4: "quads"}.get(n, "polygons")
        counts[key_name] = counts.get(key_name, 0) + 1
        verts = [poly.getVertex(i) for i in range(n)]
        has_uv = all(v.hasUv() for v in verts)
        pc = list(poly.getColor()) if poly.hasColor() else None
        texture = None
        if poly.hasTexture():
            tex = poly.getTexture()
            f = Filename(tex.getFilename())
            search = getModelPath().getValue()
            search.prependDirectory(Filename.fromOsSpecific(str(model_dir)))
            f.resolveFilename(search)
            if Path(f.toOsSpecific()).is_file():
                texture = f.toOsSpecific()
            else:
                missing.add(tex.getFilename().getFullpath())
        pos = np.array([list(v.getPos3()) for v in verts], dtype=np.float64)
        if n == 3 or (n == 4 and _flat_convex_quads(pos[None])[0]):
            pieces = [verts]
        else:
            pieces = _triangulate(verts)
        for piece in pieces:
            k = len(piece)
            b = buckets.setdefault(
                (texture if has_uv else None, k),
                {"pos": [], "uv": [], "pc": [], "vc": [], "nrm": []},
            )
            b["nrm"].append([list(v.getNormal()) if v.hasNormal() else None for v in piece])
            b["pos"].append([list(v.getPos3()) for v in piece])
            b["uv"].append([list(v.getUv()) if v.hasUv() else [0.0, 0.0] for v in piece])
            b["pc"].append(pc)
            b["vc"].append([list(v.getColor()) if v.hasColor() else None for v in piece])
            b.setdefault("has_uv", []).append(has_uv)
    out: list[GeoSet] = []
    for (texture, k), b in buckets.items():
        pos = np.array(b["pos"], dtype=np.float64)
        m = len(pos)
        binding, colours = Binding.OFF, None
        if any(c is not None for row in b["vc"] for c in row):
            binding = Binding.PER_VERTEX
            colours = np.array(
                [
                    [c if c is not None else (pc if pc is not None else [1.0] * 4) for c in row]
                    for row, pc in zip(b["vc"], b["pc"], strict=True)
                ],
                dtype=np.float32,
            ).reshape(m * k, 4)
        elif any(pc is not None for pc in b["pc"]):
            per = np.array(
                [pc if pc is not None else [1.0] * 4 for pc in b["pc"]], dtype=np.float32
            )
            if (per == per[0]).all():
                binding, colours = Binding.OVERALL, per[0].copy()
            else:
                binding, colours = Binding.PER_PRIMITIVE, per
        tex = np.array(b["uv"]).reshape(m * k, 2) if all(b["has_uv"]) else None
        normals, normal_binding = None, Binding.OFF
        if all(n is not None for row in b["nrm"] for n in row):
            normals = np.array(b["nrm"], dtype=np.float64).reshape(m * k, 3)
            normal_binding = Binding.PER_VERTEX
        out.append(
            GeoSet(
                primitive=Primitive.QUADS if k == 4 else Primitive.TRIANGLES,
                coords=pos.reshape(m * k, 3),
                colors=colours,
                color_binding=binding,
                normals=normals,
                normal_binding=normal_binding,
                texcoords=tex,
                texture=texture if tex is not None else None,
            )
        )
    return out, counts, missing
