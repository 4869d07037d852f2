"""The battlefield view of `dynfx exercise`: every effect, networked, in one 3D scene.

It draws what one passive exercise host holds — nothing of the simulation lives on scene nodes:

- the terrain database's ground with a 1 km grid;
- clouds of the cloud file drifting in the wind field (the winds package's population and step) and
  the stratus layer, with fog from the layered atmosphere for the eye's altitude;
- missiles: other hosts' entities from their Entity State PDUs, dead-reckoned between updates;
- craters: the terrain manager's destructible entities from the host matrix (deleted ones hidden);
- targets: their models intact until a Detonation PDU says they were hit, then their fragments in
  the physical motion model (the same fragments every host computes).

A director moves the eye: an overview of the battlefield, a close look at each new crater and each
explosion, and once a climb into the stratus layer; screenshots of those moments go to the report.
The exercise is a real network, so this view runs on the wall clock, not the shell's fixed clock.

Keys (NPSNET's stratus controls and the usual shell keys): ``c`` stratus layer on/off, ``page_up`` /
``page_down`` move the layer 50 m (both boundaries), ``+`` / ``-`` thickness 100 m (split between
top and bottom; battlefield limits), ``1`` overview, ``2`` director, ``3`` free eye (mouse), ``f1``
statistics, ``escape`` ends the exercise early.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from dynfx.clouds.atmosphere import (
    BATTLEFIELD_LIMITS,
    Atmosphere,
    LayerHidden,
    change_thickness,
    constrain,
    move_layer,
)
from dynfx.clouds.cloudfile import CloudDesign
from dynfx.exercise.host import ExerciseHost
from dynfx.terrain.frame import WORLD_SIZE
from dynfx.viewer.eye import EyeState, MouseEye
from dynfx.viewer.scene import flat_background
from dynfx.viewer.shell import Tool, ViewerApp
from dynfx.winds.population import CloudState, puff_positions, step
from dynfx.winds.scenario import Scenario

CRATER_TYPE = 1
SHOT_DELAY_S = 0.8  # an event is photographed this long after the eye arrives
GRACE_S = 6.0  # the longest the view stays up after the exercise to photograph queued events


class Runtime(Protocol):
    """What the view needs of the running exercise (the orchestrator provides it)."""

    host: ExerciseHost

    def elapsed(self) -> float: ...

    def tick(self) -> bool:
        """Orchestrator duties (capture, late joiner, end); False when the exercise is over."""
        ...


@dataclass(frozen=True)
class Shot:
    """The eye's placement: position, and the point it looks at."""

    pos: tuple[float, float, float]
    look: tuple[float, float, float]


def overview(centre: tuple[float, float]) -> Shot:
    cx, cy = centre
    return Shot((cx - 1800.0, cy - 3200.0, 260.0), (cx + 300.0, cy + 1500.0, 1150.0))


def close_look(
    p: tuple[float, float, float], distance: float, height: float, bearing: float
) -> Shot:
    b = math.radians(bearing)
    return Shot(
        (p[0] - distance * math.sin(b), p[1] - distance * math.cos(b), p[2] + height),
        (p[0], p[1], p[2] + 0.3 * height),
    )


