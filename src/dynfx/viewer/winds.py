"""The wind vector simulator on screen: `dynfx winds -r FILE` (thesis IV.D, appendix B).

Keys (appendix B): ``f1`` frame statistics, ``f2`` the 2|3 boundary (opposing winds) and 3|4 (speed
change), ``f3`` the 6|7 boundary, ``f4`` the 5|6 boundary (30 degree heading change), ``f5`` the 0|1
and 1|2 boundaries (speed changes), ``b`` aerial view of the whole world with the eye's limits lifted
(``b`` again returns to where the eye was), ``f`` hides or shows the cell boundaries, ``escape``
exits. The mouse moves the eye as in the modeler (:mod:`dynfx.viewer.eye`).
Beyond the thesis: ``t`` hides or shows the clouds' trails, ``v`` the wind arrows.

Given a world whose ground is not flat (``world=``), the ground is that world's terrain
(:class:`dynfx.viewer.terrain_node.TerrainNode`) instead of the flat card and its chequered cells;
the wind arrows stand on it and the eye stays above it.

Data flows one way: the population state (:mod:`dynfx.winds.population`) is stepped in
:meth:`WindsTool.simulate` (into a spare state: two swap) and only read in
:meth:`WindsTool.sync`, which writes the clouds' puffs to the instance buffer
(:meth:`dynfx.viewer.puffs.PuffField.update_clouds`: clouds ordered incrementally, rows written in
place), the trail lines and the HUD.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from dynfx.viewer.eye import EyeState, MouseEye
from dynfx.viewer.scene import flat_background
from dynfx.viewer.shell import Tool, ViewerApp
from dynfx.winds.cells import CellField
from dynfx.winds.instances import PuffInstances
from dynfx.winds.population import CloudState, copy_state, step

if TYPE_CHECKING:  # pragma: no cover
    from dynfx.clouds.cloudfile import CloudDesign
    from dynfx.terrain.heightfield import HeightField
    from dynfx.terrain.world import World
    from dynfx.winds.scenario import Scenario

F32 = npt.NDArray[np.float32]

TRAIL_POINTS = 48
"""Samples kept per cloud trail."""
TRAIL_EVERY = 2.0
"""Simulated seconds between trail samples (a trail shows the last ~96 s)."""
ARROW_HEIGHT = 30.0
"""Wind arrows lie just above the ground (metres)."""
ARROW_M_PER_MS = 40.0
"""Arrow length per m/s of wind."""


@dataclass(frozen=True, slots=True)
class View:
    name: str
    eye: EyeState


def _look(name: str, pos: tuple[float, float, float], target: tuple[float, float, float]) -> View:
    d = np.subtract(target, pos)
    heading = float(np.degrees(np.arctan2(-d[0], d[1])))
    pitch = float(np.degrees(np.arctan2(d[2], np.hypot(d[0], d[1]))))
    return View(name, EyeState(pos=pos, heading=heading % 360.0, pitch=pitch))


# The appendix's views; the eye stands at the world's south edge of the row it looks into.
VIEWS: dict[str, View] = {
    "f2": _look(
        "cells 2|3 (opposing) and 3|4 (speed change)",
        (7000.0, 0.0, 1000.0),
        (7000.0, 4500.0, 2400.0),
    ),
    "f3": _look("cells 6|7 (opposing)", (4000.0, 5000.0, 1000.0), (4000.0, 9500.0, 2400.0)),
    "f4": _look(
        "cells 5|6 (30 degree heading change)", (2000.0, 5000.0, 1000.0), (2000.0, 9500.0, 2400.0)
    ),
    "f5": _look(
        "cells 0|1 and 1|2 (speed changes)", (3000.0, 0.0, 1000.0), (3000.0, 4500.0, 2400.0)
    ),
}
AERIAL = _look("aerial view of the whole world", (5000.0, -3500.0, 12500.0), (5000.0, 5000.0, 0.0))
START = _look("in the world", (5000.0, 0.0, 1200.0), (5000.0, 5000.0, 2200.0))
EYE_LIMITS = ((0.0, 10_000.0), (0.0, 10_000.0), (3.0, 8000.0))
"""The eye's limits in the world (appendix B), lifted by the aerial view."""


