"""Models through Panda3D into the explodable form's arrays.

Any file Panda3D can load -- OpenFlight ``.flt`` (the thesis's Multigen files), egg, bam, glTF
(panda3d-gltf) and OBJ -- or a model on Panda3D's model path (``teapot``, ``models/panda``) becomes
a list of :class:`~dynfx.explosions.form.GeoSet` s and from them an
:class:`~dynfx.explosions.form.ExplodableForm`:

- every GeomNode's geometry, with its transform relative to the model's root applied;
- ``GeomTriangles`` / ``GeomTristrips`` / ``GeomTrifans`` by their indices (strip connectors taken
  out: Panda3D keeps two unused vertices between strips), points and lines counted;
- colours per vertex from the vertex data, or the colour Panda3D keeps in the render state
  (a flat ``ColorAttrib`` -- single-colour models such as ``tank.FLT`` -- or else a material's
  base/diffuse colour) as an overall colour; a ``ColorScaleAttrib`` multiplies either;
- texture coordinates and the first texture's file name.

A texture that does not load (``tank.FLT`` names ``C:/Work/Vehicles/...``) is a warning, not an
error: the model draws untextured. glTF files panda3d-gltf refuses (a ``LINE_LOOP``) are read by
:func:`dynfx.explosions.gltf.read_gltf`.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dynfx.errors import UserError
from dynfx.explosions.form import (
    Binding,
    ExplodableForm,
    GeoSet,
    Primitive,
    convert,
    transform_points,
    triangulate_polygon,
)
from dynfx.explosions.gltf import GltfError, read_gltf

log = logging.getLogger(__name__)

_PRIMITIVES = {
    "GeomTriangles": Primitive.TRIANGLES,
    "GeomTristrips": Primitive.TRISTRIPS,
    "GeomTrifans": Primitive.TRIFANS,
    "GeomPoints": Primitive.POINTS,
    "GeomLines": Primitive.LINES,
    "GeomLinestrips": Primitive.LINESTRIPS,
}
_TEXTURE_MISSING = re.compile(r'Texture "([^"]+)" does not exist|couldn\'t read: (\S+)')


_DRIVE = re.compile(r"[A-Za-z]:[/\\]")


def _as_named(name: str) -> str:
    """A missing texture's name as the model file names it: Panda3D reports it joined to a search
    directory (the working directory, or a path relative to where the model was converted)."""
    drive = _DRIVE.search(name)
    if drive is not None:  # a Windows path such as C:/Work/...: everything before it was added
        return name[drive.start() :]
    cwd = str(Path.cwd()) + "/"
    return name[len(cwd) :] if name.startswith(cwd) else name


@dataclass
class LoadedModel:
    """A model's geo-sets (in Panda3D's traversal order) and what loading it warned about."""

    path: str
    geosets: list[GeoSet]
    warnings: list[str] = field(default_factory=list)
    #: polygons by corner count as the source has them (egg/flt/obj sources), else None
    source_primitives: dict[str, int] | None = None

    def explodable(self) -> ExplodableForm:
        return convert(self.geosets)


def _format() -> Any:
    from panda3d.core import Geom, GeomVertexArrayFormat, GeomVertexFormat, InternalName

    arr = GeomVertexArrayFormat()
    arr.addColumn(InternalName.getVertex(), 3, Geom.NTFloat32, Geom.CPoint)
    arr.addColumn(InternalName.getNormal(), 3, Geom.NTFloat32, Geom.CNormal)
    arr.addColumn(InternalName.getColor(), 4, Geom.NTFloat32, Geom.CColor)
    arr.addColumn(InternalName.getTexcoord(), 2, Geom.NTFloat32, Geom.CTexcoord)
    return GeomVertexFormat.registerFormat(arr)


def _resolve(path: str | Path) -> Any:
    """A Panda3D Filename for ``path``: a file on disk, or a name on the model path."""
    from panda3d.core import Filename, getModelPath

    text = str(path)
    p = Path(text)
    if p.is_file():
        return Filename.fromOsSpecific(str(p.resolve()))
    if p.exists():
        raise UserError(f"{text}: is not a file")
    name = Filename(text)
    for candidate in (name, Filename(text + ".egg"), Filename(text + ".bam")):
        found = Filename(candidate)
        if found.resolveFilename(getModelPath().getValue()):
            return found
        for ext in (".pz", ".gz"):
            z = Filename(candidate.getFullpath() + ext)
            if z.resolveFilename(getModelPath().getValue()):
                return z
    raise UserError(f"{text}: model file not found (neither on disk nor on Panda3D's model path)")


def load_node(path: str | Path) -> tuple[Any, list[str]]:
    """Load ``path`` with Panda3D; returns the model's NodePath and the warnings it raised."""
    from direct.showbase.Loader import Loader as ShowBaseLoader
    from panda3d.core import Loader, LoaderOptions, NodePath, Notify, StringStream

    filename = _resolve(path)
    captured = StringStream()
    notify = Notify.ptr()
    previous = notify.getOstreamPtr()
    notify.setOstreamPtr(captured, False)  # Panda3D's loaders print ("Reading ...") through Notify
    try:
        if filename.getExtension().lower() in ("gltf", "glb"):
            return _load_gltf(filename)
        ShowBaseLoader._loadPythonFileTypes()  # other Python loader plug-ins register this way
        opts = LoaderOptions(LoaderOptions.LF_report_errors | LoaderOptions.LF_no_cache)
        node = Loader.getGlobalPtr().loadSync(filename, opts)
    finally:
        notify.setOstreamPtr(previous, False)
    text = captured.getData().decode("utf-8", "replace")
    warnings = []
    for m in _TEXTURE_MISSING.finditer(text):
        name = m.group(1) or m.group(2)
        name = _as_named(name)
        warning = f"{path}: texture {name} not found; drawing untextured"
        if warning not in warnings:
            warnings.append(warning)
    if node is None:
        return None, [text.strip().splitlines()[-1] if text.strip() else "no loader accepted it"]
    return NodePath(node), warnings


