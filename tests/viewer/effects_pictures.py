"""The pictures of the fire, smoke and missiles gallery (docs/gallery.md), made by
tests/viewer/test_effects_view.py: run as a script, it draws them into a folder.

    python tests/viewer/effects_pictures.py blowup OUT WIDTH HEIGHT MODEL
    python tests/viewer/effects_pictures.py missile OUT WIDTH HEIGHT MODEL
    python tests/viewer/effects_pictures.py exercise OUT WIDTH HEIGHT MODEL
    python tests/viewer/effects_pictures.py shadows OUT WIDTH HEIGHT MODEL
    python tests/viewer/effects_pictures.py simultaneous OUT WIDTH HEIGHT MODEL

``blowup``: the explosions harness on ``MODEL``, photographed before the shot, during the fireball
and after it (smoke, fragments on the ground); ``missile``: the battlefield view of a fake exercise
(a real player engine and real target explosions, no sockets) beside a missile in flight;
``exercise``: that view where the director looks at an explosion, with a ground detonation behind
it; ``shadows``: the harness with ``--shadows``; ``simultaneous``: four models exploding at once.
"""

from __future__ import annotations

import json
import math
import random
import sys
from pathlib import Path
from typing import Any

import numpy as np

#: seconds of the blowup run: the eye is placed, the shot comes at SHOT_AT, pictures at these times
SHOT_AT = 0.25
BLOWUP_SHOTS = {"before": 0.2, "during": SHOT_AT + 0.3, "after": SHOT_AT + 4.0}
FRAME_RATE = 20.0


def blowup(out: Path, size: tuple[int, int], model: str) -> dict[str, Any]:
    from dynfx.viewer.blowup import BlowupTool
    from dynfx.viewer.models import load_explodable
    from dynfx.viewer.shell import ViewerApp, ViewerOptions

    form = load_explodable(model, on_warning=lambda w: None)

    class Pictures(BlowupTool):
        def __init__(self) -> None:
            super().__init__([(model, form, (0.0, 22.0, -1.5))])
            self.eye = np.array([-3.0, 0.0, 2.5])
            self.heading, self.pitch = 8.0, -6.0
            self.taken: dict[str, str] = {}

        def simulate(self, t: float, dt: float) -> None:
            if self.shots == 0 and t >= SHOT_AT:
                self.shoot()
            super().simulate(t, dt)

        def sync(self) -> None:
            super().sync()
            assert self.app is not None
            for name, at in BLOWUP_SHOTS.items():
                # the frame drawn last (at t - dt) is the one photographed
                if name not in self.taken and self.t - 1.0 / FRAME_RATE >= at:
                    path = out / f"{name}.png"
                    self.app.screenshot(path)
                    self.taken[name] = str(path)
            if len(self.taken) == len(BLOWUP_SHOTS):
                self.app.quit()

    tool = Pictures()
    opts = ViewerOptions(offscreen=True, size=size, frame_rate=FRAME_RATE, frames=400)
    ViewerApp(tool, opts).run()
    return {"pictures": tool.taken, "events": tool.events, "counts": tool.counts()}