def clamp_eye(eye: EyeState, floor: float | None = None) -> EyeState:
    """The eye within :data:`EYE_LIMITS` (and no lower than ``floor``, the ground's height plus
    the lowest eye height, over real ground)."""
    (x0, x1), (y0, y1), (z0, z1) = EYE_LIMITS
    if floor is not None:
        z0 = max(z0, floor)
    x, y, z = eye.pos
    pos = (min(max(x, x0), x1), min(max(y, y0), y1), min(max(z, z0), z1))
    return eye if pos == eye.pos else replace(eye, pos=pos)


# --- lines from arrays ---------------------------------------------------------------------------


class Lines:
    """A line-segment GeomNode filled from numpy arrays (points, RGBA colours, segment index pairs)."""

    def __init__(self, parent: Any, name: str, thickness: float = 1.0) -> None:
        from panda3d.core import GeomNode, TransparencyAttrib

        self.node = GeomNode(name)
        self.nodepath = parent.attachNewNode(self.node)
        self.nodepath.setLightOff(1)
        self.nodepath.setShaderOff(1)
        self.nodepath.setTransparency(TransparencyAttrib.MAlpha)
        self.nodepath.setRenderModeThickness(thickness)
        self.nodepath.setBin("transparent", 5)
        self.nodepath.setDepthWrite(False)
        self.segments = 0

    def set(self, points: F32, colors: F32, pairs: npt.NDArray[np.uint32]) -> None:
        from panda3d.core import (
            Geom,
            GeomEnums,
            GeomLines,
            GeomVertexArrayFormat,
            GeomVertexData,
            GeomVertexFormat,
            InternalName,
        )

        self.node.removeAllGeoms()
        self.segments = int(pairs.shape[0])
        if self.segments == 0:
            return
        arr = GeomVertexArrayFormat()
        arr.addColumn(InternalName.getVertex(), 3, GeomEnums.NT_float32, GeomEnums.C_point)
        arr.addColumn(InternalName.getColor(), 4, GeomEnums.NT_float32, GeomEnums.C_color)
        fmt = GeomVertexFormat.registerFormat(GeomVertexFormat(arr))
        vdata = GeomVertexData("lines", fmt, Geom.UHDynamic)
        vdata.uncleanSetNumRows(points.shape[0])
        block = np.ascontiguousarray(np.concatenate([points, colors], axis=1), dtype=np.float32)
        memoryview(vdata.modifyArray(0)).cast("B")[:] = block.tobytes()
        prim = GeomLines(Geom.UHDynamic)
        prim.setIndexType(GeomEnums.NT_uint32)
        idx = prim.modifyVertices()
        idx.uncleanSetNumRows(2 * self.segments)
        memoryview(idx).cast("B")[:] = np.ascontiguousarray(pairs, dtype=np.uint32).tobytes()
        geom = Geom(vdata)
        geom.addPrimitive(prim)
        self.node.addGeom(geom)


def boundary_lines(field: CellField, ceiling: float) -> tuple[F32, F32, npt.NDArray[np.uint32]]:
    """The cells' edges on the ground and at the ceiling, and posts at their corners."""
    w = field.world
    xs = [w.x_min + i * field.cell_width for i in range(field.columns + 1)]
    ys = [w.y_min + j * field.cell_depth for j in range(field.rows + 1)]
    pts: list[tuple[float, float, float]] = []
    for z in (2.0, ceiling):
        for x in xs:
            pts += [(x, ys[0], z), (x, ys[-1], z)]
        for y in ys:
            pts += [(xs[0], y, z), (xs[-1], y, z)]
    for x in xs:
        for y in ys:
            pts += [(x, y, 2.0), (x, y, ceiling)]
    p = np.array(pts, dtype=np.float32)
    c = np.tile(np.array([[1.0, 0.95, 0.3, 0.85]], np.float32), (p.shape[0], 1))
    c[p[:, 2] > 100.0] = (1.0, 0.95, 0.3, 0.45)
    pairs = np.arange(p.shape[0], dtype=np.uint32).reshape(-1, 2)
    return p, c, pairs


