"""The ground as triangles, chunk by chunk, at several levels of detail (numpy only).

A :class:`TerrainMesher` cuts a :class:`~dynfx.terrain.heightfield.HeightField` into square chunks
of :data:`CHUNK_CELLS` base cells and builds, for each chunk and each level of :data:`STRIDES`,
the arrays of one Geom (:class:`ChunkArrays`): positions, per-vertex normals, colours and triangles.
Level 0 (stride 1) draws every base cell; a cell a crater deforms (a deformation tile) is drawn from
its fine heights, decimated to about :data:`CRATER_SPACING_M`, instead of the base quad, so the
crater is a real hole cut into the surface. Along a base cell's edge the fine heights are linear
between the corner nodes, as the base mesh's edge is, so tiled and untiled cells meet without a
crack. Coarser levels (stride 2, 4) skip nodes and ignore the tiles (a 4 m crater is a pixel from
where they are drawn). Every chunk hangs *skirts* (vertical strips) below its edges, deep enough
to hide the cracks where neighbouring chunks are drawn at different levels.

Colours come from elevation (above the datum) and slope: wet sand under water, sand near sea
level, grass, scrub higher up, rock on steep slopes, dark soil in a crater's bowl and lighter dug
earth on its rim. Where the elevation is below zero, water is drawn at the datum (sea level) over
the cells that reach below it; the vertex colour's alpha marks water (:data:`WATER_ALPHA`) for the
shader's sun glint. A flat world is drawn in one colour (``flat_colour``).

The mesher only reads the height field; :class:`dynfx.viewer.terrain_node.TerrainNode` turns its
arrays into Panda3D nodes and re-builds only the chunks a change touched.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from dynfx.terrain.heightfield import HeightField, Window

F32 = npt.NDArray[np.float32]
F64 = npt.NDArray[np.float64]
U32 = npt.NDArray[np.uint32]
IDX = npt.NDArray[np.intp]
RGB = tuple[float, float, float]
ChunkKey = tuple[int, int]  # (chunk row cj, chunk column ci)

#: base cells along a chunk's side
CHUNK_CELLS = 32
#: node strides of the levels of detail, finest first
STRIDES = (1, 2, 4)
#: the spacing craters' fine heights are drawn at (metres; the tile is about 0.5 m)
CRATER_SPACING_M = 1.0
#: the alpha of water vertices (land is 1): the shader adds the sun's glint where it is below 1
WATER_ALPHA = 0.5
#: a cell whose every corner is this far below the datum is only water: its sea floor is not drawn
DEEP_M = 1.0
#: how much the land's brightness varies from node to node (a fixed, smooth pattern)
VARIETY = 0.06

SAND: RGB = (0.74, 0.68, 0.50)
WET_SAND: RGB = (0.50, 0.46, 0.36)
GRASS: RGB = (0.31, 0.43, 0.20)
SCRUB: RGB = (0.44, 0.44, 0.28)
HIGH: RGB = (0.50, 0.47, 0.40)
ROCK: RGB = (0.46, 0.43, 0.40)
SOIL: RGB = (0.20, 0.15, 0.10)
DUG: RGB = (0.45, 0.36, 0.25)
SHALLOW: RGB = (0.22, 0.46, 0.55)
DEEP: RGB = (0.05, 0.17, 0.33)


def _mix(a: F64, b: RGB | F64, t: F64) -> F64:
    """``a`` towards ``b`` by ``t`` (n,) in [0, 1]."""
    out: F64 = a + (np.asarray(b, np.float64) - a) * t[:, None]
    return out


def _ramp(x: F64, x0: float, x1: float) -> F64:
    out: F64 = np.clip((x - x0) / (x1 - x0), 0.0, 1.0)
    return out


def land_colours(
    elevation: npt.ArrayLike,
    up: npt.ArrayLike,
    offset: npt.ArrayLike | None = None,
    flat_colour: RGB | None = None,
) -> F32:
    """RGBA (n, 4) of land at ``elevation`` (m above the datum) with normals' z ``up``, and a
    crater's change of height ``offset`` (m: the bowl is below 0, the rim above)."""
    e = np.ravel(np.asarray(elevation, np.float64))
    nz = np.ravel(np.asarray(up, np.float64))
    n = len(e)
    if flat_colour is not None:
        c = np.tile(np.asarray(flat_colour, np.float64), (n, 1))
    else:
        c = np.tile(np.asarray(GRASS, np.float64), (n, 1))
        c = _mix(c, SCRUB, _ramp(e, 150.0, 450.0))
        c = _mix(c, HIGH, _ramp(e, 700.0, 1200.0))
        c = _mix(c, SAND, 1.0 - _ramp(e, 2.0, 6.0))
        c = _mix(c, WET_SAND, 1.0 - _ramp(e, -1.0, 0.2))
        c = _mix(c, ROCK, 1.0 - _ramp(nz, 0.72, 0.88))  # 28 to 44 degrees: scree to rock
    out = np.ones((n, 4), np.float32)
    out[:, :3] = c
    return out if offset is None else crater_tint(out, offset)


