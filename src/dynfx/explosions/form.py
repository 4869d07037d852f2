"""Conversion of drawable geometry to the explodable form (thesis VI.B.1), as array code.

The input is a :class:`GeoSet`, the thesis's pfGeoSet in numpy: one primitive type, vertex
coordinates, an optional index list shared by every per-vertex attribute (as OpenGL and Panda3D
share it), strip/fan lengths, and colours and normals with their *binding* (off, overall, per
primitive, per vertex). The output is an :class:`ExplodableForm`: independent polygons, each with its
own vertices, one normal per polygon, colours in the binding they came in and texture coordinates
kept.

Conversion rules (``docs/explosions.md`` explains each against the thesis):

- indexing is removed: every polygon gets its own copy of every attribute;
- strips and fans become independent triangles that keep their winding -- the odd triangles of a
  strip swap two vertices, exactly as ``GeomTristrips.decompose()`` orders them (``flat_first``
  picks Panda3D's order for ``SM_flat_first_vertex``, a rotation of the same triangle);
- degenerate triangles are dropped: those that repeat a vertex index (strip connectors, as Panda3D
  drops them) and those of zero area (their normal is undefined);
- quads stay quads;
- points and lines are counted and left out: they have no surface to explode (the thesis: "not
  capable of being filled with colors").
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from functools import cached_property
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dynfx.explosions.geometry import corner_mean, polygon_normals

F64 = NDArray[np.float64]
F32 = NDArray[np.float32]
I64 = NDArray[np.int64]


class Primitive(StrEnum):
    """Primitive types of a geo-set (Performer's names, plus fans and OpenGL's point/line types)."""

    POINTS = "points"
    LINES = "lines"
    LINESTRIPS = "linestrips"
    TRIANGLES = "triangles"
    TRISTRIPS = "tristrips"
    TRIFANS = "trifans"
    QUADS = "quads"


class Binding(StrEnum):
    """How an attribute is bound (Performer's PFGS_OFF / OVERALL / PER_PRIM / PER_VERTEX)."""

    OFF = "off"
    OVERALL = "overall"
    PER_PRIMITIVE = "per_primitive"
    PER_VERTEX = "per_vertex"


SURFACE_PRIMITIVES = (Primitive.TRIANGLES, Primitive.TRISTRIPS, Primitive.TRIFANS, Primitive.QUADS)
_STRIPS = (Primitive.TRISTRIPS, Primitive.TRIFANS, Primitive.LINESTRIPS)


@dataclass(frozen=True)
class GeoSet:
    """Drawable geometry of one primitive type (the thesis's pfGeoSet).

    Attributes
    ----------
    primitive : Primitive
    coords : (v, 3) float
        Vertex positions.
    index : (s,) int or None
        The vertex stream as indices into ``coords`` (and every per-vertex attribute); None means
        the stream is ``coords`` in order.
    lengths : (p,) int or None
        Vertices per strip or fan, over the stream (required for strips and fans).
    colors : (4,) | (p, 4) | (v, 4) float, by ``color_binding``
    normals : (3,) | (p, 3) | (v, 3) float, by ``normal_binding`` (the source's; the explodable form
        computes its own, one per polygon)
    texcoords : (v, 2) float or None
        Per-vertex texture coordinates.
    flat_first : bool
        Odd strip triangles in Panda3D's ``SM_flat_first_vertex`` order.
    texture : str or None
        Name or path of the texture image, carried through for renderers.
    """

    primitive: Primitive
    coords: F64
    index: I64 | None = None
    lengths: I64 | None = None
    colors: F32 | None = None
    color_binding: Binding = Binding.OFF
    normals: F64 | None = None
    normal_binding: Binding = Binding.OFF
    texcoords: F64 | None = None
    flat_first: bool = False
    texture: str | None = None

    def __post_init__(self) -> None:
        coords = np.asarray(self.coords, dtype=np.float64).reshape(-1, 3)
        object.__setattr__(self, "coords", coords)
        if self.index is not None:
            index = np.asarray(self.index, dtype=np.int64).reshape(-1)
            if index.size and (index.min() < 0 or index.max() >= len(coords)):
                raise ValueError(f"index refers to vertex {index.max()} of {len(coords)}")
            object.__setattr__(self, "index", index)
        if self.lengths is not None:
            object.__setattr__(
                self, "lengths", np.asarray(self.lengths, dtype=np.int64).reshape(-1)
            )
        elif self.primitive in _STRIPS:
            raise ValueError(f"{self.primitive.value} need lengths")
        if self.lengths is not None and int(self.lengths.sum()) != self.stream_length:
            raise ValueError(
                f"lengths add up to {int(self.lengths.sum())}, the stream has {self.stream_length}"
            )
        if self.colors is not None:
            object.__setattr__(self, "colors", np.asarray(self.colors, dtype=np.float32))
        if self.normals is not None:
            object.__setattr__(self, "normals", np.asarray(self.normals, dtype=np.float64))
        if self.texcoords is not None:
            tc = np.asarray(self.texcoords, dtype=np.float64).reshape(-1, 2)
            if len(tc) != len(coords):
                raise ValueError(f"{len(tc)} texture coordinates for {len(coords)} vertices")
            object.__setattr__(self, "texcoords", tc)
        self._check_binding("colors", self.colors, self.color_binding, 4)
        self._check_binding("normals", self.normals, self.normal_binding, 3)

    def _check_binding(self, name: str, values: Any, binding: Binding, width: int) -> None:
        if binding is Binding.OFF:
            return
        if values is None:
            raise ValueError(f"{name} bound {binding.value} but none given")
        expected = {
            Binding.OVERALL: (width,),
            Binding.PER_PRIMITIVE: (self.num_primitives, width),
            Binding.PER_VERTEX: (len(self.coords), width),
        }[binding]
        if values.shape != expected:
            raise ValueError(
                f"{name} bound {binding.value}: shape {values.shape}, expected {expected}"
            )

    @property
    def stream_length(self) -> int:
        return len(self.coords) if self.index is None else len(self.index)

    @property
    def indexed(self) -> bool:
        return self.index is not None

    @property
    def num_primitives(self) -> int:
        """Primitives as the thesis counts them: strips and fans count one each."""
        if self.lengths is not None:
            return len(self.lengths)
        per = {
            Primitive.POINTS: 1,
            Primitive.LINES: 2,
            Primitive.TRIANGLES: 3,
            Primitive.QUADS: 4,
        }[self.primitive]
        return self.stream_length // per


@dataclass(frozen=True)
class PolygonSet:
    """Independent polygons with the same corner count (3 or 4), in explodable form.

    Attributes
    ----------
    positions : (n, k, 3) float64
    normals : (n, 3) float64, unit, one per polygon (right-handed: counter-clockwise is the front)
    colors : None (binding off) | (4,) overall | (n, 4) per primitive | (n, k, 4) per vertex, float32
    color_binding : Binding
    texcoords : (n, k, 2) float64 or None
    texture : str or None
    """

    positions: F64
    normals: F64
    colors: F32 | None
    color_binding: Binding
    texcoords: F64 | None
    texture: str | None = None

    @property
    def corners(self) -> int:
        return int(self.positions.shape[1])

    def __len__(self) -> int:
        return int(self.positions.shape[0])

    @cached_property
    def rest_centres(self) -> F64:
        """(n, 3) each polygon's centre (the mean of its corners)."""
        return corner_mean(self.positions)

    @cached_property
    def local_corners(self) -> F64:
        """(3, n, k) corners relative to their polygon's centre, one contiguous block per axis
        (what motion needs every frame, computed once)."""
        local = self.positions - self.rest_centres[:, None, :]
        return np.ascontiguousarray(np.moveaxis(local, 2, 0))


@dataclass(frozen=True)
class ConversionReport:
    """What the conversion found and made (``dynfx explodable --json`` prints it)."""

    primitives_before: dict[str, int] = field(default_factory=dict)
    indexed_geosets: int = 0
    geosets: int = 0
    triangles_after: int = 0
    quads_after: int = 0
    degenerate_dropped: int = 0
    color_bindings: dict[str, int] = field(default_factory=dict)
    normal_bindings: dict[str, int] = field(default_factory=dict)
    texcoords_kept: bool = False

    def as_json(self) -> dict[str, Any]:
        return {
            "primitives_before": dict(sorted(self.primitives_before.items())),
            "geosets": self.geosets,
            "indexed_geosets": self.indexed_geosets,
            "triangles_after": self.triangles_after,
            "quads_after": self.quads_after,
            "degenerate_dropped": self.degenerate_dropped,
            "color_bindings": dict(sorted(self.color_bindings.items())),
            "normal_bindings_before": dict(sorted(self.normal_bindings.items())),
            "normal_binding_after": Binding.PER_PRIMITIVE.value,
            "texcoords_kept": self.texcoords_kept,
        }


@dataclass(frozen=True)
class ExplodableForm:
    """A model's polygons in explodable form: every polygon independent, one normal each.

    Fragments are numbered set by set, polygon by polygon: fragment ``i`` of set ``j`` is global
    fragment ``offsets[j] + i``.
    """

    sets: tuple[PolygonSet, ...]
    report: ConversionReport

    @property
    def num_fragments(self) -> int:
        return sum(len(s) for s in self.sets)

    @property
    def num_triangles(self) -> int:
        return sum(len(s) for s in self.sets if s.corners == 3)

    @property
    def num_quads(self) -> int:
        return sum(len(s) for s in self.sets if s.corners == 4)

    @property
    def offsets(self) -> I64:
        """(len(sets) + 1,) start of each set's fragments in the global numbering."""
        return np.concatenate([[0], np.cumsum([len(s) for s in self.sets])]).astype(np.int64)

    def centroids(self) -> F64:
        """(n, 3) each fragment's centre (the mean of its corners)."""
        if not self.sets:
            return np.zeros((0, 3))
        return np.concatenate([s.rest_centres for s in self.sets])

    def normals(self) -> F64:
        """(n, 3) each fragment's unit normal."""
        if not self.sets:
            return np.zeros((0, 3))
        return np.concatenate([s.normals for s in self.sets])

    def bounds(self) -> tuple[F64, F64]:
        """Lowest and highest corner coordinates, each (3,)."""
        pts = np.concatenate([s.positions.reshape(-1, 3) for s in self.sets])
        return pts.min(axis=0), pts.max(axis=0)


# ----- the conversion ---------------------------------------------------------------------------


def _strip_starts(lengths: I64) -> I64:
    return np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)