def missile(out: Path, size: tuple[int, int], model: str) -> dict[str, Any]:
    """The battlefield view beside a missile 2.1 s into its flight; a ground detonation behind."""
    from dynfx.clouds.cloudfile import CloudDesign
    from dynfx.dis import Detonation
    from dynfx.dis.enums import DetonationResult, ObjectType
    from dynfx.exercise.blasts import TargetExplosions
    from dynfx.exercise.plan import ExercisePlan
    from dynfx.exercise.targets import Target
    from dynfx.terrain.matrix import Record
    from dynfx.terrain.missile import missile_state_pdu, plan_flight
    from dynfx.terrain.player import Player, PlayerConfig
    from dynfx.viewer.battlefield import BattlefieldTool
    from dynfx.viewer.eye import EyeState
    from dynfx.viewer.models import load_explodable
    from dynfx.viewer.shell import ViewerApp, ViewerOptions
    from dynfx.winds.scenario import make_scenario

    target = Target((1, 100, 1), (5000.0, 5000.0, 0.0), 30.0, model)
    plan = ExercisePlan(players=1, duration_s=60.0, targets=(target,), out_dir=str(out))
    form = load_explodable(model, on_warning=lambda w: None)
    frames = 42  # the picture: 2.1 s into the flight
    burst = (5060.0, 5150.0, 0.0)

    class Host:
        def __init__(self) -> None:
            self.now = 0.0
            self.plan = plan
            cfg = PlayerConfig(site=1, host=60, terrain_manager=(1, 1))
            self.engine = Player(cfg, wall=lambda: 1.7e9 + self.now)
            self.blasts = TargetExplosions(plan.targets, {model: form}, frame=self.engine.frame)
            self.flight = plan_flight(
                random.Random(3),
                (4700.0, 4700.0, 0.0),
                0.0,
                5,
                9,
                speed=150.0,
                target=(5250.0, 5100.0, 0.0),
            )

        def clock(self) -> float:
            return self.now

    class Runtime:
        def __init__(self) -> None:
            self.host = Host()
            self.burst = False

        def elapsed(self) -> float:
            return self.host.now

        def tick(self) -> bool:
            h = self.host
            h.now += 1.0 / FRAME_RATE
            f = h.flight
            if h.now < f.lands:
                h.engine.entities.update(
                    missile_state_pdu(f, h.now, (1, 60), h.engine.frame), h.now
                )
            if h.now >= 0.6 and not self.burst:
                self.burst = True
                p = tuple(float(v) for v in h.engine.frame.to_ecef(list(burst)))
                pdu = Detonation(
                    firing_entity_id=(1, 61, 1),
                    target_entity_id=(0, 0, 0),
                    event_id=(1, 61, 3),
                    location=p,
                    detonation_result=DetonationResult.GROUND_IMPACT,
                )
                h.blasts.observe(pdu, h.now)
                h.engine.matrix.apply(
                    Record(
                        (1, 1),
                        1,
                        1,
                        object_type=ObjectType.CRATER,
                        location=burst,
                        length=(-4.0, 4.0),
                        width=(-4.0, 4.0),
                        height=(-1.5, 0.0),
                    )
                )
            h.blasts.advance(h.now)
            return True

    class Beside(BattlefieldTool):
        def setup(self, app: Any) -> None:
            super().setup(app)
            self.mode = "free"
            f = self.host.flight
            last = frames / FRAME_RATE  # the host's clock when the last frame is drawn
            p = np.array(f.position(last))
            v = np.array(f.velocity(last))
            v /= np.linalg.norm(v)
            side = np.array([v[1], -v[0], 0.0]) / math.hypot(v[0], v[1])
            eye = p + side * 24.0 + np.array([0.0, 0.0, 1.5])
            app.camera.setPos(*eye)
            app.camera.lookAt(*(p - v * 7.0))
            self.eye.state = EyeState(
                pos=tuple(eye), heading=app.camera.getH(), pitch=app.camera.getP()
            )

    design = CloudDesign(puff_count=10, scale=60.0)
    centres, sizes = design.puffs()
    runtime = Runtime()
    tool = Beside(
        runtime,
        design,
        make_scenario(centres, sizes, None, seed=1),
        out / "shots",
        stratus_climb_at=None,
    )
    path = out / "missile.png"
    opts = ViewerOptions(
        offscreen=True, size=size, frames=frames, frame_rate=FRAME_RATE, screenshot=path
    )
    ViewerApp(tool, opts).run()
    return {"pictures": {"missile": str(path)}, "counts": tool.counts()}