def arrow_lines(
    base: npt.NDArray[np.float64], wind: npt.NDArray[np.float64]
) -> tuple[F32, F32, npt.NDArray[np.uint32]]:
    """An arrow (shaft and two barbs) from each ``base (k, 3)`` along ``wind (k, 3)``'s horizontal part."""
    k = base.shape[0]
    uv = wind[:, :2] * ARROW_M_PER_MS
    tip = base.copy()
    tip[:, :2] += uv
    length = np.maximum(np.hypot(uv[:, 0], uv[:, 1]), 1e-9)
    d = uv / length[:, None]
    n = np.column_stack([-d[:, 1], d[:, 0]])
    barb = np.minimum(0.3 * length, 250.0)[:, None]
    left, right = tip.copy(), tip.copy()
    left[:, :2] += -d * barb + n * 0.5 * barb
    right[:, :2] += -d * barb - n * 0.5 * barb
    pts = np.stack([base, tip, left, right], axis=1).reshape(-1, 3).astype(np.float32)
    i = np.arange(k, dtype=np.uint32)[:, None] * 4
    pairs = (
        np.concatenate([i + [0, 1], i + [1, 2], i + [1, 3]], axis=1)
        .reshape(-1, 2)
        .astype(np.uint32)
    )
    cols = np.tile(np.array([[0.1, 0.25, 1.0, 1.0]], np.float32), (pts.shape[0], 1))
    return pts, cols, pairs


class Trails:
    """The last :data:`TRAIL_POINTS` positions of every cloud, broken where a cloud re-entered."""

    def __init__(self, clouds: int) -> None:
        self.points = np.zeros((TRAIL_POINTS, clouds, 3), dtype=np.float32)
        self.valid = np.zeros((TRAIL_POINTS, clouds), dtype=np.bool_)
        self.head = 0
        self.filled = 0
        self.version = 0

    def add(self, position: npt.NDArray[np.float64], restarted: npt.NDArray[np.bool_]) -> None:
        self.head = (self.head + 1) % TRAIL_POINTS
        self.points[self.head] = position
        self.valid[self.head] = True
        if restarted.any():
            self.valid[:, restarted] = False
            self.valid[self.head, restarted] = True
        self.filled = min(self.filled + 1, TRAIL_POINTS)
        self.version += 1

    def lines(self) -> tuple[F32, F32, npt.NDArray[np.uint32]]:
        # oldest first along axis 0
        order = (self.head + 1 + np.arange(TRAIL_POINTS)) % TRAIL_POINTS
        pts = self.points[order]
        ok = self.valid[order]
        m = pts.shape[1]
        seg_ok = ok[:-1] & ok[1:]
        a = (np.arange(TRAIL_POINTS - 1)[:, None] * m + np.arange(m)[None, :])[seg_ok]
        pairs = np.column_stack([a, a + m]).astype(np.uint32)
        age = np.repeat(np.linspace(0.05, 0.9, TRAIL_POINTS, dtype=np.float32), m)
        cols = np.empty((TRAIL_POINTS * m, 4), np.float32)
        cols[:, 0], cols[:, 1], cols[:, 2], cols[:, 3] = 0.95, 0.35, 0.25, age
        return pts.reshape(-1, 3), cols, pairs


# --- the tool ------------------------------------------------------------------------------------


