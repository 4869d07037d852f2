"""The battlefield view of `dynfx exercise`: every effect, networked, in one 3D scene.

It draws what one passive exercise host holds — nothing of the simulation lives on scene nodes:

- the exercise's ground (:class:`dynfx.viewer.terrain_node.TerrainNode`: lit, coloured by
  elevation and slope, the sea at its datum, a 1 km grid drawn into it), the height field the
  host's craters deform when its engine keeps one (each crater a hole cut into it, re-drawn chunk
  by chunk), else the world's; the thesis's flat 10 km world without either;
- clouds of the cloud file drifting in the wind field (the winds package's population and step) and
  the stratus layer, with fog from the layered atmosphere for the eye's altitude;
- missiles: other hosts' entities from their Entity State PDUs, dead-reckoned between updates;
- craters: the terrain manager's destructible entities from the host matrix (deleted ones hidden);
- targets: their models intact until a Detonation PDU says they were hit, then their fragments in
  the physical motion model (the same fragments every host computes), both drawn from the
  explodable form and lit by the sun, the sky and the ground's bounce (:mod:`dynfx.viewer.lighting`:
  a model with no colour of its own is drawn in a neutral material, never black);
- fire, smoke and dust (:mod:`dynfx.explosions.effects`, drawn by :mod:`dynfx.viewer.effects`): a
  hit target's flash, fireball, dust and smoke column drifting in the clouds' wind field, and its
  scorch mark; a detonation that hit no target raises a plume of dust over its crater; each
  missile has a body, a motor flame and a smoke trail. All from the Detonation's event ID, like
  the fragments; every puff is recycled when its effect ends.

A director (:class:`dynfx.viewer.director.Director`, pure, on this view's clock) moves the eye: an
overview of the battlefield, a close look at each new crater and each explosion, and once a climb
into the stratus layer; screenshots of those moments go to the report. The exercise is a real
network, so this view runs on the wall clock (``runtime.elapsed()``), not the shell's fixed clock.

Keys (NPSNET's stratus controls and the usual shell keys): ``c`` stratus layer on/off, ``page_up`` /
``page_down`` move the layer 50 m (both boundaries), ``+`` / ``-`` thickness 100 m (split between
top and bottom; battlefield limits), ``1`` overview, ``2`` director, ``3`` free eye (mouse), ``f1``
statistics, ``escape`` ends the exercise early.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable
from dataclasses import replace
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from dynfx.clouds.atmosphere import (
    BATTLEFIELD_LIMITS,
    Atmosphere,
    LayerHidden,
    StratusLayer,
    change_thickness,
    move_layer,
)
from dynfx.clouds.cloudfile import CloudDesign
from dynfx.dis.enums import EntityKind, ObjectType
from dynfx.exercise.blasts import TargetExplosions
from dynfx.exercise.plan import ExercisePlan
from dynfx.explosions.effects import DetonationEffects, ground_effects, target_effects
from dynfx.explosions.particles import Trail
from dynfx.explosions.physical import EventId
from dynfx.explosions.smoke import TRAIL, TRAIL_SPACING_M
from dynfx.terrain.craters import crater_shape
from dynfx.terrain.footprints import holds
from dynfx.terrain.matrix import Record
from dynfx.terrain.player import Player
from dynfx.terrain.world import World
from dynfx.terrain.wrecks import is_wreck
from dynfx.viewer.director import Cue, Director, Scene, Shot, toggle_stratus
from dynfx.viewer.eye import EyeState, MouseEye
from dynfx.viewer.fragments import FragmentNode
from dynfx.viewer.frame_stats import spikes
from dynfx.viewer.shell import Tool, ViewerApp
from dynfx.viewer.terrain_node import view_ground
from dynfx.winds.population import CloudState, step
from dynfx.winds.scenario import Scenario

Vec3 = tuple[float, float, float]
EntityId = tuple[int, int, int]  # site, application, entity
ObjectKey = tuple[tuple[int, int], int]  # a destructible entity: (owner site, host), object ID

SUN_COLOR = (0.9, 0.88, 0.8)
SUN_HPR = (35.0, -55.0, 0.0)
AMBIENT = (0.45, 0.45, 0.5)
GRID_COLOR = (0.25, 0.3, 0.18)
#: the models' light: the terrain's sun, and its ambient light split into what every face gets,
#: what faces turned up get from the sky, and the ground's bounce from below
MODEL_AMBIENT = (0.33, 0.33, 0.37)
MODEL_SKY = (0.12, 0.12, 0.13)
MODEL_BOUNCE = (0.08, 0.07, 0.05)
#: missiles are drawn this many times their size, to be seen from the battlefield's distances
MISSILE_SCALE = 3.0
#: ground detonations older than this (s) when the view first sees them raise no dust
BURST_NEW_S = 10.0


def unlit(colour: tuple[float, float, float]) -> tuple[float, float, float]:
    """The colour that level ground must have to look ``colour`` under this view's sun and
    ambient light (the flat world looks as it did when its ground was drawn unlit)."""
    up = math.sin(math.radians(-SUN_HPR[1]))
    return (
        colour[0] / (AMBIENT[0] + SUN_COLOR[0] * up),
        colour[1] / (AMBIENT[1] + SUN_COLOR[1] * up),
        colour[2] / (AMBIENT[2] + SUN_COLOR[2] * up),
    )


class ViewedHost(Protocol):
    """What the view reads of its exercise host (:class:`dynfx.exercise.host.ExerciseHost`)."""

    @property
    def plan(self) -> ExercisePlan: ...

    @property
    def engine(self) -> Player: ...

    @property
    def blasts(self) -> TargetExplosions: ...

    def clock(self) -> float: ...


class Runtime(Protocol):
    """What the view needs of the running exercise (the orchestrator provides it)."""

    @property
    def host(self) -> ViewedHost: ...

    def elapsed(self) -> float: ...

    def tick(self) -> bool:
        """Orchestrator duties (capture, late joiner, end); False when the exercise is over."""
        ...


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
        world: World | None = None,
        effects: bool = True,
        effects_resolution: float = 1.0,
    ) -> None:
        """``world``: the exercise's world (its box frames the view; its ground is drawn when the
        host's engine keeps none). None: the thesis's flat 10 km world. ``effects=False``: the
        view as it was before fire, smoke, dust, scorch marks and missile bodies (the benchmark's
        baseline). ``effects_resolution`` below 1: the fire, smoke and dust are drawn at that
        share of the window's resolution (:class:`dynfx.viewer.puffs.LowResolutionPass`: a
        quarter of the pixels at 0.5, for a depth pass of the scene)."""
        self.runtime = runtime
        self.host = runtime.host
        self.world = world
        self.ground = view_ground(self.host.engine.ground, world)
        x0, y0, x1, y1 = self.ground.box
        self.design = design
        self.atmosphere: Atmosphere = design.atmosphere
        self.params = scenario.params
        self.layout = scenario.layout
        self.clouds: CloudState = scenario.state
        self.cloud_puffs = scenario.puffs  # every puff: its cloud, offset, size, shade, normal
        self.sizes = self.cloud_puffs.sizes
        self._centers = np.empty((self.cloud_puffs.total_puffs, 3), np.float32)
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
            else ((x0 + x1) / 2, (y0 + y1) / 2)
        )
        self.director = Director(
            self.centre,
            stratus_climb_at,
            box=self.ground.box,
            ground=None if self.ground.flat else self.ground.height,
        )
        self.home = self.director.home
        self.eye = MouseEye(EyeState(pos=self.home.pos, heading=0.0, pitch=-10.0))
        self._crater_nodes: dict[ObjectKey, Any] = {}  # None: a crater cut into the ground
        self._missiles: dict[EntityId, Any] = {}
        self._fragments: dict[EntityId, FragmentNode] = {}
        self.with_effects = effects
        self.effects_resolution = effects_resolution
        self.effects: Any = None  # the EffectsLayer (setup)
        self._last_wall = 0.0
        self.progress = progress
        self.frame_walls: list[float] = []
        self.frame_report: dict[str, Any] = {}
        self._next_progress = 5.0
        self._shot_frames: set[int] = set()  # frames that saved a screenshot (slow: PNG encoding)

    # ----- set-up ---------------------------------------------------------------------------
    def setup(self, app: ViewerApp) -> None:
        from panda3d.core import AmbientLight, DirectionalLight

        from dynfx.viewer.atmosphere import StratusNode, apply_atmosphere
        from dynfx.viewer.puffs import PuffField, load_puff_texture

        self.app = app
        app.base.camLens.setNearFar(1.0, 60_000.0)
        app.base.camLens.setFov(60.0)
        sun = DirectionalLight("sun")
        sun.setColor((*SUN_COLOR, 1))
        sun_np = app.render.attachNewNode(sun)
        sun_np.setHpr(*SUN_HPR)
        amb = AmbientLight("ambient")
        amb.setColor((*AMBIENT, 1))
        self.lit = app.render.attachNewNode("lit")
        self.lit.setLight(sun_np)
        self.lit.setLight(app.render.attachNewNode(amb))
        self._model_light(app)
        # the terrain's shader fogs per fragment, as the stratus sheets' does, as the layer closes in
        self.stratus = StratusNode(app.render, self.atmosphere, ground=False)
        self._ground(app)
        self._targets(app)
        self.puffs = PuffField(
            app.render,
            self.layout.total_puffs,
            texture=load_puff_texture(blend_levels=False),
            form=self.design.form,
            camera=app.camera,
        )
        # one sun: the clouds and the sky's disc take the terrain's and the models' sun
        from dynfx.viewer.sky import SkyNode

        sun = self.lighting.sun_direction()
        self.puffs.set_material(self.design.material, self.design.light, sun=sun)
        self.sky = SkyNode(app.base, sun, self.atmosphere)
        if self.with_effects:
            from dynfx.viewer.effects import EffectsLayer

            low = None
            if self.effects_resolution < 1.0:
                from panda3d.core import BitMask32

                from dynfx.viewer.puffs import LowResolutionPass

                low = LowResolutionPass(app.base, self.effects_resolution)
                # the clouds draw in the window only: nothing of them in the pass's depth
                self.puffs.nodepath.hide(BitMask32.bit(LowResolutionPass.LOW_MASK))
            self.effects = EffectsLayer(
                app.render, self._heights, self.lighting, app.camera, low_resolution=low
            )
        self._apply_atmosphere = apply_atmosphere
        self._place_eye(self.home)

    def _ground(self, app: ViewerApp) -> None:
        from dynfx.viewer.terrain_node import TerrainNode

        g = self.ground
        land = unlit(self.atmosphere.ground_color)
        self.terrain = TerrainNode(
            self.lit,
            g.field,
            flat_colour=land if g.flat else None,
            grid_color=(*GRID_COLOR, 0.8 if g.flat else 0.3),
        )

    def _model_light(self, app: ViewerApp) -> None:
        """The models' node and its lights: the terrain's sun, the sky, the ground's bounce."""
        from dynfx.viewer.lighting import Lighting, LightRig

        self.lighting = Lighting(
            sun_hpr=SUN_HPR,
            sun=SUN_COLOR,
            ambient=MODEL_AMBIENT,
            sky=MODEL_SKY,
            bounce=MODEL_BOUNCE,
        )
        self.models = app.render.attachNewNode("models")
        self.rig = LightRig(app.render, self.lighting, name="models")
        self.rig.light(self.models)

    def _heights(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        out: np.ndarray = self.ground.field.height(
            np.asarray(x, np.float64), np.asarray(y, np.float64)
        )
        return out

    def _targets(self, app: ViewerApp) -> None:
        """Each target's model from its explodable form (the fragments' look, lit alike), under
        a root at its position and heading, tilted by its pitch and roll."""
        from dynfx.viewer.models import load_node

        self.target_nodes: dict[EntityId, Any] = {}
        self.target_roots: dict[EntityId, Any] = {}
        forms = self.host.blasts.forms
        cache: dict[str, Any] = {}
        for t in self.host.plan.targets:
            root = self.models.attachNewNode(f"target-{t.entity}")
            root.setPos(*t.position)
            root.setH(t.heading_deg)
            intact = root.attachNewNode("intact")
            intact.setHpr(0.0, t.pitch_deg, t.roll_deg)
            if t.model in forms:
                FragmentNode(intact, forms[t.model], name=Path(t.model).name)
            else:  # a model the host cannot explode: drawn as Panda3D loads it
                if t.model not in cache:
                    cache[t.model] = load_node(t.model)[0]
                cache[t.model].instanceTo(intact)
            self.target_roots[t.entity] = root
            self.target_nodes[t.entity] = intact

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
                self._set_layer(toggle_stratus(s))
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

    def _set_layer(self, layer: StratusLayer) -> None:
        self.atmosphere = replace(self.atmosphere, stratus=layer)
        self.stratus.update(self.atmosphere)

    # ----- the frame ------------------------------------------------------------------------
    def network(self, now: float) -> None:
        if self.runtime.tick():
            return
        # the exercise is over: finish photographing what the director still has queued
        # (a crater made in the last seconds), for at most director.GRACE_S more seconds
        if self.director.finished(self.runtime.elapsed()):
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
        self._follow(
            self.director.update(wall, self.app.frame, self.scene(), self.mode == "director")
        )
        if self.mode == "free":
            self.eye.step(dt_wall, self.app.mouse_xy())

    def scene(self) -> Scene:
        """What the director needs of the host now: craters, exploding targets, the stratus."""
        craters: dict[Hashable, Vec3] = {
            (rec.owner, rec.object_id): rec.location
            for rec in self.host.engine.matrix.visible()
            if rec.object_type == ObjectType.CRATER
        }
        explosions: dict[Hashable, Vec3] = {
            tid: ex.target.position for tid, ex in self.host.blasts.explosions.items()
        }
        return Scene(craters, explosions, self.atmosphere.stratus)

    def _follow(self, cue: Cue) -> None:
        """Do what the director says (the screenshot reads the frame drawn last)."""
        if cue.stratus is not None:
            self._set_layer(cue.stratus)
        if cue.screenshot is not None:
            self._screenshot(cue.screenshot)
        if cue.eye is not None:
            self._place_eye(cue.eye)
        if cue.message is not None:
            self.app.message(*cue.message)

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
        self._sync_clouds()
        self.terrain.update()
        self._sync_craters()
        self._sync_missiles()
        self._sync_explosions()
        self._sync_effects()

    def _sync_clouds(self) -> None:
        """The clouds' puffs in the instance buffer, each puff far to near, those out of view
        left out. Per puff, not per cloud (:meth:`~dynfx.viewer.puffs.PuffField.update_clouds`
        keeps a cloud's puffs in design order): this sky's clouds are natural ones, each puff
        lit by its place in the cloud, whose dark far puffs would show through the lit near ones
        when drawn after them; 1500 puffs sort in a fraction of a millisecond."""
        from dynfx.viewer.puffs import view_planes

        base = self.app.base
        p = self.cloud_puffs
        p.centres(self.clouds.position, out=self._centers)
        view = view_planes(base.cam, base.camLens, self.app.render)
        self.puffs.update(self._centers, self.sizes, shades=p.shades, normals=p.normals, view=view)

    def _sync_craters(self) -> None:
        from panda3d.core import NodePath

        visible: dict[ObjectKey, Record] = {}
        for rec in self.host.engine.matrix.visible():
            visible[(rec.owner, rec.object_id)] = rec
        for key in list(self._crater_nodes):
            if key not in visible:
                node = self._crater_nodes.pop(key)
                if node is not None:
                    node.removeNode()
        for key, rec in visible.items():
            if key in self._crater_nodes:
                continue
            if self.ground.deformed and crater_shape(rec) is not None:
                self._crater_nodes[key] = None  # the engine's ground holds it: a real hole
                continue
            np_: NodePath = self.lit.attachNewNode(_crater_geom(rec.object_type))
            rx = max(abs(rec.length[1] - rec.length[0]) / 2.0, 1.0)
            ry = max(abs(rec.width[1] - rec.width[0]) / 2.0, 1.0)
            depth = max(abs(rec.height[1] - rec.height[0]), 0.5)
            x, y = rec.location[0], rec.location[1]
            np_.setPos(x, y, self.ground.height(x, y) + 0.15)
            np_.setScale(rx, ry, depth)
            self._crater_nodes[key] = np_
            if is_wreck(rec):  # a target destroyed before this view joined: shown as a wreck
                for t in self.host.plan.targets:
                    node = self.target_nodes.get(t.entity)
                    if node is not None and not node.isEmpty() and holds(rec, *t.position[:2]):
                        node.setColorScale(0.22, 0.2, 0.18, 1.0)

    def _sync_missiles(self) -> None:

        engine = self.host.engine
        now = self.host.clock()
        seen: set[EntityId] = set()
        for eid, pos, kind in engine.entities.positions(now, engine.frame):
            if kind != EntityKind.MUNITION:  # launchers are drawn by nobody (they are far away)
                continue
            seen.add(eid)
            node = self._missiles.get(eid)
            if node is None:
                node = self._missile_node()
                self._missiles[eid] = node
            if not self.with_effects:
                node.setPos(*pos)
                node.setScale(6.0)
                continue
            p = np.asarray(pos, dtype=np.float64)
            heading = self._missile_velocity(eid, now)
            length = float(np.linalg.norm(heading))
            ahead = heading / length if length > 1e-6 else np.array([0.0, 0.0, 1.0])
            node.setPos(*pos)
            node.lookAt(*(p + ahead))
            # the body's tail is at its origin: the flame and the trail start there
            self._missile_effects(eid, now, p, -ahead)
        for eid in list(self._missiles):
            if eid not in seen:
                self._missiles.pop(eid).removeNode()
        if self.effects is not None:
            for key, trail in self.effects.trails.items():
                if key not in seen:  # its missile detonated: the trail fades where it is
                    trail.follow(now, None)

    def _missile_velocity(self, eid: EntityId, now: float) -> np.ndarray:
        """A munition's velocity now (local frame): its Entity State's, less gravity since."""
        engine = self.host.engine
        tracked = engine.entities.entities.get(eid)
        if tracked is None:
            return np.zeros(3)
        v = np.asarray(engine.frame.vec_from_ecef(tracked.pdu.linear_velocity), dtype=np.float64)
        a = engine.frame.vec_from_ecef(tracked.pdu.dead_reckoning.linear_acceleration)
        out: np.ndarray = v + np.asarray(a, dtype=np.float64) * max(now - tracked.received, 0.0)
        return out

    def _missile_node(self) -> Any:
        from panda3d.core import NodePath

        if not self.with_effects:
            node = NodePath(_missile_geom())
            node.reparentTo(self.app.render)
            node.setLightOff(1)
            return node
        from dynfx.viewer.effects import missile_geom

        node = self.models.attachNewNode(missile_geom())
        node.setScale(MISSILE_SCALE)
        return node

    def _missile_effects(
        self, eid: EntityId, now: float, tail: np.ndarray, back: np.ndarray
    ) -> None:
        """The motor's flame and the smoke trail behind missile ``eid``."""
        from dynfx.viewer.effects import motor_flame

        fx = self.effects
        if fx is None:
            return
        wind = self.params.field
        trail = fx.trail(
            eid, lambda: Trail(TRAIL, TRAIL_SPACING_M, EventId(*eid).seed(), now, wind=wind)
        )
        trail.follow(now, tail + back * (0.6 * MISSILE_SCALE))
        fx.extra.append(motor_flame(tail, back, MISSILE_SCALE, now, eid[2]))

    def _sync_explosions(self) -> None:
        for tid, ex in self.host.blasts.explosions.items():
            node = self._fragments.get(tid)
            if node is None:
                self.target_nodes[tid].removeNode()
                node = FragmentNode(self.target_roots[tid], self.host.blasts.forms[ex.target.model])
                self._fragments[tid] = node
            node.update(ex.state)

    def _sync_effects(self) -> None:
        """Start the effects of new detonations, advance all to the host's clock and draw them."""
        fx = self.effects
        if fx is None:
            return
        blasts = self.host.blasts
        now = self.host.clock()
        for tid, ex in blasts.explosions.items():
            if ("target", tid) not in fx.seen:
                fx.add(("target", tid), self._target_effects(ex), ex.started)
        for key, burst in getattr(blasts, "bursts", {}).items():
            if ("burst", key) not in fx.seen:
                if now - burst.started > BURST_NEW_S:
                    fx.seen.add(("burst", key))  # long over when this view joined
                    continue
                x, y, _ = burst.location
                at = (x, y, self.ground.height(x, y))
                fx.add(
                    ("burst", key),
                    ground_effects(burst.event, at, wind=self.params.field),
                    burst.started,
                )
        fx.update(now)

    def _target_effects(self, ex: Any) -> DetonationEffects:
        """The fire, smoke, dust and scorch of a target's explosion (world coordinates)."""
        t = ex.target
        lo, hi = self.host.blasts.forms[t.model].bounds()
        h = math.radians(t.heading_deg)
        c, s = math.cos(h), math.sin(h)

        def world(p: tuple[float, float, float] | np.ndarray) -> tuple[float, float, float]:
            # the target's level frame: Panda3D's heading turns +y towards -x
            return (
                t.position[0] + c * p[0] - s * p[1],
                t.position[1] + s * p[0] + c * p[1],
                t.position[2] + p[2],
            )

        mid = world((lo + hi) / 2.0)
        gz = self.ground.height(mid[0], mid[1])
        return target_effects(
            ex.event,
            world(ex.impact_model),
            (mid[0], mid[1], gz),
            float(hi[2] + t.position[2] - gz),
            float(max(hi[0] - lo[0], hi[1] - lo[1])) / 2.0,
            wind=self.params.field,
            charge_kg=self.host.blasts.params.charge_kg,
        )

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
            f"objects {sum(1 for _ in e.matrix.visible())}   craters seen {self.director.craters_seen}"
            f"   missiles {len(self._missiles)}   explosions {len(self.host.blasts.explosions)}",
            f"PDUs in {sum(stats.pdus_in.values())}   out {sum(stats.pdus_out.values())}"
            f"   dropped {sum(stats.drops.values())}",
            f"clouds {self.clouds.count} x {self.layout.total_puffs // max(self.clouds.count, 1)} puffs   {layer}",
        ]

    def counts(self) -> dict[str, int]:
        frag_tris = sum(n.triangles for n in self._fragments.values())
        return {
            "puffs": self.puffs.count,
            "puff triangles": self.puffs.triangle_count,
            "fragments": self.host.blasts.num_fragments,
            "fragment triangles": frag_tris,
            "craters": len(self._crater_nodes),
            "terrain triangles": self.terrain.triangle_count if hasattr(self, "terrain") else 0,
            "terrain chunks rebuilt": self.terrain.rebuilt if hasattr(self, "terrain") else 0,
            "effect puffs": self.effects.count if self.effects is not None else 0,
            "effects": len(self.effects.active) if self.effects is not None else 0,
            "trails": len(self.effects.trails) if self.effects is not None else 0,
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
        self.frame_report = {
            "renderer": self.app.renderer(),
            "size": list(self.app.options.size),
            "summary": {**stats.summary(), "frames_over_100_ms_after_1_s": float(spikes(samples))},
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
    if object_type == ObjectType.CRATER:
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


__all__ = ["BattlefieldTool", "Runtime", "ViewedHost"]