def triangle_corners(geoset: GeoSet) -> tuple[I64, I64]:
    """Stream positions of each triangle's corners and the primitive each came from.

    Returns
    -------
    corners : (t, 3) int
        Positions in the vertex stream (not yet through ``index``), in drawing order.
    primitive : (t,) int
        The source primitive (strip, fan or triangle) of each triangle.
    """
    p = geoset.primitive
    if p is Primitive.TRIANGLES:
        n = geoset.stream_length // 3
        return np.arange(3 * n, dtype=np.int64).reshape(n, 3), np.arange(n, dtype=np.int64)
    if p not in (Primitive.TRISTRIPS, Primitive.TRIFANS):
        raise ValueError(f"{p.value} do not make triangles")
    assert geoset.lengths is not None
    lengths = geoset.lengths
    tris = np.maximum(lengths - 2, 0)
    total = int(tris.sum())
    prim = np.repeat(np.arange(len(lengths), dtype=np.int64), tris)
    starts = _strip_starts(lengths)[prim]
    first_tri = np.concatenate([[0], np.cumsum(tris)[:-1]]).astype(np.int64)
    i = np.arange(total, dtype=np.int64) - first_tri[prim]  # triangle number within its strip
    if p is Primitive.TRIFANS:
        corners = np.stack([starts, starts + i + 1, starts + i + 2], axis=1)
        return corners, prim
    a, b, c = starts + i, starts + i + 1, starts + i + 2
    odd = (i % 2) == 1
    if geoset.flat_first:  # (v[i], v[i+2], v[i+1]) on odd triangles
        corners = np.stack([a, np.where(odd, c, b), np.where(odd, b, c)], axis=1)
    else:  # (v[i+1], v[i], v[i+2]) on odd triangles, as OpenGL draws them
        corners = np.stack([np.where(odd, b, a), np.where(odd, a, b), c], axis=1)
    return corners, prim


