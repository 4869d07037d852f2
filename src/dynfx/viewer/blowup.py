"""The explosions test harness (thesis appendix D): shoot models and watch them explode.

Models stand at the given positions; the eye starts at 0,0,0 looking along +y. The keys of
appendix D move the eye; ``s`` shoots a ray from the eye through the cross-hair, and the nearest
model it meets within 5000 m explodes about the point hit. Any number of explosions run at once,
each independent. Every model is drawn from its explodable form (``FragmentNode``), intact until hit.

Given a world whose ground is not flat (``world=``), that ground is drawn
(:class:`dynfx.viewer.terrain_node.TerrainNode`) instead of the level card, each model stands on
it at its position (its z is then a height above the ground) and the eye starts above it.

The models, their fragments and the ground are lit by the sun, the sky and the ground's bounce
(:mod:`dynfx.viewer.lighting`; ``shadows=True``: the sun casts shadows). A hit model explodes with
a flash, a fireball, dust and the smoke column of its wreck drifting in the wind, and leaves a
scorch mark (:mod:`dynfx.explosions.effects`, drawn by :mod:`dynfx.viewer.effects`), all from the
shot's event ID like its fragments.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from dynfx.explosions.batch import ExplosionBatch
from dynfx.explosions.effects import target_effects
from dynfx.explosions.form import ExplodableForm
from dynfx.explosions.particles import Wind
from dynfx.explosions.physical import (
    EventId,
    FragmentState,
    PhysicalParams,
    detonate,
)
from dynfx.explosions.pick import MAX_RANGE, ray_hit
from dynfx.explosions.pose import all_vertices
from dynfx.explosions.thesis import ThesisParams, ThesisState, thesis_start, thesis_step
from dynfx.viewer.shell import Tool, ViewerApp

if TYPE_CHECKING:  # pragma: no cover
    from dynfx.terrain.heightfield import HeightField
    from dynfx.terrain.world import World

#: one "unit" of the appendix's keys: a metre of movement, a degree of turn
MOVE_STEP = 1.0
TURN_STEP = 1.0

KEYS_HELP = "s shoot | arrows move | pgup/pgdn up/down | 8/2 pitch | 4/6 heading | f1 stats"


@dataclass
class Target:
    """One model in the world: its explodable form, where it stands, and its explosion if hit."""

    name: str
    form: ExplodableForm
    position: np.ndarray
    node: Any = None
    explosion: FragmentState | ThesisState | None = None
    event: EventId | None = None
    handle: int | None = None  # in the tool's explosion batch (physical motion)
    hit_time: float = 0.0
    dirty: bool = False

    def rest_polygons(self) -> list[np.ndarray]:
        """The intact model's polygons in world coordinates, set by set."""
        return [s.positions + self.position for s in self.form.sets]