class BattlefieldTool(Tool):
    """The 3D battlefield; ``runtime`` moves the network, this only reads and draws."""

    title = "dynfx exercise — battlefield"
    stats_key = "f1"

    def __init__(
        self,
        runtime: Runtime,
        design: CloudDesign,
        scenario: Scenario,
        shots_dir: Path,
        stratus_climb_at: float | None,
        progress: Callable[[str], None] | None = None,
    ) -> None:
        self.runtime = runtime
        self.host = runtime.host
        self.design = design
        self.atmosphere: Atmosphere = design.atmosphere
        self.params = scenario.params
        self.layout = scenario.layout
        self.clouds: CloudState = scenario.state
        self.sizes = np.tile(self.layout.sizes, self.clouds.count)
        self._centers = np.empty((self.layout.total_puffs, 3), np.float32)
        self.shots_dir = shots_dir
        self.screenshots: dict[str, str] = {}
        self.mode = "director"
        targets = self.host.plan.targets
        self.centre = (
            (
                sum(t.position[0] for t in targets) / len(targets),
                sum(t.position[1] for t in targets) / len(targets),
            )
            if targets
            else (WORLD_SIZE / 2, WORLD_SIZE / 2)
        )
        self.home = overview(self.centre)
        self.eye = MouseEye(EyeState(pos=self.home.pos, heading=0.0, pitch=-10.0))
        self._queue: list[tuple[str, Shot, float]] = []  # (caption, shot, seconds)
        self._current: tuple[str, Shot, float, float] | None = None  # caption, shot, until, shot at
        self._craters_seen: set[tuple[Any, int]] = set()
        self._crater_nodes: dict[tuple[Any, int], Any] = {}
        self._missiles: dict[Any, Any] = {}
        self._fragments: dict[Any, Any] = {}
        self._last_wall = 0.0
        self._stratus_climb_at = stratus_climb_at
        self._climb: float | None = None
        self.progress = progress
        self.frame_walls: list[float] = []
        self.frame_report: dict[str, Any] = {}
        self._next_progress = 5.0
        self._grace_until: float | None = None
        self._shot_frames: set[int] = set()  # frames that saved a screenshot (slow: PNG encoding)

    # ----- set-up ---------------------------------------------------------------------------
    def setup(self, app: ViewerApp) -> None:
        from panda3d.core import AmbientLight, DirectionalLight

        from dynfx.viewer.atmosphere import StratusNode, apply_atmosphere
        from dynfx.viewer.puffs import PuffField

        self.app = app
        app.base.camLens.setNearFar(1.0, 60_000.0)
        app.base.camLens.setFov(60.0)
        sun = DirectionalLight("sun")
        sun.setColor((0.9, 0.88, 0.8, 1))
        sun_np = app.render.attachNewNode(sun)
        sun_np.setHpr(35, -55, 0)
        amb = AmbientLight("ambient")
        amb.setColor((0.45, 0.45, 0.5, 1))
        self.lit = app.render.attachNewNode("lit")
        self.lit.setLight(sun_np)
        self.lit.setLight(app.render.attachNewNode(amb))
        # the ground is the stratus node's: its shader fogs per fragment, as the layer closes in
        self.stratus = StratusNode(app.render, self.atmosphere, ground=True)
        self._ground(app)
        self._targets(app)
        self.puffs = PuffField(
            app.render, self.layout.total_puffs, form=self.design.form, camera=app.camera
        )
        self.puffs.set_material(self.design.material, self.design.light)
        self._apply_atmosphere = apply_atmosphere
        self._place_eye(self.home)

    def _ground(self, app: ViewerApp) -> None:
        from panda3d.core import LineSegs

        segs = LineSegs("grid")
        segs.setThickness(1.0)
        segs.setColor(0.25, 0.3, 0.18, 1.0)
        for i in range(0, int(WORLD_SIZE) + 1, 1000):
            segs.moveTo(i, 0, 0.2)
            segs.drawTo(i, WORLD_SIZE, 0.2)
            segs.moveTo(0, i, 0.2)
            segs.drawTo(WORLD_SIZE, i, 0.2)
        flat_background(app.render.attachNewNode(segs.create()), 1)

    def _targets(self, app: ViewerApp) -> None:
        from dynfx.viewer.models import load_node

        self.target_nodes: dict[Any, Any] = {}
        self.target_roots: dict[Any, Any] = {}
        cache: dict[str, Any] = {}
        for t in self.host.plan.targets:
            if t.model not in cache:
                node, _ = load_node(t.model)
                cache[t.model] = node
            root = self.lit.attachNewNode(f"target-{t.entity}")
            root.setPos(*t.position)
            root.setH(t.heading_deg)
            cache[t.model].instanceTo(root)
            self.target_roots[t.entity] = root
            self.target_nodes[t.entity] = root

    def _place_eye(self, shot: Shot) -> None:
        cam = self.app.camera
        cam.setPos(*shot.pos)
        cam.lookAt(*shot.look)
        self.eye.state = EyeState(pos=shot.pos, heading=cam.getH(), pitch=cam.getP())

    # ----- input ----------------------------------------------------------------------------
    def on_key(self, key: str) -> None:
        s = self.atmosphere.stratus
        try:
            if key == "c":
                layer = constrain(replace(s, shown=not s.shown), BATTLEFIELD_LIMITS)
                self._set_layer(layer)
            elif key == "page_up":
                self._set_layer(move_layer(s, 50.0, BATTLEFIELD_LIMITS))
            elif key == "page_down":
                self._set_layer(move_layer(s, -50.0, BATTLEFIELD_LIMITS))
            elif key in ("+", "="):
                self._set_layer(change_thickness(s, 100.0, BATTLEFIELD_LIMITS))
            elif key == "-":
                self._set_layer(change_thickness(s, -100.0, BATTLEFIELD_LIMITS))
        except LayerHidden:
            self.app.message("the stratus layer is off: press c first")
        if key == "1":
            self.mode = "overview"
            self._place_eye(self.home)
        elif key == "2":
            self.mode = "director"
        elif key == "3":
            self.mode = "free"
        elif self.mode == "free":
            self.eye.on_key(key)

    def _set_layer(self, layer: Any) -> None:
        self.atmosphere = replace(self.atmosphere, stratus=layer)
        self.stratus.update(self.atmosphere)

    # ----- the frame ------------------------------------------------------------------------
    def network(self, now: float) -> None:
        if self.runtime.tick():
            return
        # the exercise is over: finish photographing what the director still has queued
        # (a crater made in the last seconds), for at most GRACE_S more seconds
        if self._grace_until is None:
            self._grace_until = self.runtime.elapsed() + GRACE_S
        pending = [c for c, _, _ in self._queue if c not in self.screenshots]
        if self._current is not None and self._current[0] not in self.screenshots:
            pending.append(self._current[0])
        if not pending or self.runtime.elapsed() >= self._grace_until:
            self.app.quit()

    def simulate(self, t: float, dt: float) -> None:
        wall = self.runtime.elapsed()
        dt_wall = max(0.0, wall - self._last_wall)
        self._last_wall = wall
        self.frame_walls.append(wall)
        if self.progress is not None and wall >= self._next_progress:
            self._next_progress += 5.0
            self.progress(
                f"{wall:6.1f} s  {self.app.stats.fps():5.1f} frames/s  " + self.hud_lines()[1]
            )
        if dt_wall > 0:
            self.clouds = step(self.params, self.clouds, dt_wall)
        self._direct(wall)
        if self.mode == "free":
            self.eye.step(dt_wall, self.app.mouse_xy())

    def _direct(self, wall: float) -> None:
        """The director: queue a look at each new crater and explosion; photograph the first."""
        host = self.host
        for rec in host.engine.matrix.visible():
            key = (rec.owner, rec.object_id)
            if key not in self._craters_seen and rec.object_type == CRATER_TYPE:
                self._craters_seen.add(key)
                if len(self._craters_seen) <= 3:
                    self._queue.append(("crater", close_look(rec.location, 60.0, 25.0, 30.0), 2.5))
        for tid, ex in host.blasts.explosions.items():
            if tid not in self._fragments:
                p = ex.target.position
                self._queue.insert(0, ("explosion", close_look(p, 38.0, 14.0, 200.0), 3.0))
                self._fragments[tid] = None  # built in sync
        if (
            self._stratus_climb_at is not None
            and wall >= self._stratus_climb_at
            and self._climb is None
        ):
            self._climb = wall
            if not self.atmosphere.stratus.shown:
                self.on_key("c")
            s = self.atmosphere.stratus
            cx, cy = self.centre
            self._queue[0:0] = [
                (
                    "below the stratus layer",
                    Shot((cx, cy - 2500.0, 250.0), (cx, cy + 1500.0, s.bottom)),
                    2.0,
                ),
                (
                    "entering the stratus layer",
                    Shot((cx, cy - 900.0, s.bottom - 120.0), (cx, cy + 2000.0, s.bottom - 100.0)),
                    2.0,
                ),
            ]
        if self.mode != "director":
            return
        if self._current is not None and wall >= self._current[2]:
            if self._current[0] == "entering the stratus layer" and self.atmosphere.stratus.shown:
                self.on_key("c")
            self._current = None
            self._place_eye(self.home)
        if self._current is None and self._queue:
            caption, shot, seconds = self._queue.pop(0)
            self._current = (caption, shot, wall + seconds, wall + min(SHOT_DELAY_S, seconds / 2))
            self._place_eye(shot)
            self.app.message(caption, seconds)
        if self._current is not None and wall >= self._current[3]:
            caption = self._current[0]
            if caption not in self.screenshots:
                self._screenshot(caption)
            self._current = (self._current[0], self._current[1], self._current[2], math.inf)
        if "clouds" not in self.screenshots and wall > 2.0 and self._current is None:
            self._screenshot("clouds")

    def _screenshot(self, caption: str) -> None:
        name = caption.replace(" ", "-") + ".png"
        self.app.screenshot(self.shots_dir / name, wait=False)
        self.screenshots[caption] = f"{self.shots_dir.name}/{name}"
        self._shot_frames.add(self.app.frame)

    def sync(self) -> None:
        app = self.app
        cam_pos = app.camera.getPos(app.render)
        if self.mode == "free":
            self.eye.apply(app.camera)
        self._apply_atmosphere(app, self.atmosphere, float(cam_pos.z))
        puff_positions(self.clouds.position, self.layout.offsets, out=self._centers)
        self.puffs.update(self._centers, self.sizes)
        self._sync_craters()
        self._sync_missiles()
        self._sync_explosions()

    def _sync_craters(self) -> None:
        from panda3d.core import NodePath

        visible = {}
        for rec in self.host.engine.matrix.visible():
            visible[(rec.owner, rec.object_id)] = rec
        for key in list(self._crater_nodes):
            if key not in visible:
                self._crater_nodes.pop(key).removeNode()
        for key, rec in visible.items():
            if key in self._crater_nodes:
                continue
            np_: NodePath = self.lit.attachNewNode(_crater_geom(rec.object_type))
            rx = max(abs(rec.length[1] - rec.length[0]) / 2.0, 1.0)
            ry = max(abs(rec.width[1] - rec.width[0]) / 2.0, 1.0)
            depth = max(abs(rec.height[1] - rec.height[0]), 0.5)
            np_.setPos(rec.location[0], rec.location[1], 0.15)
            np_.setScale(rx, ry, depth)
            self._crater_nodes[key] = np_

    def _sync_missiles(self) -> None:
        from panda3d.core import NodePath

        engine = self.host.engine
        now = self.host.clock()
        seen = set()
        for eid, pos, kind in engine.entities.positions(now, engine.frame):
            if kind != 2:  # munitions only: launchers are drawn by nobody (they are far away)
                continue
            seen.add(eid)
            node = self._missiles.get(eid)
            if node is None:
                node = NodePath(_missile_geom())
                node.reparentTo(self.app.render)
                node.setLightOff(1)
                self._missiles[eid] = node
            node.setPos(*pos)
            node.setScale(6.0)
        for eid in list(self._missiles):
            if eid not in seen:
                self._missiles.pop(eid).removeNode()

    def _sync_explosions(self) -> None:
        from dynfx.viewer.fragments import FragmentNode

        for tid, ex in self.host.blasts.explosions.items():
            node = self._fragments.get(tid)
            if node is None:
                self.target_nodes[tid].getChildren().detach()
                node = FragmentNode(self.target_roots[tid], self.host.blasts.forms[ex.target.model])
                self._fragments[tid] = node
            node.update(ex.state)

    def hud_lines(self) -> list[str]:
        e = self.host.engine
        s = self.atmosphere.stratus
        stats = e.stats
        layer = (
            f"stratus {s.bottom:.0f}-{s.top:.0f} m (thickness {s.thickness:.0f} m)"
            if s.shown
            else "stratus off (c)"
        )
        return [
            f"dynfx exercise   t = {self.runtime.elapsed():5.1f} s   view: {self.mode} (1/2/3)",
            f"objects {sum(1 for _ in e.matrix.visible())}   craters seen {len(self._craters_seen)}"
            f"   missiles {len(self._missiles)}   explosions {len(self.host.blasts.explosions)}",
            f"PDUs in {sum(stats.pdus_in.values())}   out {sum(stats.pdus_out.values())}"
            f"   dropped {sum(stats.drops.values())}",
            f"clouds {self.clouds.count} x {self.layout.total_puffs // max(self.clouds.count, 1)} puffs   {layer}",
        ]

    def counts(self) -> dict[str, int]:
        frag_tris = sum(n.triangles for n in self._fragments.values() if n is not None)
        return {
            "puffs": self.puffs.count,
            "puff triangles": self.puffs.triangle_count,
            "fragments": self.host.blasts.num_fragments,
            "fragment triangles": frag_tris,
            "craters": len(self._crater_nodes),
        }

    def on_exit(self) -> None:
        stats = self.app.stats
        samples = [
            {
                **{k: v for k, v in f.items() if k != "counts"},
                "wall_s": w,
                "screenshot": f["frame"] in self._shot_frames,
            }
            for f, w in zip(stats.frames, self.frame_walls, strict=False)
        ]
        gsg = self.app.base.win.getGsg()
        self.frame_report = {
            "renderer": f"{gsg.getDriverRenderer()} {gsg.getDriverVersion()}" if gsg else None,
            "size": list(self.app.options.size),
            "summary": stats.summary(),
            "samples": samples,
            "counts_last": self.counts(),
        }