def _polygon_set(
    geoset: GeoSet, corners: I64, prim: I64, vertex_ids: I64
) -> tuple[PolygonSet | None, int]:
    """Gather every attribute for polygons given by stream positions ``corners`` (n, k)."""
    ids = vertex_ids[corners]  # (n, k) vertex numbers
    positions = geoset.coords[ids]
    repeated = np.zeros(len(ids), dtype=bool)
    k = ids.shape[1]
    for a in range(k):
        for b in range(a + 1, k):
            repeated |= ids[:, a] == ids[:, b]
    normals, ok = polygon_normals(positions)
    keep = ok & ~repeated
    dropped = int(len(keep) - keep.sum())
    if not keep.any():
        return None, dropped
    positions, normals, ids, prim = positions[keep], normals[keep], ids[keep], prim[keep]
    colors: F32 | None = None
    if geoset.color_binding is Binding.OVERALL:
        assert geoset.colors is not None
        colors = geoset.colors.copy()
    elif geoset.color_binding is Binding.PER_PRIMITIVE:
        assert geoset.colors is not None
        colors = geoset.colors[prim]
    elif geoset.color_binding is Binding.PER_VERTEX:
        assert geoset.colors is not None
        colors = geoset.colors[ids]
    texcoords = None if geoset.texcoords is None else geoset.texcoords[ids]
    return (
        PolygonSet(
            positions=positions,
            normals=normals,
            colors=colors,
            color_binding=geoset.color_binding,
            texcoords=texcoords,
            texture=geoset.texture,
        ),
        dropped,
    )