class WindsTool(Tool):
    """Clouds of one cloud file drifting through a wind field."""

    title = "Wind Vector Simulator"
    stats_key = "f1"

    def __init__(self, design: CloudDesign, scenario: Scenario, world: World | None = None) -> None:
        """``world``: the exercise's world; its ground is drawn when it is not flat."""
        self.design = design
        self.world = world
        self.terrain_ground: HeightField | None = (
            world.ground if world is not None and not world.flat_ground else None
        )
        self.params = scenario.params
        self.layout = scenario.layout
        # two states of our own, swapped each step (step(..., out=)): a frame allocates no state
        self.state: CloudState = copy_state(scenario.state)
        self._spare = copy_state(scenario.state)
        self.eye = MouseEye(START.eye)
        self.view = START.name
        self.aerial = False
        self._saved_eye: EyeState | None = None
        self.show_boundaries = True
        self.show_trails = True
        self.show_arrows = True
        self.trails = Trails(self.state.count)
        self.trails.add(self.state.position, np.ones(self.state.count, bool))
        self._next_trail = TRAIL_EVERY
        self._trail_drawn = -1
        self._arrow_time = -1e9
        self._restarted = np.zeros(self.state.count, bool)
        self.cloud_puffs = scenario.puffs  # every puff: its cloud, offset, size, shade, normal
        self.sizes = self.cloud_puffs.sizes
        self.puff_count = self.cloud_puffs.total_puffs
        self.instances = PuffInstances.of(self.cloud_puffs)  # laid out once, written per frame

    # ----- set-up ---------------------------------------------------------------------------
    def setup(self, app: ViewerApp) -> None:
        from dynfx.viewer.atmosphere import StratusNode, apply_atmosphere
        from dynfx.viewer.puffs import PuffField

        self.app = app
        lens = app.base.camLens
        lens.setNearFar(2.0, 80_000.0)
        lens.setFov(80.0)
        self.stratus = StratusNode(app.render, self.design.atmosphere, ground=False)
        if self.terrain_ground is not None:
            self._terrain(app, self.terrain_ground)
        else:
            self._ground(app)
            self._cell_tiles(app)
        self.field_is_cells = isinstance(self.params.field, CellField)
        self.boundaries = Lines(app.render, "cell-boundaries", thickness=2.0)
        if isinstance(self.params.field, CellField):
            self.boundaries.set(*boundary_lines(self.params.field, self.params.world.ceiling))
        else:
            self.boundaries.set(
                *boundary_lines(
                    CellField(
                        speed=(0.0,), heading=(0.0,), columns=1, rows=1, world=self.params.world
                    ),
                    self.params.world.ceiling,
                )
            )
        self.arrows = Lines(app.render, "wind-arrows", thickness=3.0)
        self.trail_lines = Lines(app.render, "cloud-trails", thickness=1.5)
        self.labels = self._cell_labels(app)
        self.puffs = PuffField(
            app.render, self.puff_count, form=self.design.form, camera=app.camera
        )
        self.puffs.set_material(self.design.material, self.design.light)
        from dynfx.clouds.puff import sun_direction
        from dynfx.viewer.sky import SkyNode

        self.sky = SkyNode(
            app.base,
            sun_direction(self.design.light.quadrant),
            self.design.atmosphere,
            behind=self.terrain_ground is None,  # the flat world's cards write no depth
        )
        self._apply_atmosphere = apply_atmosphere
        self.eye.apply(app.camera)

    def _ground(self, app: ViewerApp) -> None:
        from panda3d.core import CardMaker

        cm = CardMaker("ground")
        cm.setFrame(-100_000.0, 100_000.0, -100_000.0, 100_000.0)
        g = app.render.attachNewNode(cm.generate())
        g.setP(-90)
        g.setColor(*self.design.atmosphere.ground_color, 1.0)
        flat_background(g, 0)

    def _terrain(self, app: ViewerApp, ground: HeightField) -> None:
        from dynfx.viewer.terrain_node import TerrainNode, add_sun

        self.terrain = TerrainNode(app.render, ground, grid_step=0.0)
        add_sun(app.render, self.terrain.root)

    def ground_height(self, x: float, y: float) -> float:
        """The ground's height at (x, y): 0 on the flat world."""
        g = self.terrain_ground
        if g is None:
            return 0.0
        return float(g.height(np.array([x], np.float64), np.array([y], np.float64))[0])

    def _cell_tiles(self, app: ViewerApp) -> None:
        from panda3d.core import CardMaker

        f = self.params.field
        w = self.params.world
        self.tiles = app.render.attachNewNode("cell-tiles")
        if isinstance(f, CellField):
            rects = [f.cell_bounds(c) for c in range(f.columns * f.rows)]
        else:
            rects = [(w.x_min, w.x_max, w.y_min, w.y_max)]
        for n, (x0, x1, y0, y1) in enumerate(rects):
            cm = CardMaker(f"cell-{n}")
            cm.setFrame(x0, x1, y0, y1)
            tile = self.tiles.attachNewNode(cm.generate())
            tile.setP(-90)  # CardMaker's frame is in X-Z; pitched down it maps (x, z) to (x, y)
            shade = 0.46 if (n + n // 5) % 2 == 0 else 0.38
            tile.setColor(shade, shade + 0.12, shade * 0.7, 1.0)
            flat_background(tile, 1)

    def _cell_labels(self, app: ViewerApp) -> Any:
        from panda3d.core import TextNode

        root = app.render.attachNewNode("cell-labels")
        f = self.params.field
        if not isinstance(f, CellField):
            return root
        for c in range(f.columns * f.rows):
            x0, x1, y0, y1 = f.cell_bounds(c)
            t = TextNode(f"label-{c}")
            t.setText(f"cell {c}\n{f.speed[c]:g} m/s  {f.heading[c]:g}\u00b0")
            t.setAlign(TextNode.ACenter)
            t.setTextColor(1, 1, 1, 1)
            t.setShadow(0.05, 0.05)
            t.setShadowColor(0, 0, 0, 1)
            np_ = root.attachNewNode(t)
            np_.setPos((x0 + x1) / 2, y0 + 600.0, 60.0)
            np_.setScale(230.0)
            np_.setBillboardPointEye()
            np_.setLightOff(1)
            np_.setShaderOff(1)
            np_.setBin("fixed", 50)
            np_.setDepthTest(False)
        return root

    # ----- input ----------------------------------------------------------------------------
    def on_key(self, key: str) -> None:
        if key in VIEWS:
            v = VIEWS[key]
            self.aerial = False
            self._saved_eye = None
            self.eye.state = v.eye
            self.view = v.name
            self.app.message(f"view: {v.name}")
        elif key == "b":
            if not self.aerial:
                self._saved_eye = self.eye.state
                self.eye.state = AERIAL.eye
                self.aerial = True
                self.view = AERIAL.name
                self.app.message("aerial view: the eye's limits are lifted (b returns)")
            else:
                self.eye.state = clamp_eye(self._saved_eye or START.eye)
                self.aerial = False
                self.view = START.name
                self.app.message("back in the world")
        elif key == "f":
            self.show_boundaries = not self.show_boundaries
        elif key == "t":
            self.show_trails = not self.show_trails
        elif key == "v":
            self.show_arrows = not self.show_arrows
        else:
            self.eye.on_key(key)

    # ----- simulation -----------------------------------------------------------------------
    def simulate(self, t: float, dt: float) -> None:
        self.state, self._spare = step(self.params, self.state, dt, out=self._spare), self.state
        self._restarted |= self.state.respawned
        if self.state.time >= self._next_trail:
            self.trails.add(self.state.position, self._restarted)
            self._restarted[:] = False
            self._next_trail += TRAIL_EVERY
        self.eye.step(dt, self.app.mouse_xy())
        if not self.aerial:
            floor = None
            if self.terrain_ground is not None:
                x, y, _ = self.eye.state.pos
                floor = self.ground_height(x, y) + EYE_LIMITS[2][0]
            self.eye.state = clamp_eye(self.eye.state, floor)

    # ----- copy to the scene ----------------------------------------------------------------
    def sync(self) -> None:
        app = self.app
        self.eye.apply(app.camera)
        if self.aerial:
            # from 17 km up the design's haze would grey the whole world out: the aerial view is clear
            app.render.setFogOff(1)
            app.render.setShaderInput("fog_on", 0)
        else:
            fog = getattr(app.base, "_dynfx_fog", None)
            if fog is not None:
                app.render.setFog(fog)
            self._apply_atmosphere(app, self.design.atmosphere, self.eye.state.pos[2])
        self.puffs.update_clouds(self.state.position, self.instances)
        for np_, on in (
            (self.boundaries.nodepath, self.show_boundaries),
            (self.labels, self.show_boundaries),
        ):
            if on:
                np_.show()
            else:
                np_.hide()
        if self.show_trails:
            self.trail_lines.nodepath.show()
            if self.trails.version != self._trail_drawn:
                self.trail_lines.set(*self.trails.lines())
                self._trail_drawn = self.trails.version
        else:
            self.trail_lines.nodepath.hide()
        if self.show_arrows:
            self.arrows.nodepath.show()
            if self.state.time - self._arrow_time >= 5.0:  # gridded winds change with time
                self.arrows.set(*self._arrows())
                self._arrow_time = self.state.time
        else:
            self.arrows.nodepath.hide()

    def _arrows(self) -> tuple[F32, F32, npt.NDArray[np.uint32]]:
        f, w = self.params.field, self.params.world
        if isinstance(f, CellField):
            bases = []
            for c in range(f.columns * f.rows):
                x0, x1, y0, y1 = f.cell_bounds(c)
                for fy in (0.42, 0.72):
                    bases.append(((x0 + x1) / 2, y0 + fy * (y1 - y0), ARROW_HEIGHT))
            base = np.array(bases, dtype=np.float64)
        else:
            gx = np.linspace(w.x_min, w.x_max, 7)[1:-1]
            gy = np.linspace(w.y_min, w.y_max, 7)[1:-1]
            xx, yy = np.meshgrid(gx, gy)
            base = np.column_stack([xx.ravel(), yy.ravel(), np.full(xx.size, ARROW_HEIGHT)])
        if self.terrain_ground is not None:  # on the ground, wherever it is
            g = self.terrain_ground
            base[:, 2] += g.height(base[:, 0], base[:, 1])
        probe = base.copy()
        probe[:, 2] = 2000.0  # the wind at cloud height, drawn on the ground
        wind = f.wind_at(probe, self.state.time)
        return arrow_lines(base - self._arrow_centering(wind), wind)

    @staticmethod
    def _arrow_centering(wind: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        off = np.zeros_like(wind)
        off[:, :2] = 0.5 * wind[:, :2] * ARROW_M_PER_MS  # centre each arrow on its point
        return off

    # ----- text -----------------------------------------------------------------------------
    def hud_lines(self) -> list[str]:
        s = self.state
        lay = self.layout
        f = self.params.field
        wind = (
            "ten cells (thesis Figure 11)"
            if isinstance(f, CellField)
            else str(getattr(f, "description", "gridded"))
        )
        cloud = (
            "default 5-puff cloud (file has > 50 puffs)"
            if lay.default_used
            else f"{self.design.distribution.value.replace('_', ' ')} depth {self.design.depth}"
        )
        return [
            "Wind Vector Simulator",
            f"wind: {wind}",
            f"clouds: {s.count} x {lay.puffs_per_cloud} puffs ({cloud}), lag {self.params.lag:g} s",
            f"time {s.time:7.1f} s   re-entered {s.respawns}",
            f"view: {self.view}" + ("  (limits lifted)" if self.aerial else ""),
            self.eye.line(),
            "boundaries "
            + ("on" if self.show_boundaries else "off")
            + "  trails "
            + ("on" if self.show_trails else "off")
            + "  arrows "
            + ("on" if self.show_arrows else "off"),
            "f1 stats  f2-f5 boundaries  b aerial  f cells  t trails  v arrows  esc quit",
        ]

    def counts(self) -> dict[str, int]:
        return {
            "clouds": self.state.count,
            "puffs": self.puff_count,
            "puff triangles": self.puffs.triangle_count if hasattr(self, "puffs") else 0,
            "line segments": (self.trail_lines.segments if hasattr(self, "trail_lines") else 0)
            + (self.arrows.segments if hasattr(self, "arrows") else 0)
            + (self.boundaries.segments if hasattr(self, "boundaries") else 0),
        }