def simultaneous(out: Path, size: tuple[int, int], model: str) -> dict[str, Any]:
    """Four models shot one after another (0.15 s apart), 1.2 s after the last shot: Panda3D's
    panda (textured), teapot, smiley and ``MODEL``."""
    from dynfx.viewer.blowup import BlowupTool
    from dynfx.viewer.models import load_explodable
    from dynfx.viewer.shell import ViewerApp, ViewerOptions

    placed = [
        ("models/panda", (-16.0, 40.0, -1.5)),
        ("teapot", (-2.0, 26.0, -1.5)),
        ("smiley", (7.0, 30.0, 0.5)),
        (model, (17.0, 34.0, -1.5)),
    ]
    models = [(m, load_explodable(m, on_warning=lambda w: None), p) for m, p in placed]
    times = [0.2 + 0.15 * i for i in range(len(models))]
    at = times[-1] + 1.2

    class Four(BlowupTool):
        def simulate(self, t: float, dt: float) -> None:
            assert self.app is not None
            if self.shots < len(times) and t >= times[self.shots]:
                target = self.targets[self.shots]
                lo, hi = target.form.bounds()
                c = (lo + hi) / 2.0 + target.position - self.eye
                self.heading = math.degrees(math.atan2(c[0], c[1]))
                self.pitch = math.degrees(math.atan2(c[2], math.hypot(c[0], c[1])))
                self.shoot()
            super().simulate(t, dt)

        def sync(self) -> None:
            super().sync()
            assert self.app is not None
            if self.t - 1.0 / FRAME_RATE >= at:
                self.app.quit()

    tool = Four(models)
    tool.eye = np.array([0.0, 0.0, 4.0])
    tool.pitch = -4.0
    path = out / "simultaneous.png"
    opts = ViewerOptions(
        offscreen=True, size=size, frames=400, frame_rate=FRAME_RATE, screenshot=path
    )
    ViewerApp(tool, opts).run()
    return {"pictures": {"simultaneous": str(path)}, "events": tool.events}


def shadows(out: Path, size: tuple[int, int], model: str) -> dict[str, Any]:
    """``--shadows`` in the harness: the model and a teapot beside it, in the sun."""
    from dynfx.viewer.blowup import BlowupTool
    from dynfx.viewer.models import load_explodable
    from dynfx.viewer.shell import ViewerApp, ViewerOptions

    models = [
        (model, load_explodable(model, on_warning=lambda w: None), (0.0, 16.0, -1.5)),
        ("teapot", load_explodable("teapot"), (7.0, 22.0, -1.5)),
    ]
    tool = BlowupTool(models, shadows=True)
    tool.eye = np.array([-4.0, 0.0, 2.0])
    tool.heading, tool.pitch = 12.0, -8.0
    path = out / "shadows.png"
    ViewerApp(tool, ViewerOptions(offscreen=True, size=size, frames=3, screenshot=path)).run()
    return {"pictures": {"shadows": str(path)}}


