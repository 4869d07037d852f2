"""The 2D grid view of the terrain manager and of every player (thesis V.B, appendix C).

An orthographic view of the world's box (the thesis's 10 km x 10 km by default), lines every
kilometre (every 5 or 10 km on a larger box), over a map of the ground when it is not flat
(:func:`dynfx.viewer.hillshade.relief_image`: hillshade, elevation tints, the sea and contours,
the interval in the status panel), with icons: destructible entities from the host matrix (craters brown discs sized by their
diameter, buildings grey squares, damaged ones orange, destroyed ones dark; deleted ones are not
drawn), other hosts' entities from their Entity State PDUs, dead-reckoned between PDUs (launchers
blue triangles, missiles red diamonds, anything else white). A status panel shows the host, PDUs
in and out by type, drops, the last reconciliation and the bandwidth.

Keys (appendix C): ``escape`` exits; on the terrain manager ``a`` sends a test Create/Modify and
``d`` a test Deletion; on a player ``end`` starts periodic firing and ``delete`` resets the
launcher; ``f1`` toggles the frame statistics.

The view only reads engine state; the network phase runs the engine's pump without blocking.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

from dynfx.dis import Appearance, ObjectType
from dynfx.dis.enums import EntityKind
from dynfx.terrain.frame import WORLD_SIZE
from dynfx.terrain.manager import TerrainManager
from dynfx.terrain.player import Player
from dynfx.terrain.world import World
from dynfx.viewer.shell import Tool, ViewerApp
from dynfx.viewer.terrain_node import view_ground

RGBA = tuple[float, float, float, float]
Shape = tuple[str, float, float, float, RGBA]  # kind, x, y, radius (m), colour
Box = tuple[float, float, float, float]  # x0, y0, x1, y1 (local metres)
THESIS_BOX: Box = (0.0, 0.0, WORLD_SIZE, WORLD_SIZE)

GROUND: RGBA = (0.16, 0.24, 0.14, 1.0)
LINE: RGBA = (0.45, 0.55, 0.42, 1.0)
CRATER: RGBA = (0.55, 0.36, 0.18, 1.0)
BUILDING: RGBA = (0.70, 0.70, 0.72, 1.0)
DAMAGED: RGBA = (0.95, 0.55, 0.15, 1.0)
DESTROYED: RGBA = (0.15, 0.12, 0.12, 1.0)
LAUNCHER: RGBA = (0.30, 0.55, 1.00, 1.0)
OWN: RGBA = (0.30, 1.00, 0.90, 1.0)
MISSILE: RGBA = (1.00, 0.20, 0.20, 1.0)
OTHER: RGBA = (1.0, 1.0, 1.0, 1.0)
MIN_ICON_M = 70.0  # icons stay visible at this scale (a 6 m crater is 0.05 % of the world)
MARGIN = 400.0


def map_scale(box: Box) -> float:
    """The box's larger side in units of the thesis's 10 km (icons and margins scale with it)."""
    return max(box[2] - box[0], box[3] - box[1]) / WORLD_SIZE


def grid_step(box: Box) -> float:
    """Metres between grid lines: 1 km, or 5 or 10 km on a large box (at most about 20 lines)."""
    side = max(box[2] - box[0], box[3] - box[1])
    return next((s for s in (1000.0, 5000.0, 10_000.0, 50_000.0) if side / s <= 20), 100_000.0)


def _multiples(a: float, b: float, step: float) -> list[float]:
    """The multiples of ``step`` in ``[a, b]``."""
    return [k * step for k in range(math.ceil(a / step - 1e-9), math.floor(b / step + 1e-9) + 1)]


def view_window(size: tuple[int, int], box: Box = THESIS_BOX) -> tuple[float, float, float, float]:
    """(centre x, centre y, film width, film height) in metres of the orthographic view: the
    world's box on the left, room for the HUD above it and for the status panel on its right."""
    w, h = size
    x0, y0, _, y1 = box
    margin = MARGIN * map_scale(box)
    side = max(box[2] - box[0], y1 - y0)
    film_h = side + 3.5 * margin
    film_w = film_h * w / h
    return x0 - 1.6 * margin + film_w / 2.0, (y0 + y1) / 2.0 + 0.9 * margin, film_w, film_h