def _disc(
    name: str, rgba: tuple[float, float, float, float], rim: tuple[float, ...], segments: int
) -> Any:
    """A shallow bowl of unit radius and unit depth (a crater), dark floor, lighter rim."""
    from panda3d.core import (
        Geom,
        GeomNode,
        GeomTriangles,
        GeomVertexData,
        GeomVertexFormat,
        GeomVertexWriter,
    )

    vdata = GeomVertexData(name, GeomVertexFormat.getV3n3c4(), Geom.UHStatic)
    v = GeomVertexWriter(vdata, "vertex")
    n = GeomVertexWriter(vdata, "normal")
    c = GeomVertexWriter(vdata, "color")
    v.addData3(0, 0, -0.02)
    n.addData3(0, 0, 1)
    c.addData4(*rgba)
    for i in range(segments):
        a = 2 * math.pi * i / segments
        v.addData3(math.cos(a) * 0.6, math.sin(a) * 0.6, 0.0)
        n.addData3(0, 0, 1)
        c.addData4(*rgba)
        v.addData3(math.cos(a) * 1.25, math.sin(a) * 1.25, 0.0)
        n.addData3(0, 0, 1)
        c.addData4(*rim)
    tris = GeomTriangles(Geom.UHStatic)
    for i in range(segments):
        j = (i + 1) % segments
        tris.addVertices(0, 1 + 2 * i, 1 + 2 * j)
        tris.addVertices(1 + 2 * i, 2 + 2 * i, 2 + 2 * j)
        tris.addVertices(1 + 2 * i, 2 + 2 * j, 1 + 2 * j)
    geom = Geom(vdata)
    geom.addPrimitive(tris)
    node = GeomNode(name)
    node.addGeom(geom)
    return node


def _crater_geom(object_type: int) -> Any:
    if object_type == CRATER_TYPE:
        return _disc("crater", (0.16, 0.12, 0.08, 1.0), (0.42, 0.36, 0.26, 1.0), 24)
    return _disc("object", (0.5, 0.5, 0.52, 1.0), (0.6, 0.6, 0.6, 1.0), 4)


def _missile_geom() -> Any:
    from panda3d.core import LineSegs

    segs = LineSegs("missile")
    segs.setThickness(4.0)
    segs.setColor(1.0, 0.85, 0.2, 1.0)
    segs.moveTo(0, 0, -1)
    segs.drawTo(0, 0, 1)
    segs.moveTo(-1, 0, 0)
    segs.drawTo(1, 0, 0)
    segs.moveTo(0, -1, 0)
    segs.drawTo(0, 1, 0)
    return segs.create()


__all__ = ["BattlefieldTool", "Runtime", "Shot", "close_look", "overview"]