def exercise(out: Path, size: tuple[int, int], model: str) -> dict[str, Any]:
    """The battlefield view where the director looks at an explosion (38 m away, 14 m up): the
    target hit at 0.5 s, a ground detonation 30 m beyond it at 1.0 s; pictures at 1.1 s (the
    fireball), 2.6 s (the plume of dust, the smoke rising) and 8 s (the smoke column drifting,
    the scorch mark, the fragments on the ground)."""
    from dynfx.clouds.cloudfile import CloudDesign
    from dynfx.dis import Detonation
    from dynfx.dis.enums import DetonationResult, ObjectType
    from dynfx.exercise.blasts import TargetExplosions
    from dynfx.exercise.plan import ExercisePlan
    from dynfx.exercise.targets import Target
    from dynfx.terrain.matrix import Record
    from dynfx.terrain.player import Player, PlayerConfig
    from dynfx.viewer.battlefield import BattlefieldTool
    from dynfx.viewer.director import close_look
    from dynfx.viewer.eye import EyeState
    from dynfx.viewer.models import load_explodable
    from dynfx.viewer.shell import ViewerApp, ViewerOptions
    from dynfx.winds.scenario import make_scenario

    target = Target((1, 100, 1), (5000.0, 5000.0, 0.0), 30.0, model)
    plan = ExercisePlan(players=1, duration_s=60.0, targets=(target,), out_dir=str(out))
    form = load_explodable(model, on_warning=lambda w: None)
    burst = (5010.0, 4970.0, 0.0)  # beyond the target, to the left
    shots = {"exercise-fire": 1.1, "exercise-dust": 2.6, "exercise-smoke": 8.0}

    class Host:
        def __init__(self) -> None:
            self.now = 0.0
            self.plan = plan
            cfg = PlayerConfig(site=1, host=60, terrain_manager=(1, 1))
            self.engine = Player(cfg, wall=lambda: 1.7e9 + self.now)
            self.blasts = TargetExplosions(plan.targets, {model: form}, frame=self.engine.frame)

        def clock(self) -> float:
            return self.now

    class Runtime:
        def __init__(self) -> None:
            self.host = Host()
            self.done: set[str] = set()

        def elapsed(self) -> float:
            return self.host.now

        def tick(self) -> bool:
            h = self.host
            h.now += 1.0 / FRAME_RATE
            fr = h.engine.frame
            if h.now >= 0.5 and "hit" not in self.done:
                self.done.add("hit")
                hit = tuple(float(v) for v in fr.to_ecef([5000.0, 5000.0, 1.2]))
                h.blasts.observe(
                    Detonation(
                        firing_entity_id=(1, 60, 1),
                        target_entity_id=target.entity,
                        event_id=(1, 60, 7),
                        location=hit,
                        detonation_result=DetonationResult.ENTITY_IMPACT,
                    ),
                    h.now,
                )
            if h.now >= 1.0 and "burst" not in self.done:
                self.done.add("burst")
                p = tuple(float(v) for v in fr.to_ecef(list(burst)))
                h.blasts.observe(
                    Detonation(
                        firing_entity_id=(1, 61, 1),
                        target_entity_id=(0, 0, 0),
                        event_id=(1, 61, 3),
                        location=p,
                        detonation_result=DetonationResult.GROUND_IMPACT,
                    ),
                    h.now,
                )
                h.engine.matrix.apply(
                    Record(
                        (1, 1),
                        1,
                        1,
                        object_type=ObjectType.CRATER,
                        location=burst,
                        length=(-4.0, 4.0),
                        width=(-4.0, 4.0),
                        height=(-1.5, 0.0),
                    )
                )
            h.blasts.advance(h.now)
            return True

    class Director(BattlefieldTool):
        taken: dict[str, str] = {}

        def setup(self, app: Any) -> None:
            super().setup(app)
            self.mode = "free"
            shot = close_look(target.position, 38.0, 14.0, 200.0)
            app.camera.setPos(*shot.pos)
            app.camera.lookAt(*shot.look)
            self.eye.state = EyeState(
                pos=shot.pos, heading=app.camera.getH(), pitch=app.camera.getP()
            )

        def sync(self) -> None:
            super().sync()
            for name, at in shots.items():
                if name not in self.taken and self.host.clock() - 1.0 / FRAME_RATE >= at:
                    path = out / f"{name}.png"
                    self.app.screenshot(path)
                    self.taken[name] = str(path)
            if len(self.taken) == len(shots):
                self.app.quit()

    design = CloudDesign(puff_count=10, scale=60.0)
    centres, sizes = design.puffs()
    tool = Director(
        Runtime(),
        design,
        make_scenario(centres, sizes, None, seed=1),
        out / "shots",
        stratus_climb_at=None,
    )
    opts = ViewerOptions(offscreen=True, size=size, frames=400, frame_rate=FRAME_RATE)
    ViewerApp(tool, opts).run()
    return {"pictures": dict(tool.taken), "counts": tool.counts()}


def main() -> None:
    kind, out, w, h, model = sys.argv[1:6]
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    make = {
        "blowup": blowup,
        "missile": missile,
        "shadows": shadows,
        "exercise": exercise,
        "simultaneous": simultaneous,
    }[kind]
    doc = make(folder, (int(w), int(h)), model)
    print(json.dumps(doc))


if __name__ == "__main__":
    main()
