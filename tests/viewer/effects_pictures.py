"""The pictures of the fire, smoke and missiles gallery (docs/gallery.md), made by
tests/viewer/test_effects_view.py: run as a script, it draws them into a folder.

    python tests/viewer/effects_pictures.py blowup OUT WIDTH HEIGHT MODEL
    python tests/viewer/effects_pictures.py missile OUT WIDTH HEIGHT MODEL
    python tests/viewer/effects_pictures.py exercise OUT WIDTH HEIGHT MODEL
    python tests/viewer/effects_pictures.py shadows OUT WIDTH HEIGHT MODEL
    python tests/viewer/effects_pictures.py simultaneous OUT WIDTH HEIGHT MODEL
    python tests/viewer/effects_pictures.py crater OUT WIDTH HEIGHT MODEL

``blowup``: the explosions harness on ``MODEL``, photographed before the shot, during the fireball
and after it (smoke, fragments on the ground); ``missile``: the battlefield view of a fake exercise
(a real player engine and real target explosions, no sockets) beside a missile in flight;
``exercise``: that view where the director looks at an explosion, with a ground detonation behind
it; ``shadows``: the harness with ``--shadows``; ``simultaneous``: four models exploding at once;
``crater``: a crater close up, on the flat ground.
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


def explodable(model: str) -> Any:
    from dynfx.viewer.models import load_explodable

    return load_explodable(model, on_warning=lambda w: None)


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
    from dynfx.exercise.staged import StagedExercise
    from dynfx.terrain.missile import plan_flight
    from dynfx.viewer.battlefield import BattlefieldTool
    from dynfx.viewer.eye import EyeState
    from dynfx.viewer.shell import ViewerApp, ViewerOptions
    from dynfx.winds.scenario import make_scenario

    frames = 42  # the picture: 2.1 s into the flight
    flight = plan_flight(
        random.Random(3),
        (4700.0, 4700.0, 0.0),
        0.0,
        5,
        9,
        speed=150.0,
        target=(5250.0, 5100.0, 0.0),
    )
    stage = (
        StagedExercise(model, explodable(model), 1.0 / FRAME_RATE, out)
        .fly(flight)
        .burst(0.6, (1, 61, 3), (5060.0, 5150.0, 0.0))
    )

    class Beside(BattlefieldTool):
        def setup(self, app: Any) -> None:
            super().setup(app)
            self.mode = "free"
            f = flight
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
    tool = Beside(
        stage,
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
    from dynfx.exercise.staged import TARGET_AT, StagedExercise
    from dynfx.viewer.battlefield import BattlefieldTool
    from dynfx.viewer.director import close_look
    from dynfx.viewer.eye import EyeState
    from dynfx.viewer.shell import ViewerApp, ViewerOptions
    from dynfx.winds.scenario import make_scenario

    shots = {"exercise-fire": 1.1, "exercise-dust": 2.6, "exercise-smoke": 8.0}
    stage = (
        StagedExercise(model, explodable(model), 1.0 / FRAME_RATE, out)
        .hit(0.5, (1, 60, 7), (5000.0, 5000.0, 1.2))
        .burst(1.0, (1, 61, 3), (5010.0, 4970.0, 0.0))  # beyond the target, to the left
    )

    class Director(BattlefieldTool):
        taken: dict[str, str] = {}

        def setup(self, app: Any) -> None:
            super().setup(app)
            self.mode = "free"
            shot = close_look(TARGET_AT, 38.0, 14.0, 200.0)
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
        stage,
        design,
        make_scenario(centres, sizes, None, seed=1),
        out / "shots",
        stratus_climb_at=None,
    )
    opts = ViewerOptions(offscreen=True, size=size, frames=400, frame_rate=FRAME_RATE)
    ViewerApp(tool, opts).run()
    return {"pictures": dict(tool.taken), "counts": tool.counts()}


def crater(out: Path, size: tuple[int, int], model: str) -> dict[str, Any]:
    """A crater close up in the battlefield view, on the flat ground: a ground detonation at
    0.2 s and the terrain manager's crater (6 m across, 2 m deep), 7 s later, when its plume
    has settled; the eye 26 m from its middle, 9 m up."""
    from dynfx.clouds.cloudfile import CloudDesign
    from dynfx.exercise.staged import StagedExercise
    from dynfx.viewer.battlefield import BattlefieldTool
    from dynfx.viewer.director import close_look
    from dynfx.viewer.eye import EyeState
    from dynfx.viewer.shell import ViewerApp, ViewerOptions
    from dynfx.winds.scenario import make_scenario

    at = (4900.0, 4900.0, 0.0)  # away from the target
    stage = StagedExercise(model, explodable(model), 1.0 / FRAME_RATE, out).burst(
        0.2, (1, 61, 4), at, crater_radius=6.0, crater_depth=2.0
    )
    frames = round(7.2 * FRAME_RATE)

    class Close(BattlefieldTool):
        def setup(self, app: Any) -> None:
            super().setup(app)
            self.mode = "free"
            shot = close_look(at, 26.0, 9.0, 200.0)
            app.camera.setPos(*shot.pos)
            app.camera.lookAt(*at)
            self.eye.state = EyeState(
                pos=shot.pos, heading=app.camera.getH(), pitch=app.camera.getP()
            )

    design = CloudDesign(puff_count=10, scale=60.0)
    centres, sizes = design.puffs()
    tool = Close(
        stage, design, make_scenario(centres, sizes, None, seed=1), out / "shots",
        stratus_climb_at=None,
    )  # fmt: skip
    path = out / "crater.png"
    opts = ViewerOptions(
        offscreen=True, size=size, frames=frames, frame_rate=FRAME_RATE, screenshot=path
    )
    ViewerApp(tool, opts).run()
    return {"pictures": {"crater": str(path)}, "counts": tool.counts()}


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
        "crater": crater,
    }[kind]
    doc = make(folder, (int(w), int(h)), model)
    print(json.dumps(doc))


if __name__ == "__main__":
    main()