def crater_tint(
    colours: npt.ArrayLike, offset: npt.ArrayLike, slope: npt.ArrayLike | None = None
) -> F32:
    """RGBA ``colours`` (n, 4) where a crater changed the height by ``offset`` (n,) metres, its
    offsets sloping by ``slope`` (n,; their gradient's length): dug earth wherever the crater
    moved the ground (its rim, and the bowl's wall where the offset passes through zero), dark
    soil deeper in the bowl."""
    c = np.asarray(colours, np.float64)
    o = np.ravel(np.asarray(offset, np.float64))
    moved = _ramp(np.abs(o), 0.005, 0.08)
    if slope is not None:
        moved = np.maximum(moved, _ramp(np.ravel(np.asarray(slope, np.float64)), 0.02, 0.15))
    rgb = _mix(c[:, :3], DUG, 0.85 * moved)
    rgb = _mix(rgb, SOIL, _ramp(-o, 0.05, 0.8))
    out = c.astype(np.float32)
    out[:, :3] = rgb
    return out


#: the ground's detail texture: size, and lattice cells across it of each channel (R tufts,
#: G grain, B patches, A smaller patches); the shader samples it at two scales
DETAIL_SIZE = 256
DETAIL_CELLS = (8, 32, 4, 16)


def ground_detail(size: int = DETAIL_SIZE, seed: int = 7) -> npt.NDArray[np.uint8]:
    """The ground's detail texture (size, size, 4) RGBA uint8, tiling: four channels of value
    noise of different grain (:data:`DETAIL_CELLS`), mean about 0.5. The terrain's shader turns
    them into grass tufts and grain (one sample every few metres) and into patches of soil and
    dry grass (another sample over kilometres), so that flat ground is not one colour."""
    from dynfx.clouds.texture import tile_noise

    octaves = (3, 2, 3, 3)
    chans = [
        tile_noise(size, c, o, seed + i)
        for i, (c, o) in enumerate(zip(DETAIL_CELLS, octaves, strict=True))
    ]
    out: npt.NDArray[np.uint8] = np.round(np.stack(chans, axis=-1) * 255.0).astype(np.uint8)
    return out


def _node_noise(shape: tuple[int, ...], seed: int = 11) -> F64:
    """A fixed pattern in [-1, 1] per node, smoothed over neighbours (patches a few cells wide)."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(-1.0, 1.0, shape)
    for axis in (0, 1):  # two passes of a 1-2-1 filter along each axis
        for _ in range(2):
            a = 0.25 * np.roll(a, 1, axis) + 0.5 * a + 0.25 * np.roll(a, -1, axis)
    out: F64 = a / max(float(np.abs(a).max()), 1e-9)
    return out


def water_colours(depth: npt.ArrayLike) -> F32:
    """RGBA (n, 4) of the sea's surface over ``depth`` metres of water (alpha marks water)."""
    d = np.ravel(np.asarray(depth, np.float64))
    c = _mix(np.tile(np.asarray(SHALLOW, np.float64), (len(d), 1)), DEEP, _ramp(d, 0.0, 40.0))
    out = np.full((len(d), 4), WATER_ALPHA, np.float32)
    out[:, :3] = c
    return out


