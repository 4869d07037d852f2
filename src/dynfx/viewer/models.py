"""Models through Panda3D into the explodable form's arrays.

Any file Panda3D can load -- OpenFlight ``.flt`` (the thesis's Multigen files), egg, bam, glTF
(panda3d-gltf) and OBJ -- or a model on Panda3D's model path (``teapot``, ``models/panda``) becomes
a list of :class:`~dynfx.explosions.form.GeoSet` s and from them an
:class:`~dynfx.explosions.form.ExplodableForm`. Egg, OpenFlight and OBJ sources are read as polygons
before Panda3D triangulates them (:mod:`dynfx.viewer.egg_polygons`), so quads stay quads; other
files are read from the scene graph Panda3D loads (:mod:`dynfx.viewer.node_geosets`).

A texture that does not load (``tank.FLT`` names ``C:/Work/Vehicles/...``) is a warning, not an
error: the model draws untextured (:mod:`dynfx.viewer.model_messages`). glTF files panda3d-gltf
refuses (a ``LINE_LOOP``) are read by :func:`dynfx.explosions.gltf.read_gltf`.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dynfx.errors import UserError
from dynfx.explosions.form import ExplodableForm, GeoSet, convert
from dynfx.explosions.gltf import GltfError, read_gltf
from dynfx.viewer.egg_polygons import POLYGON_SOURCES, polygon_geosets, read_egg, source_suffix
from dynfx.viewer.model_messages import NOT_A_MODEL, add_once, missing_texture
from dynfx.viewer.node_geosets import geosets_from_node

log = logging.getLogger(__name__)

_TEXTURE_MISSING = re.compile(r'Texture "([^"]+)" does not exist|couldn\'t read: (\S+)')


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


def resolve(path: str | Path) -> Any:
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

    filename = resolve(path)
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
    warnings: list[str] = []
    for m in _TEXTURE_MISSING.finditer(text):
        add_once(warnings, missing_texture(str(path), m.group(1) or m.group(2)))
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
        raise UserError(f"{text}: {NOT_A_MODEL}")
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


def load_source_polygons(path: str | Path) -> LoadedModel:
    """Load an egg, OpenFlight or OBJ file's polygons before Panda3D triangulates them (quads
    stay quads); other formats load as :func:`load_model` does."""
    text = str(path)
    filename = resolve(path)
    if source_suffix(filename.getFullpath()) not in POLYGON_SOURCES:
        return load_model(path)
    data, warnings = read_egg(filename, text)
    model_dir = Path(filename.toOsSpecific()).parent
    geosets, counts, missing = polygon_geosets(data, model_dir)
    for name in sorted(missing):
        add_once(warnings, missing_texture(text, name))
    model = LoadedModel(text, geosets, warnings)
    model.source_primitives = counts
    return model


def require_surface(path: str, form: ExplodableForm) -> None:
    if form.num_fragments == 0:
        found = ", ".join(f"{k} {v}" for k, v in sorted(form.report.primitives_before.items()))
        raise UserError(f"{path}: no triangles or quads to explode (found: {found or 'nothing'})")