def world_to_pixel(
    x: float, y: float, size: tuple[int, int], box: Box = THESIS_BOX
) -> tuple[float, float]:
    """Where the terrain point (x, y) lands in a screenshot of ``size`` (column, row)."""
    cx, cy, fw, fh = view_window(size, box)
    return (x - (cx - fw / 2.0)) / fw * size[0], ((cy + fh / 2.0) - y) / fh * size[1]


def destructible_shapes(records: Sequence[Any], min_icon: float = MIN_ICON_M) -> list[Shape]:
    out: list[Shape] = []
    for r in records:
        size = max(abs(r.length[1] - r.length[0]), abs(r.width[1] - r.width[0])) / 2.0
        radius = max(size * 6.0, min_icon)
        crater = r.object_type == ObjectType.CRATER
        if r.appearance >= Appearance.DESTROYED:
            colour = DESTROYED
        elif r.appearance >= Appearance.DAMAGED:
            colour = DAMAGED
        else:
            colour = CRATER if crater else BUILDING
        out.append(
            (
                "disc" if crater else "square",
                r.location[0],
                r.location[1],
                radius,
                colour,
            )
        )
    return out


def entity_shapes(
    entities: Sequence[tuple[Any, tuple[float, float, float], int]],
    own: Sequence[Shape],
    min_icon: float = MIN_ICON_M,
) -> list[Shape]:
    out: list[Shape] = list(own)
    for _eid, p, kind in entities:
        if kind == EntityKind.MUNITION:
            out.append(("diamond", p[0], p[1], min_icon * 0.9, MISSILE))
        elif kind == EntityKind.PLATFORM:
            out.append(("triangle", p[0], p[1], min_icon * 1.3, LAUNCHER))
        else:
            out.append(("square", p[0], p[1], min_icon * 0.6, OTHER))
    return out


def _outline(kind: str, r: float) -> list[tuple[float, float]]:
    if kind == "disc":
        return [
            (r * math.cos(2 * math.pi * i / 16), r * math.sin(2 * math.pi * i / 16))
            for i in range(16)
        ]
    if kind == "triangle":
        return [(0.0, r), (-0.87 * r, -0.5 * r), (0.87 * r, -0.5 * r)]
    if kind == "diamond":
        return [(0.0, r), (-0.6 * r, 0.0), (0.0, -r), (0.6 * r, 0.0)]
    return [(-r, -r), (r, -r), (r, r), (-r, r)]


def build_geom(name: str, shapes: Sequence[Shape], z: float) -> Any:
    """One GeomNode of filled polygons (fans) for ``shapes``."""
    from panda3d.core import (
        Geom,
        GeomNode,
        GeomTriangles,
        GeomVertexData,
        GeomVertexFormat,
        GeomVertexWriter,
    )

    vdata = GeomVertexData(name, GeomVertexFormat.getV3c4(), Geom.UHStatic)
    vw, cw = GeomVertexWriter(vdata, "vertex"), GeomVertexWriter(vdata, "color")
    tris = GeomTriangles(Geom.UHStatic)
    n = 0
    for kind, x, y, r, colour in shapes:
        pts = _outline(kind, r)
        vw.addData3(x, y, z)
        cw.addData4(*colour)
        for dx, dy in pts:
            vw.addData3(x + dx, y + dy, z)
            cw.addData4(*colour)
        for i in range(len(pts)):
            tris.addVertices(n, n + 1 + i, n + 1 + (i + 1) % len(pts))
        n += len(pts) + 1
    geom = Geom(vdata)
    if n:
        geom.addPrimitive(tris)
    node = GeomNode(name)
    node.addGeom(geom)
    return node