class BlowupTool(Tool):
    title = "dynfx blowup"
    stats_key = "f1"

    def __init__(
        self,
        models: list[tuple[str, ExplodableForm, tuple[float, float, float]]],
        motion: str = "physical",
        dump_fragments: Path | None = None,
        site: int = 1,
        application: int = 1,
        world: World | None = None,
        shadows: bool = False,
        wind: Wind | None = None,
        effects: bool = True,
        effects_resolution: float = 0.5,
    ) -> None:
        """``world``: the exercise's world; a ground that is not flat is drawn and the models
        stand on it. ``shadows``: the sun casts shadows. ``wind``: what the smoke drifts in
        (default: the thesis's ten cells). ``effects=False``: fragments only (no fire, smoke,
        dust or scorch). ``effects_resolution``: the share of the window's resolution the fire,
        smoke and dust are drawn at (1: full; the default half costs a quarter of the pixels)."""
        from dynfx.winds.cells import CellField

        self.ground: HeightField | None = (
            world.ground if world is not None and not world.flat_ground else None
        )
        self.targets = [Target(n, f, np.array(p, dtype=np.float64)) for n, f, p in models]
        self.motion = motion
        self.dump_fragments = dump_fragments
        self.site, self.application = site, application
        self.physical = PhysicalParams()
        self.batch = ExplosionBatch(self.physical)
        self.thesis = ThesisParams()
        self.eye = np.zeros(3)
        if self.ground is not None:
            self._stand_on_ground(self.ground)
        self.heading = 0.0  # degrees, 0 = +y, positive turns right
        self.pitch = 0.0
        self.t = 0.0
        self.shots = self.hits = self.misses = 0
        self.events: list[str] = []
        self.app: ViewerApp | None = None
        self.shadows = shadows
        self.wind: Wind = wind if wind is not None else CellField()
        self.with_effects = effects
        self.effects_resolution = effects_resolution
        self.effects: Any = None  # the EffectsLayer, made in setup
        self.ground_card: Any = None  # the level ground (no height field)

    def _stand_on_ground(self, ground: HeightField) -> None:
        """Each model's z becomes a height above the ground under it; the eye starts 1.7 m up."""
        for t in self.targets:
            x, y = t.position[0], t.position[1]
            bottom = min(0.0, float(t.form.bounds()[0][2]))
            t.position[2] += float(ground.height(np.array([x]), np.array([y]))[0]) - bottom
        h = float(ground.height(np.array([self.eye[0]]), np.array([self.eye[1]]))[0])
        self.eye[2] = max(self.eye[2], h + 1.7)

    # ----- scene ------------------------------------------------------------------------------
    def setup(self, app: ViewerApp) -> None:
        from dynfx.viewer.effects import EffectsLayer
        from dynfx.viewer.fragments import FragmentNode
        from dynfx.viewer.lighting import Lighting, LightRig

        self.app = app
        app.base.camLens.setNearFar(0.1, 10000.0)
        app.base.camLens.setFov(60)
        self.lighting = Lighting(sun_hpr=(-30.0, -50.0, 0.0))
        self.scene = app.render.attachNewNode("lit")
        self.rig = LightRig(app.render, self.lighting)
        self.rig.light(self.scene)
        for i, t in enumerate(self.targets):
            holder = self.scene.attachNewNode(f"model-{i}")
            holder.setPos(*t.position)
            t.node = FragmentNode(holder, t.form, name=Path(t.name).name)
        self._ground(app)
        if self.shadows and self.targets:
            lo = np.min([t.position for t in self.targets], axis=0)
            hi = np.max([t.position for t in self.targets], axis=0)
            extent = float(np.max(hi - lo)) + 60.0
            centre = (lo + hi) / 2.0
            self.rig.enable_shadows(
                self.scene, (float(centre[0]), float(centre[1]), float(centre[2])), extent
            )
            for t in self.targets:  # the fragments' own shader: the sun's light shadowed
                t.node.set_shadows(True)
        low = None
        if self.effects_resolution < 1.0:
            from dynfx.viewer.puffs import LowResolutionPass

            low = LowResolutionPass(app.base, self.effects_resolution)
        self.effects = EffectsLayer(
            app.render, self.ground_height, self.lighting, app.camera, low_resolution=low
        )
        if self.shadows:
            self.rig.no_shadow(self.effects.root)
            for ground in (self.ground_card, getattr(getattr(self, "terrain", None), "root", None)):
                if ground is not None:
                    self.rig.no_shadow(ground)
        self._crosshair(app)
        self._place_camera()

    def ground_z(self) -> float:
        """The level ground's height (the lowest model's bottom), without a height field."""
        if not self.targets:
            return 0.0
        return min(float(t.form.bounds()[0][2] + t.position[2]) for t in self.targets)

    def ground_height(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """The ground's height at arrays ``x``, ``y``."""
        x, y = np.asarray(x, np.float64), np.asarray(y, np.float64)
        if self.ground is not None:
            out: np.ndarray = self.ground.height(x, y)
            return out
        return np.full(x.shape, self.ground_z())

    def _ground(self, app: ViewerApp) -> None:
        from panda3d.core import CardMaker

        if self.ground is not None:
            from dynfx.viewer.terrain_node import TerrainNode

            self.terrain = TerrainNode(app.render, self.ground, grid_step=0.0)
            return
        if not self.targets:
            return
        z = self.ground_z()
        cm = CardMaker("ground")
        cm.setFrame(-2000, 2000, -2000, 2000)
        ground = self.scene.attachNewNode(cm.generate())
        self.ground_card = ground
        ground.setP(-90)
        ground.setZ(z - 0.02)
        ground.setColor(0.42, 0.47, 0.33, 1)
        ground.setTwoSided(True)

    def _crosshair(self, app: ViewerApp) -> None:
        from panda3d.core import LineSegs

        ls = LineSegs("crosshair")
        ls.setThickness(2.0)
        ls.setColor(1, 0.15, 0.1, 1)
        arms = [(-0.04, 0.0, -0.012, 0.0), (0.012, 0.0, 0.04, 0.0)]
        arms += [(0.0, -0.04, 0.0, -0.012), (0.0, 0.012, 0.0, 0.04)]
        for x0, z0, x1, z1 in arms:
            ls.moveTo(x0, 0, z0)
            ls.drawTo(x1, 0, z1)
        app.aspect2d.attachNewNode(ls.create())

    def _place_camera(self) -> None:
        assert self.app is not None
        self.app.camera.setPos(*self.eye)
        self.app.camera.setHpr(-self.heading, self.pitch, 0)

    # ----- the eye ----------------------------------------------------------------------------
    def view_direction(self) -> np.ndarray:
        h, p = math.radians(self.heading), math.radians(self.pitch)
        return np.array([math.sin(h) * math.cos(p), math.cos(h) * math.cos(p), math.sin(p)])

    def on_key(self, key: str) -> None:
        h = math.radians(self.heading)
        forward = np.array([math.sin(h), math.cos(h), 0.0])
        right = np.array([math.cos(h), -math.sin(h), 0.0])
        moves = {
            "arrow_up": forward,
            "arrow_down": -forward,
            "arrow_right": right,
            "arrow_left": -right,
            "page_up": np.array([0.0, 0.0, 1.0]),
            "page_down": np.array([0.0, 0.0, -1.0]),
        }
        if key in moves:
            self.eye = self.eye + MOVE_STEP * moves[key]
        elif key == "8":
            self.pitch = min(self.pitch + TURN_STEP, 89.0)
        elif key == "2":
            self.pitch = max(self.pitch - TURN_STEP, -89.0)
        elif key == "6":
            self.heading += TURN_STEP
        elif key == "4":
            self.heading -= TURN_STEP
        elif key == "s":
            self.shoot()
        else:
            return
        if self.app is not None:
            self._place_camera()

    # ----- shooting ---------------------------------------------------------------------------
    def shoot(self) -> None:
        """A ray from the eye through the cross-hair; the nearest intact model within 5000 m explodes."""
        self.shots += 1
        d = self.view_direction()
        best: tuple[float, Target, np.ndarray] | None = None
        for t in self.targets:
            if t.explosion is not None:
                continue
            for polys in t.rest_polygons():
                hit = ray_hit(polys, self.eye, d, MAX_RANGE)
                if hit is not None and (best is None or hit.distance < best[0]):
                    best = (hit.distance, t, hit.point)
        if best is None:
            self.misses += 1
            msg = f"missed: nothing in the cross-hair within {MAX_RANGE:.0f} m"
            self.events.append(f"miss at t={self.t:.3f}s")
            if self.app is not None:
                self.app.message(msg)
            return
        dist, target, point = best
        self.hits += 1
        self.explode(target, point)
        self.events.append(
            f"hit {Path(target.name).name} at ({point[0]:.2f}, {point[1]:.2f}, {point[2]:.2f})"
            f" range {dist:.1f} m t={self.t:.3f}s"
        )
        if self.app is not None:
            self.app.message(f"hit {Path(target.name).name} at {dist:.1f} m")

    def explode(self, target: Target, world_point: np.ndarray) -> None:
        local = world_point - target.position
        target.hit_time = self.t
        if self.motion == "thesis":
            target.explosion = thesis_start(target.form, local, self.thesis)
        else:
            target.event = EventId(self.site, self.application, self.shots)
            state = detonate(target.form, local, target.event, self.physical, time=self.t)
            target.handle = self.batch.add(state)
            target.explosion = state
        target.dirty = True
        if self.with_effects and self.effects is not None:
            self.effects.add(id(target), self._effects(target, world_point), self.t)

    def _effects(self, target: Target, world_point: np.ndarray) -> Any:
        """The fire, smoke, dust and scorch of ``target`` hit at ``world_point``."""
        event = target.event or EventId(self.site, self.application, self.shots)
        lo, hi = target.form.bounds()
        mid = (lo + hi) / 2.0 + target.position
        gz = float(self.ground_height(np.array([mid[0]]), np.array([mid[1]]))[0])
        footprint = float(max(hi[0] - lo[0], hi[1] - lo[1])) / 2.0
        height = float(hi[2] + target.position[2]) - gz
        return target_effects(
            event,
            world_point,
            (float(mid[0]), float(mid[1]), gz),
            height,
            footprint,
            wind=self.wind,
            charge_kg=self.physical.charge_kg,
        )

    # ----- frame phases -----------------------------------------------------------------------
    def simulate(self, t: float, dt: float) -> None:
        self.t = t
        self.batch.advance_to(t)  # every physical explosion at once
        for target in self.targets:
            e = target.explosion
            if isinstance(e, ThesisState):
                if not e.finished:
                    target.explosion = thesis_step(self.thesis, e, dt)
                    target.dirty = True
            elif isinstance(e, FragmentState) and target.handle is not None and not e.settled:
                # the batch stepped it; its last settling step still has to be drawn
                target.explosion = self.batch.state(target.handle)
                target.dirty = True

    def sync(self) -> None:
        for target in self.targets:
            if target.dirty and target.explosion is not None:
                target.node.update(target.explosion)
                target.dirty = False
        if self.effects is not None:
            self.effects.update(self.t)

    def hud_lines(self) -> list[str]:
        e = self.eye
        return [
            f"eye {e[0]:.0f} {e[1]:.0f} {e[2]:.0f}  heading {self.heading:.0f}  pitch {self.pitch:.0f}",
            f"motion: {self.motion}   shots {self.shots}  hits {self.hits}  misses {self.misses}",
            KEYS_HELP,
        ]

    def counts(self) -> dict[str, int]:
        exploding = [t for t in self.targets if t.explosion is not None]
        active = 0
        moving = 0
        for t in exploding:
            e = t.explosion
            if isinstance(e, FragmentState):
                active += int(not e.settled)
                moving += e.num_moving
            elif isinstance(e, ThesisState):
                active += int(not e.finished)
                moving += 0 if e.finished else len(e.centres)
        return {
            "models": len(self.targets),
            "explosions": active,
            "moving fragments": moving,
            "triangles": sum(t.form.num_triangles + 2 * t.form.num_quads for t in self.targets),
            "shots": self.shots,
            "hits": self.hits,
            "misses": self.misses,
            "effect puffs": self.effects.count if self.effects is not None else 0,
        }

    # ----- results ----------------------------------------------------------------------------
    def fragment_positions(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World positions of every fragment corner, the model of each corner, and which models
        exploded."""
        parts, owner = [], []
        for i, t in enumerate(self.targets):
            if t.explosion is not None:
                v = all_vertices(t.form, t.explosion)
            else:
                v = np.concatenate([s.positions.reshape(-1, 3) for s in t.form.sets])
            parts.append(v + t.position)
            owner.append(np.full(len(v), i, dtype=np.int32))
        exploded = np.array([t.explosion is not None for t in self.targets])
        return np.concatenate(parts), np.concatenate(owner), exploded

    def on_exit(self) -> None:
        if self.dump_fragments is None:
            return
        positions, owner, exploded = self.fragment_positions()
        self.dump_fragments.parent.mkdir(parents=True, exist_ok=True)
        rest = np.concatenate(
            [np.concatenate([p.reshape(-1, 3) for p in t.rest_polygons()]) for t in self.targets]
        )
        np.savez(
            self.dump_fragments,
            positions=positions,
            rest_positions=rest,
            model=owner,
            exploded=exploded,
            time=np.array(self.t),
        )


__all__ = ["BlowupTool", "Target"]
