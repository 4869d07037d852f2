"""A player's launcher and its missiles (thesis V.B: "periodically launches a missile, models its
flight, determines when and where it hits the ground ... and sends a DIS Detonation PDU").

Flight is ballistic in the terrain's local frame, exact for any time step: launched at ``p0`` with
``v0`` it is at ``p0 + v0 t + g t^2 / 2`` and lands on the target (z = 0) at ``t = T``. Entity State
PDUs use dead reckoning FVW (algorithm 5) with gravity as the acceleration, so receivers
extrapolate the flight exactly between PDUs.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from dynfx.terrain.frame import WORLD_SIZE, Vec3

G = 9.80665
MISSILE_TYPE = (
    2,
    9,
    225,
    1,
    1,
    1,
    0,
)  # munition, other domain, USA, guided, ... (damage table: guided HE)
LAUNCHER_TYPE = (1, 1, 225, 1, 1, 1, 0)  # platform, land, USA, tank
WARHEAD_HE = 1000
FUSE_CONTACT = 1000


@dataclass(frozen=True, slots=True)
class Flight:
    number: int  # entity number of the missile
    event: int  # event number shared by its Fire and Detonation PDUs
    launched: float  # engine time
    p0: Vec3
    v0: Vec3
    duration: float
    target: Vec3
    target_entity: tuple[int, int, int] | None = None

    def position(self, t: float) -> Vec3:
        s = min(max(t - self.launched, 0.0), self.duration)
        return (
            self.p0[0] + self.v0[0] * s,
            self.p0[1] + self.v0[1] * s,
            self.p0[2] + self.v0[2] * s - 0.5 * G * s * s,
        )

    def velocity(self, t: float) -> Vec3:
        s = min(max(t - self.launched, 0.0), self.duration)
        return (self.v0[0], self.v0[1], self.v0[2] - G * s)

    @property
    def lands(self) -> float:
        return self.launched + self.duration


def launcher_position(site: int, host: int) -> Vec3:
    """A host's launcher: a fixed, reproducible spot in the terrain database."""
    r = random.Random(site * 65536 + host)
    return (r.uniform(1000, WORLD_SIZE - 1000), r.uniform(1000, WORLD_SIZE - 1000), 0.0)


def plan_flight(
    rng: random.Random,
    launcher: Vec3,
    now: float,
    number: int,
    event: int,
    speed: float = 300.0,
    target: Vec3 | None = None,
) -> Flight:
    """A flight from the launcher to ``target`` (default: a random point at least 300 m away
    inside the world), landing exactly there."""
    if target is None:
        for _ in range(100):
            tx, ty = rng.uniform(200, WORLD_SIZE - 200), rng.uniform(200, WORLD_SIZE - 200)
            if math.hypot(tx - launcher[0], ty - launcher[1]) >= 300:
                break
        target = (tx, ty, 0.0)
    tx, ty, tz = target
    d = math.hypot(tx - launcher[0], ty - launcher[1])
    duration = min(max(d / speed, 2.0), 30.0)
    p0 = (launcher[0], launcher[1], launcher[2] + 2.0)
    vz = (0.5 * G * duration * duration + tz - p0[2]) / duration
    v0 = ((tx - p0[0]) / duration, (ty - p0[1]) / duration, vz)
    return Flight(number, event, now, p0, v0, duration, (tx, ty, tz))