def convert_geoset(geoset: GeoSet) -> tuple[PolygonSet | None, int]:
    """Convert one geo-set; returns its polygons (None when it has no surface) and the number of
    degenerate polygons dropped."""
    if geoset.primitive not in SURFACE_PRIMITIVES:
        return None, 0
    vertex_ids = (
        np.arange(len(geoset.coords), dtype=np.int64) if geoset.index is None else geoset.index
    )
    if geoset.primitive is Primitive.QUADS:
        n = geoset.stream_length // 4
        corners = np.arange(4 * n, dtype=np.int64).reshape(n, 4)
        prim = np.arange(n, dtype=np.int64)
    else:
        corners, prim = triangle_corners(geoset)
    return _polygon_set(geoset, corners, prim, vertex_ids)


def _merge(sets: Sequence[PolygonSet]) -> tuple[PolygonSet, ...]:
    """Join consecutive sets that a renderer could draw in one piece (same corners, binding,
    texture and presence of texture coordinates); overall colours merge only when equal."""
    out: list[PolygonSet] = []
    for s in sets:
        if out:
            last = out[-1]
            same = (
                last.corners == s.corners
                and last.color_binding is s.color_binding
                and last.texture == s.texture
                and (last.texcoords is None) == (s.texcoords is None)
            )
            if same and s.color_binding is Binding.OVERALL:
                assert last.colors is not None and s.colors is not None
                same = bool(np.array_equal(last.colors, s.colors))
            if same:
                out[-1] = PolygonSet(
                    positions=np.concatenate([last.positions, s.positions]),
                    normals=np.concatenate([last.normals, s.normals]),
                    colors=(
                        last.colors
                        if s.color_binding in (Binding.OVERALL, Binding.OFF)
                        else np.concatenate([last.colors, s.colors])
                    ),
                    color_binding=s.color_binding,
                    texcoords=(
                        None
                        if s.texcoords is None or last.texcoords is None
                        else np.concatenate([last.texcoords, s.texcoords])
                    ),
                    texture=s.texture,
                )
                continue
        out.append(s)
    return tuple(out)


def convert(geosets: Iterable[GeoSet], merge: bool = True) -> ExplodableForm:
    """Convert drawable geometry to the explodable form (done once per model and kept).

    Parameters
    ----------
    geosets : the model's geo-sets, in drawing order
    merge : join consecutive polygon sets that draw alike (fewer draw calls); the polygon order is
        kept either way
    """
    before: dict[str, int] = {}
    colors: dict[str, int] = {}
    normals: dict[str, int] = {}
    sets: list[PolygonSet] = []
    dropped = 0
    count = indexed = 0
    kept_tex = False
    for g in geosets:
        count += 1
        indexed += int(g.indexed)
        before[g.primitive.value] = before.get(g.primitive.value, 0) + g.num_primitives
        if g.primitive in SURFACE_PRIMITIVES:
            colors[g.color_binding.value] = colors.get(g.color_binding.value, 0) + 1
            normals[g.normal_binding.value] = normals.get(g.normal_binding.value, 0) + 1
        ps, d = convert_geoset(g)
        dropped += d
        if ps is not None:
            sets.append(ps)
            kept_tex |= ps.texcoords is not None
    final = _merge(sets) if merge else tuple(sets)
    report = ConversionReport(
        primitives_before=before,
        geosets=count,
        indexed_geosets=indexed,
        triangles_after=sum(len(s) for s in final if s.corners == 3),
        quads_after=sum(len(s) for s in final if s.corners == 4),
        degenerate_dropped=dropped,
        color_bindings=colors,
        normal_bindings=normals,
        texcoords_kept=kept_tex,
    )
    return ExplodableForm(sets=final, report=report)