def grid_normals(z: npt.ArrayLike, cell: float) -> F32:
    """Unit normals (ny+1, nx+1, 3) of a height grid from central differences (one-sided at
    the edges); rows run north."""
    za = np.asarray(z, np.float64)
    dzdy, dzdx = np.gradient(za, cell)
    n = np.stack([-dzdx, -dzdy, np.ones_like(za)], axis=-1)
    out: F32 = (n / np.linalg.norm(n, axis=-1, keepdims=True)).astype(np.float32)
    return out


def strided(a: int, b: int, s: int) -> IDX:
    """``a, a + s, ...`` and always ``b``: a level's nodes along one side of a chunk."""
    out: IDX = np.unique(np.r_[np.arange(a, b, s), b]).astype(np.intp)
    return out


def _divisor_step(k: int, fine: float, spacing: float) -> int:
    """The largest divisor ``d`` of ``k`` with ``d * fine <= spacing`` (at least 1)."""
    best = 1
    for d in range(1, k + 1):
        if k % d == 0 and d * fine <= spacing + 1e-9:
            best = d
    return best


def _quads(nj: int, ni: int, base: int = 0) -> tuple[IDX, IDX, IDX, IDX]:
    """Corner indices (each (nj-1, ni-1)) of the cells of an ``nj x ni`` node grid: south-west,
    south-east, north-east, north-west."""
    idx = base + np.arange(nj * ni, dtype=np.intp).reshape(nj, ni)
    return idx[:-1, :-1], idx[:-1, 1:], idx[1:, 1:], idx[1:, :-1]


def _two_triangles(a: IDX, b: IDX, c: IDX, d: IDX) -> IDX:
    """Triangles (m, 3) of quads ``a b c d`` (counter-clockwise from above)."""
    t1 = np.stack([a, b, c], axis=-1).reshape(-1, 3)
    t2 = np.stack([a, c, d], axis=-1).reshape(-1, 3)
    out: IDX = np.concatenate([t1, t2])
    return out


def _face_towards(vertices: F32, tris: IDX, want: tuple[float, float, float]) -> IDX:
    """``tris`` (a strip of like triangles) wound so that the first one's normal points along
    ``want``: all are flipped or none."""
    if len(tris) == 0:
        return tris
    p = vertices.astype(np.float64)
    a, b, c = p[tris[0, 0]], p[tris[0, 1]], p[tris[0, 2]]
    if float(np.dot(np.cross(b - a, c - a), want)) >= 0:
        return tris
    out: IDX = tris[:, [0, 2, 1]]
    return out


@dataclass(frozen=True)
class ChunkArrays:
    """One Geom's worth of a chunk at one level: vertices, normals, colours (RGBA) and triangles,
    and how many vertices each part has (surface, craters, skirts, water, in that order)."""

    vertices: F32
    normals: F32
    colours: F32
    triangles: U32
    surface: int
    crater: int
    skirt: int
    water: int

    @property
    def vertex_count(self) -> int:
        return int(len(self.vertices))

    @property
    def triangle_count(self) -> int:
        return int(len(self.triangles))