class GridTool(Tool):
    stats_key = "f1"

    def __init__(
        self,
        engine: TerrainManager | Player,
        pump: Any,
        *,
        title: str,
        duration: float | None = None,
        stop: Callable[[], bool] = lambda: False,
        clock: Callable[[], float] = time.monotonic,
        world: World | None = None,
    ) -> None:
        """``world``: the exercise's world (its box is the map; its ground is drawn when the
        engine keeps none). None: the thesis's flat 10 km world."""
        self.engine = engine
        self.ground = view_ground(engine.ground, world)
        self.box: Box = self.ground.box
        self.icon = MIN_ICON_M * map_scale(self.box)
        self.contour_interval: float | None = None
        self.pump = pump
        self.title = f"{title} {engine.site}:{engine.host}"
        self.duration = duration
        self.stop = stop
        self.clock = clock
        self.app: ViewerApp | None = None
        self._start = clock()
        self._signature: Any = None
        self._static: Any = None
        self._dynamic: Any = None
        self._panel: Any = None
        self._visible = 0
        self._entities = 0

    # -- scene -----------------------------------------------------------------------------------------
    def setup(self, app: ViewerApp) -> None:
        from panda3d.core import LineSegs, OrthographicLens, TextNode

        self.app = app
        base = app.base
        base.setBackgroundColor(0.05, 0.07, 0.06, 1.0)
        w, h = app.options.size
        aspect = w / h
        cx, cy, film_w, film_h = view_window((w, h), self.box)
        x0, y0, x1, y1 = self.box
        sc = map_scale(self.box)
        top = float(self.ground.field.z.max())
        lens = OrthographicLens()
        lens.setFilmSize(film_w, film_h)
        lens.setNearFar(1.0, 10_000.0 + top)
        base.cam.node().setLens(lens)
        app.camera.setPos(cx, cy, 5000.0 + top)  # the map is drawn at z = 0 whatever the ground
        app.camera.setHpr(0, -90, 0)
        self._map(app)
        ls = LineSegs("grid")
        ls.setColor(*LINE)
        ls.setThickness(1.0)
        step = grid_step(self.box)
        xs = _multiples(x0, x1, step)
        ys = _multiples(y0, y1, step)
        for v in xs:
            ls.moveTo(v, y0, 1.0)
            ls.drawTo(v, y1, 1.0)
        for v in ys:
            ls.moveTo(x0, v, 1.0)
            ls.drawTo(x1, v, 1.0)
        app.render.attachNewNode(ls.create())
        every = 2 if len(xs) > 6 else 1
        for axis, values in (("x", xs), ("y", ys)):
            for v in values:
                if round(v / step) % every or (axis == "y" and v == y0):
                    continue
                t = TextNode(f"label-{axis}{v:.0f}")
                t.setText(f"{v / 1000.0:g} km")
                t.setTextColor(*LINE)
                t.setAlign(TextNode.ACenter)
                np_ = app.render.attachNewNode(t)
                np_.setScale(180.0 * sc)
                np_.setHpr(0, -90, 0)
                if axis == "x":
                    np_.setPos(v, y0 - 260.0 * sc, 2.0)
                else:
                    np_.setPos(x0 - 330.0 * sc, v - 60.0 * sc, 2.0)
        panel = TextNode("status")
        panel.setAlign(TextNode.ALeft)
        panel.setTextColor(0.9, 1.0, 0.9, 1.0)
        panel.setCardColor(0, 0, 0, 0.5)
        panel.setCardAsMargin(0.4, 0.4, 0.3, 0.3)
        self._panel = panel
        px = (x1 + MARGIN * sc - cx) / (film_w / 2.0) * aspect
        pn = base.aspect2d.attachNewNode(panel)
        pn.setScale(0.042)
        pn.setPos(px, 0, 0.62)

    def _map(self, app: ViewerApp) -> None:
        """The ground under the icons: a relief map, or the flat world's one colour."""
        from panda3d.core import CardMaker, SamplerState, Texture

        from dynfx.viewer.hillshade import relief_image

        x0, y0, x1, y1 = self.box
        cm = CardMaker("ground")
        cm.setFrame(x0, x1, y0, y1)
        card = app.render.attachNewNode(cm.generate())
        card.setP(-90)  # the card's frame is in X-Z; pitched down it lies in X-Y at z = 0
        card.setLightOff()
        if self.ground.flat:
            card.setColor(*GROUND)
            return
        img, self.contour_interval = relief_image(self.ground.field)
        tex = Texture("relief")
        tex.setup2dTexture(img.shape[1], img.shape[0], Texture.T_unsigned_byte, Texture.F_rgb8)
        tex.setRamImageAs(img.tobytes(), "RGB")  # rows south to north: the texture's bottom up
        tex.setMinfilter(SamplerState.FT_linear_mipmap_linear)
        tex.setMagfilter(SamplerState.FT_linear)
        tex.setWrapU(SamplerState.WM_clamp)
        tex.setWrapV(SamplerState.WM_clamp)
        card.setTexture(tex)
        self.relief_texture = tex

    def _own_shapes(self) -> list[Shape]:
        e = self.engine
        if not isinstance(e, Player):
            return []
        out: list[Shape] = [("triangle", e.launcher[0], e.launcher[1], self.icon * 1.5, OWN)]
        if e.flight is not None:
            p = e.flight.position(self.clock())
            out.append(("diamond", p[0], p[1], self.icon, MISSILE))
        return out

    def sync(self) -> None:
        if self.app is None:
            return
        m = self.engine.matrix
        sig = (len(m), tuple(hl.head for hl in m.hosts.values()))
        if sig != self._signature:
            self._signature = sig
            visible = list(m.visible())
            self._visible = len(visible)
            if self._static is not None:
                self._static.removeNode()
            self._static = self.app.render.attachNewNode(
                build_geom("destructibles", destructible_shapes(visible, self.icon), 3.0)
            )
        ents = self.engine.entities.positions(self.clock(), self.engine.frame)
        self._entities = len(ents)
        if self._dynamic is not None:
            self._dynamic.removeNode()
        self._dynamic = self.app.render.attachNewNode(
            build_geom("entities", entity_shapes(ents, self._own_shapes(), self.icon), 5.0)
        )
        if self._panel is not None:
            self._panel.setText("\n".join(self.status_lines()))

    # -- phases -----------------------------------------------------------------------------------------
    def network(self, now: float) -> None:
        self.pump.poll(0.0)
        if self.app is not None and (
            self.stop()
            or (self.duration is not None and self.clock() - self._start >= self.duration)
        ):
            self.app.quit()

    def on_key(self, key: str) -> None:
        e, app = self.engine, self.app
        msg = None
        if isinstance(e, TerrainManager):
            if key == "a":
                r = e.create_random_object()
                msg = f"test Create/Modify: object {r.object_id} seq {r.seq}" if r else "table full"
            elif key == "d":
                r = e.delete_newest_object()
                msg = (
                    f"test Deletion: object {r.object_id} seq {r.seq}" if r else "nothing to delete"
                )
        else:
            if key == "end":
                e.start_firing(self.clock())
                msg = "periodic firing started"
            elif key == "delete":
                e.reset_launcher()
                msg = "launcher reset"
        if msg and app is not None:
            app.message(msg)

    def hud_lines(self) -> list[str]:
        if isinstance(self.engine, TerrainManager):
            keys = "a: test Create/Modify   d: test Deletion   f1: statistics   esc: exit"
        else:
            keys = "end: start firing   delete: reset launcher   f1: statistics   esc: exit"
        return [self.title, keys]

    def status_lines(self) -> list[str]:
        e = self.engine
        s = e.stats
        now = self.clock()
        role = "terrain manager" if isinstance(e, TerrainManager) else "player"
        lines = [f"host {e.site}:{e.host} ({role})", f"exercise {e.exercise_id}", ""]
        lines.append("PDUs in")
        lines += [f"  {k:<15}{v:>7}" for k, v in sorted(s.pdus_in.items())] or ["  -"]
        lines.append("PDUs out")
        lines += [f"  {k:<15}{v:>7}" for k, v in sorted(s.pdus_out.items())] or ["  -"]
        if s.drops:
            lines.append("dropped")
            lines += [f"  {k:<20}{v:>5}" for k, v in sorted(s.drops.items())]
        lines.append("")
        lines.append(f"destructibles {self._visible} shown / {len(e.matrix)} recorded")
        lines.append(f"entities {self._entities}")
        if isinstance(e, Player):
            last = "never" if e.last_reconciled is None else f"{now - e.last_reconciled:.1f} s ago"
            lines.append(f"last reconciliation {last}")
            lines.append(f"holes {sum(len(h) for h in e.holes().values())}")
            lines.append(f"missiles fired {e.fired}{' (firing)' if e.firing else ''}")
        else:
            lines.append(f"craters made {e.craters}   wrecks {e.wrecks}")
            lines += [f"  detonations {k:<12}{v:>6}" for k, v in s.simulators().items()]
            lines.append(f"replies pending {e.pending_replies}")
        lines.append(f"bandwidth {s.bandwidth_bps(now) / 1000:.1f} kbit/s")
        if self.contour_interval is not None:
            lines.append(f"contours every {self.contour_interval:g} m")
        lines += ["", "brown disc: crater   grey: building", "orange: damaged   dark: destroyed",
                  "blue: launcher (own: cyan)   red: missile"]  # fmt: skip
        return lines

    def counts(self) -> dict[str, int]:
        return {"destructibles": self._visible, "entities": self._entities}