def _load_gltf(filename: Any) -> tuple[Any, list[str]]:
    """panda3d-gltf called directly: its failures become a reason, its prints stay off stdout."""
    import contextlib
    import io

    from panda3d.core import NodePath

    chatter = io.StringIO()
    try:
        import gltf

        with contextlib.redirect_stdout(chatter):
            node = gltf.load_model(filename.toOsSpecific())
    except Exception as exc:  # panda3d-gltf raises assertion and key errors on what it refuses
        return None, [f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"]
    log.debug("panda3d-gltf: %s", chatter.getvalue().strip())
    return NodePath(node), []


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

    fmt = _format()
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


def load_model(path: str | Path) -> LoadedModel:
    """Load a model file into geo-sets; a user mistake raises :class:`UserError` (one line)."""
    text = str(path)
    suffix = Path(text).suffix.lower()
    root, warnings = load_node(path)
    if root is None:
        if suffix in (".gltf", ".glb"):
            try:
                geosets = read_gltf(text)
            except (GltfError, KeyError, ValueError, IndexError) as exc:
                raise UserError(f"{text}: not a glTF file that loads ({exc})") from None
            why = warnings[0] if warnings else "refused"
            warnings = [
                f"{text}: panda3d-gltf could not load it ({why}); read by dynfx's glTF reader"
            ]
            return LoadedModel(text, geosets, warnings)
        raise UserError(
            f"{text}: Panda3D could not load it as a model "
            "(expected OpenFlight .flt, egg, bam, glTF or OBJ)"
        )
    return LoadedModel(text, geosets_from_node(root), warnings)


def load_explodable(
    path: str | Path,
    on_warning: Callable[[str], None] | None = None,
    keep_quads: bool = True,
) -> ExplodableForm:
    """Load ``path`` and convert it to the explodable form.

    ``keep_quads`` reads egg, OpenFlight and OBJ sources' polygons before Panda3D triangulates
    them, so that flat convex quads explode whole (other formats have no quads to keep);
    ``keep_quads=False`` takes the triangles Panda3D draws.
    Raises :class:`UserError` when the file is missing, does not load or has no triangles.
    Warnings (a texture that is not found) go to ``on_warning`` (default: this module's logger).
    """
    model = load_source_polygons(path) if keep_quads else load_model(path)
    for w in model.warnings:
        (on_warning or log.warning)(w)
    form = model.explodable()
    require_surface(str(path), form)
    return form


#: sources whose polygons Panda3D's egg library can read before they are triangulated
POLYGON_SOURCES = (".egg", ".flt", ".obj")
_CONVERTERS = {".flt": "flt2egg", ".obj": "obj2egg"}
PLANAR_COS = 1.0 - 1e-6  # a quad whose corner normals agree this well is flat and convex


def _source_suffix(text: str) -> str:
    name = text.lower()
    for ext in (".pz", ".gz"):
        if name.endswith(ext):
            name = name[: -len(ext)]
    return Path(name).suffix


def _egg_of(filename: Any, text: str) -> tuple[Any, Any, list[str]]:
    """An EggData for a polygon source (flt2egg / obj2egg first for OpenFlight and OBJ)."""
    import os
    import subprocess
    import tempfile

    import panda3d
    from panda3d.core import Filename
    from panda3d.egg import EggData

    suffix = _source_suffix(filename.getFullpath())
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
            w = f"{text}: texture {_as_named(m.group(1))} not found; drawing untextured"
            if w not in warnings:
                warnings.append(w)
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
        raise UserError(
            f"{text}: Panda3D could not load it as a model "
            "(expected OpenFlight .flt, egg, bam, glTF or OBJ)"
        )
    return data, filename, warnings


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
    clipping (:func:`dynfx.explosions.form.triangulate_polygon`): concave polygons too."""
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


def load_source_polygons(path: str | Path) -> LoadedModel:
    """Load an egg, OpenFlight or OBJ file's polygons before Panda3D triangulates them (quads
    stay quads); other formats load as :func:`load_model` does."""
    text = str(path)
    filename = _resolve(path)
    if _source_suffix(filename.getFullpath()) not in POLYGON_SOURCES:
        return load_model(path)
    data, _, warnings = _egg_of(filename, text)
    model_dir = Path(filename.toOsSpecific()).parent
    geosets, counts, missing = polygon_geosets(data, model_dir)
    for name in sorted(missing):
        w = f"{text}: texture {_as_named(name)} not found; drawing untextured"
        if w not in warnings:
            warnings.append(w)
    model = LoadedModel(text, geosets, warnings)
    model.source_primitives = counts
    return model


def require_surface(path: str, form: ExplodableForm) -> None:
    if form.num_fragments == 0:
        found = ", ".join(f"{k} {v}" for k, v in sorted(form.report.primitives_before.items()))
        raise UserError(f"{path}: no triangles or quads to explode (found: {found or 'nothing'})")
