"""The appendix's mouse eye: move the mouse right or left to turn, hold the left button to speed up
forwards, the right button to speed up backwards. Usable by every tool.

The eye's motion is a pure step of (parameters, state, inputs, dt) with no Panda3D inside, so tests
drive it directly; :class:`MouseEye` adds the key bindings and puts the camera where the state says.
Keys (for key replay, and for people without a mouse): ``arrow_up`` / ``arrow_down`` add or take
away one speed step, ``arrow_left`` / ``arrow_right`` turn by one heading step, ``page_up`` /
``page_down`` climb or descend one altitude step, ``insert`` / ``delete`` pitch up or down, ``space``
stops, ``home`` goes back to where the eye started. ``mouse1`` / ``mouse3`` (and ``-up``) are the
buttons; a replayed ``mouse1`` keeps accelerating until ``mouse1-up``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class EyeParams:
    accel: float = 20.0  # m/s^2 while a button is held
    max_speed: float = 400.0  # m/s
    turn_rate: float = 60.0  # degrees/s at the window's edge
    pitch_rate: float = 45.0
    dead_zone: float = 0.08  # mouse offsets smaller than this do not turn
    speed_step: float = 10.0  # m/s per arrow key press
    heading_step: float = 10.0  # degrees per arrow key press
    climb_step: float = 50.0  # metres per page key press
    pitch_step: float = 5.0


@dataclass(frozen=True)
class EyeState:
    pos: Vec3 = (0.0, 0.0, 0.0)
    heading: float = 0.0  # degrees, 0 looks along +Y, positive turns left (Panda3D's H)
    pitch: float = 0.0
    speed: float = 0.0  # m/s along the view direction (negative: backwards)


@dataclass(frozen=True)
class EyeInputs:
    mouse: tuple[float, float] | None = None  # -1..1 window coordinates
    forward: bool = False
    backward: bool = False


def forward_vector(heading: float, pitch: float) -> Vec3:
    h, p = math.radians(heading), math.radians(pitch)
    return (-math.sin(h) * math.cos(p), math.cos(h) * math.cos(p), math.sin(p))


def step(params: EyeParams, state: EyeState, inputs: EyeInputs, dt: float) -> EyeState:
    """The eye after ``dt`` seconds: turn with the mouse, speed up while a button is held, move."""
    heading, pitch, speed = state.heading, state.pitch, state.speed
    if inputs.mouse is not None:
        mx, my = inputs.mouse

        def rate(v: float) -> float:
            if abs(v) <= params.dead_zone:
                return 0.0
            return math.copysign((abs(v) - params.dead_zone) / (1.0 - params.dead_zone), v)

        heading -= rate(mx) * params.turn_rate * dt  # mouse right turns right
        pitch = max(-89.0, min(89.0, pitch + rate(my) * params.pitch_rate * dt))
    if inputs.forward:
        speed += params.accel * dt
    if inputs.backward:
        speed -= params.accel * dt
    speed = max(-params.max_speed, min(params.max_speed, speed))
    f = forward_vector(heading, pitch)
    # move with the mean speed over the step: exact for constant acceleration
    dist = 0.5 * (state.speed + speed) * dt
    pos = (state.pos[0] + f[0] * dist, state.pos[1] + f[1] * dist, state.pos[2] + f[2] * dist)
    return EyeState(pos=pos, heading=heading % 360.0, pitch=pitch, speed=speed)


class MouseEye:
    """Key and mouse bindings around :func:`step`; :meth:`apply` moves a camera NodePath."""

    def __init__(self, start: EyeState, params: EyeParams | None = None) -> None:
        self.start = start
        self.state = start
        self.params = params or EyeParams()
        self.forward = False
        self.backward = False

    KEYS = (
        "arrow_up",
        "arrow_down",
        "arrow_left",
        "arrow_right",
        "page_up",
        "page_down",
        "insert",
        "delete",
        "space",
        "home",
        "mouse1",
        "mouse1-up",
        "mouse3",
        "mouse3-up",
    )

    def on_key(self, key: str) -> bool:
        """Handle ``key`` if it is the eye's; returns whether it was."""
        p, s = self.params, self.state
        if key not in self.KEYS:
            return key.endswith("-up") and key[:-3] in self.KEYS
        if key == "mouse1":
            self.forward = True
        elif key == "mouse1-up":
            self.forward = False
        elif key == "mouse3":
            self.backward = True
        elif key == "mouse3-up":
            self.backward = False
        elif key == "arrow_up":
            self.state = replace(s, speed=min(p.max_speed, s.speed + p.speed_step))
        elif key == "arrow_down":
            self.state = replace(s, speed=max(-p.max_speed, s.speed - p.speed_step))
        elif key == "arrow_left":
            self.state = replace(s, heading=(s.heading + p.heading_step) % 360.0)
        elif key == "arrow_right":
            self.state = replace(s, heading=(s.heading - p.heading_step) % 360.0)
        elif key in ("page_up", "page_down"):
            dz = p.climb_step if key == "page_up" else -p.climb_step
            self.state = replace(s, pos=(s.pos[0], s.pos[1], s.pos[2] + dz))
        elif key in ("insert", "delete"):
            dp = p.pitch_step if key == "insert" else -p.pitch_step
            self.state = replace(s, pitch=max(-89.0, min(89.0, s.pitch + dp)))
        elif key == "space":
            self.state = replace(s, speed=0.0)
        elif key == "home":
            self.state = self.start
            self.forward = self.backward = False
        return True

    def step(self, dt: float, mouse: tuple[float, float] | None = None) -> EyeState:
        self.state = step(
            self.params, self.state, EyeInputs(mouse, self.forward, self.backward), dt
        )
        return self.state

    def apply(self, camera: Any) -> None:
        s = self.state
        camera.setPosHpr(s.pos[0], s.pos[1], s.pos[2], s.heading, s.pitch, 0.0)

    def line(self) -> str:
        s = self.state
        return (
            f"eye  x {s.pos[0]:.0f}  y {s.pos[1]:.0f}  altitude {s.pos[2]:.0f} m"
            f"  heading {s.heading:.0f}  pitch {s.pitch:.0f}  speed {s.speed:.0f} m/s"
        )