class _Parts:
    """Vertex arrays and triangles gathered part by part."""

    def __init__(self) -> None:
        self.v: list[F32] = []
        self.n: list[F32] = []
        self.c: list[F32] = []
        self.t: list[IDX] = []
        self.count = 0

    def add(
        self, v: F32, n: F32, c: F32, tris: IDX, face: tuple[float, float, float] | None = None
    ) -> None:
        """Add vertices and triangles (indexing them from 0; counter-clockwise from above unless
        ``face`` says which way a strip of them must face)."""
        tris = tris.reshape(-1, 3)
        if face is not None:
            tris = _face_towards(v, tris, face)
        self.v.append(v.astype(np.float32))
        self.n.append(n.astype(np.float32))
        self.c.append(c.astype(np.float32))
        self.t.append(tris + self.count)
        self.count += len(v)

    def arrays(self, counts: tuple[int, int, int, int]) -> ChunkArrays:
        return ChunkArrays(
            np.concatenate(self.v),
            np.concatenate(self.n),
            np.concatenate(self.c),
            np.ascontiguousarray(np.concatenate(self.t), dtype=np.uint32),
            *counts,
        )


class TerrainMesher:
    """Builds the arrays of every chunk of ``ground`` at every level (see the module's doc)."""

    def __init__(
        self,
        ground: HeightField,
        *,
        chunk: int = CHUNK_CELLS,
        strides: Iterable[int] = STRIDES,
        flat_colour: RGB | None = None,
        crater_spacing: float = CRATER_SPACING_M,
        floor: float | None = None,
    ) -> None:
        """``floor``: a height the skirts on the world's outer edges reach down to at least
        (default: as deep as the skirts inside the world)."""
        self.ground = ground
        self.chunk = int(chunk)
        self.strides = tuple(int(s) for s in strides)
        if self.chunk < 1 or not self.strides or min(self.strides) < 1:
            raise ValueError("chunks and strides must be positive")
        self.flat_colour = flat_colour
        g = ground
        self.cols = math.ceil(g.nx / self.chunk)
        self.rows = math.ceil(g.ny / self.chunk)
        self.step = _divisor_step(g.k, g.fine, crater_spacing)
        z = g.z.astype(np.float64)
        self._z = z
        self._elev = z - g.datum.astype(np.float64)
        self._normals = grid_normals(z, g.cell)
        dzdy, dzdx = np.gradient(z, g.cell)
        self._grad = np.stack([dzdx, dzdy], axis=-1)
        colours = land_colours(self._elev, self._normals[..., 2], None, flat_colour)
        if flat_colour is None:  # a little variety, as of vegetation, helps the eye read relief
            colours[:, :3] *= 1.0 + VARIETY * _node_noise(z.shape).reshape(-1, 1)
        self._colours = colours.reshape(z.shape + (4,))
        self.datum64 = g.datum.astype(np.float64)
        self.floor = None if floor is None else float(floor)

    # -- layout ----------------------------------------------------------------------------------
    @property
    def keys(self) -> list[ChunkKey]:
        return [(cj, ci) for cj in range(self.rows) for ci in range(self.cols)]

    def cells(self, key: ChunkKey) -> tuple[int, int, int, int]:
        """Base cells ``(i0, j0, i1, j1)`` of chunk ``key``."""
        cj, ci = key
        c, g = self.chunk, self.ground
        return ci * c, cj * c, min(g.nx, ci * c + c), min(g.ny, cj * c + c)

    def chunks_touching(self, win: Window) -> list[ChunkKey]:
        """The chunks whose cells meet the window (what a change must re-build)."""
        c = self.chunk
        i0, j0 = max(0, win.i0), max(0, win.j0)
        i1, j1 = min(self.ground.nx, win.i1), min(self.ground.ny, win.j1)
        if i0 >= i1 or j0 >= j1:
            return []
        return [
            (cj, ci)
            for cj in range(j0 // c, (j1 - 1) // c + 1)
            for ci in range(i0 // c, (i1 - 1) // c + 1)
        ]

    def tiled_chunks(self) -> set[ChunkKey]:
        """The chunks holding a deformation tile now."""
        c = self.chunk
        return {(int(j) // c, int(i) // c) for j, i in self.ground.tiled_cells()}

    def centre(self, key: ChunkKey) -> tuple[float, float, float]:
        i0, j0, i1, j1 = self.cells(key)
        g = self.ground
        zc = float(self._z[j0 : j1 + 1, i0 : i1 + 1].mean())
        return (g.x0 + 0.5 * (i0 + i1) * g.cell, g.y0 + 0.5 * (j0 + j1) * g.cell, zc)

    def radius(self, key: ChunkKey) -> float:
        """Half the chunk's diagonal (metres)."""
        i0, j0, i1, j1 = self.cells(key)
        return 0.5 * math.hypot(i1 - i0, j1 - j0) * self.ground.cell

    def switches(self, key: ChunkKey) -> list[tuple[float, float]]:
        """(far, near) distances from the chunk's centre at which each level is drawn."""
        r = self.radius(key)  # the finest level within 1.5 radii, then 4, 6.5, ... radii
        edges = [0.0] + [r * (1.5 + 2.5 * n) for n in range(len(self.strides) - 1)] + [1e9]
        return [(edges[n + 1], edges[n]) for n in range(len(self.strides))]

    # -- the surround ----------------------------------------------------------------------------
    def surround(self, reach: float) -> ChunkArrays:
        """The ground carried on from the box's edges out to ``reach`` metres beyond them: each
        edge node's height (the datum where it is under water) and colour run straight outwards,
        and each corner node's over the corner beyond it."""
        g = self.ground
        z, d = self._z, self.datum64
        wet = self._elev < 0.0
        h = np.where(wet, d, z)
        col = self._colours.copy()
        if wet.any():
            col[wet] = water_colours(np.maximum(-self._elev[wet], 0.0))
        up = np.array([0.0, 0.0, 1.0], np.float32)
        nrm = np.where(wet[..., None], up, self._normals)
        edges = [  # node indices (j, i) along each edge, and its outward direction
            ((np.zeros(g.nx + 1, np.intp), np.arange(g.nx + 1)), (0.0, -1.0)),
            ((np.full(g.nx + 1, g.ny), np.arange(g.nx + 1)), (0.0, 1.0)),
            ((np.arange(g.ny + 1), np.zeros(g.ny + 1, np.intp)), (-1.0, 0.0)),
            ((np.arange(g.ny + 1), np.full(g.ny + 1, g.nx)), (1.0, 0.0)),
        ]
        parts = _Parts()
        for (jj, ii), (ox, oy) in edges:
            inner = np.stack([g.x0 + ii * g.cell, g.y0 + jj * g.cell, h[jj, ii]], axis=-1)
            outer = inner + np.array([ox * reach, oy * reach, 0.0])
            m = len(jj)
            seg = np.arange(m - 1)
            tris = np.concatenate(
                [np.stack([seg, seg + 1, seg + m + 1], axis=-1),
                 np.stack([seg, seg + m + 1, seg + m], axis=-1)]
            )  # fmt: skip
            v = np.concatenate([inner, outer]).astype(np.float32)
            n = np.concatenate([nrm[jj, ii], np.tile(up, (m, 1))])
            c = np.concatenate([col[jj, ii], col[jj, ii]])
            parts.add(v, n, c, tris, (0.0, 0.0, 1.0))
        for cj, ci, ox, oy in (
            (0, 0, -1, -1),
            (0, g.nx, 1, -1),
            (g.ny, 0, -1, 1),
            (g.ny, g.nx, 1, 1),
        ):
            p = np.array([g.x0 + ci * g.cell, g.y0 + cj * g.cell, h[cj, ci]])
            quad = [
                p,
                p + [ox * reach, 0, 0],
                p + [ox * reach, oy * reach, 0],
                p + [0, oy * reach, 0],
            ]
            v = np.array(quad, np.float32)
            parts.add(
                v,
                np.tile(up, (4, 1)),
                np.tile(col[cj, ci], (4, 1)),
                np.array([[0, 1, 2], [0, 2, 3]]),
                (0.0, 0.0, 1.0),
            )
        out = parts.arrays((0, 0, 0, 0))
        return ChunkArrays(
            out.vertices, out.normals, out.colours, out.triangles, out.vertex_count, 0, 0, 0
        )

    # -- building ------------------------------------------------------------------------------
    def build(self, key: ChunkKey, level: int) -> ChunkArrays:
        """The arrays of chunk ``key`` at level ``level`` (an index into the strides)."""
        g = self.ground
        s = self.strides[level]
        i0, j0, i1, j1 = self.cells(key)
        ii, jj = strided(i0, i1, s), strided(j0, j1, s)
        rows, cols = np.meshgrid(jj, ii, indexing="ij")
        nj, ni = rows.shape
        verts = np.stack(
            [g.x0 + cols * g.cell, g.y0 + rows * g.cell, self._z[rows, cols]], axis=-1
        ).reshape(-1, 3)
        normals = self._normals[rows, cols].reshape(-1, 3)
        colours = self._colours[rows, cols].reshape(-1, 4)
        a, b, c, d = _quads(nj, ni)
        elev = self._elev[rows, cols]
        deep = (
            (elev[:-1, :-1] < -DEEP_M)
            & (elev[:-1, 1:] < -DEEP_M)
            & (elev[1:, :-1] < -DEEP_M)
            & (elev[1:, 1:] < -DEEP_M)
        )
        keep = ~deep
        tiled: list[tuple[int, int]] = []
        if s == 1 and len(g.craters):
            cells = g.tiled_cells()
            inside = (
                (cells[:, 0] >= j0) & (cells[:, 0] < j1) & (cells[:, 1] >= i0) & (cells[:, 1] < i1)
            )
            tiled = [(int(j), int(i)) for j, i in cells[inside]]
            for j, i in tiled:
                keep[j - j0, i - i0] = False
        parts = _Parts()
        tris = _two_triangles(a[keep], b[keep], c[keep], d[keep])
        parts.add(verts.astype(np.float32), normals, colours, tris)
        crater = 0
        for j, i in tiled:
            crater += self._crater_cell(parts, j, i)
        skirt = self._skirts(parts, key, s, verts, normals, colours, (nj, ni), tiled)
        water = self._water(parts, rows, cols, (a, b, c, d))
        return parts.arrays((nj * ni, crater, skirt, water))

    def _crater_cell(self, parts: _Parts, j: int, i: int) -> int:
        """A tiled base cell drawn from its fine heights (decimated); returns its vertex count.

        Its normals and colours are the base mesh's, interpolated over the cell, changed only by
        the crater (its offsets' slope, and soil in the bowl, dug earth on the rim): where the
        crater has not reached, the cell looks exactly like the base quad it replaces.
        """
        g = self.ground
        k = g.k
        q = strided(0, k, self.step)
        whole = g.fine_heights(j, i)
        offset = whole - self._bilinear_in(self._z, j, i, np.linspace(0.0, 1.0, k + 1))
        u = q / k
        U, V = np.meshgrid(u, u)
        x = g.x0 + (i + U) * g.cell
        y = g.y0 + (j + V) * g.cell
        ox, oy = self._offset_slope(offset, j, i, q)
        bx = self._bilinear_in(self._grad[..., 0], j, i, u)
        by = self._bilinear_in(self._grad[..., 1], j, i, u)
        nrm = np.stack([-(bx + ox), -(by + oy), np.ones_like(bx)], axis=-1).reshape(-1, 3)
        nrm /= np.sqrt((nrm * nrm).sum(axis=1, keepdims=True))
        base_colours = np.stack(
            [
                self._bilinear_in(self._colours[..., c].astype(np.float64), j, i, u)
                for c in range(4)
            ],
            axis=-1,
        ).reshape(-1, 4)
        colours = crater_tint(base_colours, offset[np.ix_(q, q)].ravel(), np.hypot(ox, oy).ravel())
        verts = np.stack([x, y, whole[np.ix_(q, q)]], axis=-1).reshape(-1, 3).astype(np.float32)
        n = len(q)
        tris = _two_triangles(*_quads(n, n))
        parts.add(verts, nrm.astype(np.float32), colours, tris)
        return n * n

    @staticmethod
    def _bilinear_in(grid: F64, j: int, i: int, s: F64) -> F64:
        """``grid`` interpolated at fractions ``s x s`` of cell ``(j, i)`` (rows: north)."""
        u, v = s[None, :], s[:, None]
        out: F64 = (grid[j, i] * (1 - u) + grid[j, i + 1] * u) * (1 - v) + (
            grid[j + 1, i] * (1 - u) + grid[j + 1, i + 1] * u
        ) * v
        return out

    def _offset_slope(self, offset: F64, j: int, i: int, q: IDX) -> tuple[F64, F64]:
        """The slope (d/dx, d/dy) of a crater's offsets at the fine nodes ``q x q`` of cell
        ``(j, i)``: central differences over its fine offsets and a ring of the ground's one
        fine step outside them (so that cells sharing an edge agree on its nodes)."""
        g = self.ground
        k = g.k
        ext = np.zeros((k + 3, k + 3))
        ext[1:-1, 1:-1] = offset
        a = np.arange(-1, k + 2) / k
        lo, hi = np.full(k + 3, -1 / k), np.full(k + 3, 1 + 1 / k)
        rx = np.concatenate([a, a, lo, hi])
        ry = np.concatenate([lo, hi, a, a])
        px, py = g.x0 + (i + rx) * g.cell, g.y0 + (j + ry) * g.cell
        ring = g.height(px, py) - self._base_height(px, py)
        n = k + 3
        ext[0, :], ext[-1, :] = ring[:n], ring[n : 2 * n]
        ext[:, 0], ext[:, -1] = ring[2 * n : 3 * n], ring[3 * n :]
        r, c = q[:, None] + 1, q[None, :] + 1
        dx = (ext[r, c + 1] - ext[r, c - 1]) / (2.0 * g.fine)
        dy = (ext[r + 1, c] - ext[r - 1, c]) / (2.0 * g.fine)
        return dx, dy

    def _base_height(self, x: F64, y: F64) -> F64:
        """The undeformed ground's bilinear height at points (edges clamped)."""
        g = self.ground
        fx = np.clip((x - g.x0) / g.cell, 0.0, g.nx)
        fy = np.clip((y - g.y0) / g.cell, 0.0, g.ny)
        i = np.minimum(fx.astype(np.intp), g.nx - 1)
        j = np.minimum(fy.astype(np.intp), g.ny - 1)
        u, v = fx - i, fy - j
        z = self._z
        out: F64 = (z[j, i] * (1 - u) + z[j, i + 1] * u) * (1 - v) + (
            z[j + 1, i] * (1 - u) + z[j + 1, i + 1] * u
        ) * v
        return out

    def _skirts(
        self,
        parts: _Parts,
        key: ChunkKey,
        stride: int,
        verts: F64,
        normals: F32,
        colours: F32,
        shape: tuple[int, int],
        tiled: list[tuple[int, int]],
    ) -> int:
        """Vertical strips below the chunk's four edges; returns their vertex count."""
        nj, ni = shape
        i0, j0, i1, j1 = self.cells(key)
        g = self.ground
        idx = np.arange(nj * ni).reshape(nj, ni)
        depth = self._skirt_depth(key)
        tiled_set = set(tiled)
        ii, jj = strided(i0, i1, stride), strided(j0, j1, stride)
        edges = [  # nodes along the edge, the cell beside each segment, on the world's border
            (idx[0, :], [(j0, int(i)) for i in ii[:-1]], j0 == 0, (0, -1, 0)),
            (idx[-1, :], [(j1 - 1, int(i)) for i in ii[:-1]], j1 == g.ny, (0, 1, 0)),
            (idx[:, 0], [(int(j), i0) for j in jj[:-1]], i0 == 0, (-1, 0, 0)),
            (idx[:, -1], [(int(j), i1 - 1) for j in jj[:-1]], i1 == g.nx, (1, 0, 0)),
        ]
        total = 0
        for nodes, beside, border, face in edges:
            top = verts[nodes]
            low = top.copy()
            low[:, 2] = top[:, 2] - depth
            if border and self.floor is not None:
                low[:, 2] = np.minimum(low[:, 2], self.floor)
            m = len(nodes)
            seg = np.arange(m - 1)
            if tiled_set:  # a crater's hole has no wall at the chunk's edge
                seg = np.array([k for k in seg if beside[k] not in tiled_set], dtype=np.intp)
            # vertices: the edge's top row (0..m-1), then its bottom row (m..2m-1)
            v = np.concatenate([top, low]).astype(np.float32)
            n = np.concatenate([normals[nodes], normals[nodes]])
            c = np.concatenate([colours[nodes], colours[nodes]])
            c[m:, :3] *= 0.8
            tris = np.concatenate(
                [np.stack([seg, seg + m, seg + m + 1], axis=-1),
                 np.stack([seg, seg + m + 1, seg + 1], axis=-1)]
            )  # fmt: skip
            parts.add(v, n, c, tris, face)
            total += 2 * m
        return total

    def _skirt_depth(self, key: ChunkKey) -> float:
        """Deeper than the largest step between the finest and coarsest levels along the edges."""
        i0, j0, i1, j1 = self.cells(key)
        z = self._z
        worst = 0.0
        s = max(self.strides)
        for line, a, b in (
            (z[j0, i0 : i1 + 1], i0, i1),
            (z[j1, i0 : i1 + 1], i0, i1),
            (z[j0 : j1 + 1, i0], j0, j1),
            (z[j0 : j1 + 1, i1], j0, j1),
        ):
            coarse = strided(a, b, s) - a
            approx = np.interp(np.arange(len(line)), coarse, line[coarse])
            worst = max(worst, float(np.abs(approx - line).max()))
        return worst + 1.0 + 0.01 * self.ground.cell

    def _water(self, parts: _Parts, rows: IDX, cols: IDX, quads: tuple[IDX, IDX, IDX, IDX]) -> int:
        """The sea's surface at the datum over the cells that reach below it."""
        g = self.ground
        elev = self._elev[rows, cols].ravel()
        a, b, c, d = quads
        wet = (elev[a] < 0) | (elev[b] < 0) | (elev[c] < 0) | (elev[d] < 0)
        if not wet.any():
            return 0
        used = np.unique(np.concatenate([a[wet], b[wet], c[wet], d[wet]]))
        remap = np.full(rows.size, -1, np.intp)
        remap[used] = np.arange(len(used))
        jf, if_ = rows.ravel()[used], cols.ravel()[used]
        datum = g.datum[jf, if_].astype(np.float64)
        v = np.stack([g.x0 + if_ * g.cell, g.y0 + jf * g.cell, datum], axis=-1)
        n = np.zeros((len(used), 3), np.float32)
        n[:, 2] = 1.0
        col = water_colours(np.maximum(-elev[used], 0.0))
        tris = _two_triangles(remap[a[wet]], remap[b[wet]], remap[c[wet]], remap[d[wet]])
        parts.add(v.astype(np.float32), n, col, tris)
        return int(len(used))


__all__ = [
    "CHUNK_CELLS",
    "CRATER_SPACING_M",
    "STRIDES",
    "WATER_ALPHA",
    "ChunkArrays",
    "ChunkKey",
    "TerrainMesher",
    "grid_normals",
    "ground_detail",
    "crater_tint",
    "land_colours",
    "strided",
    "water_colours",
]
