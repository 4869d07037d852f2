"""A player's launcher and its missiles (thesis V.B: "periodically launches a missile, models its
flight, determines when and where it hits the ground ... and sends a DIS Detonation PDU").

Flight is ballistic in the terrain's local frame, exact for any time step: launched at ``p0`` with
``v0`` it is at ``p0 + v0 t + g t^2 / 2`` and lands on the target (z = 0) at ``t = T``. Entity State
PDUs use dead reckoning FVW (algorithm 5) with gravity as the acceleration, so receivers
extrapolate the flight exactly between PDUs. The PDUs of a flight (Fire, the missile's Entity State,
Detonation) and the launcher's own Entity State are built here from the flight and the frame.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

from dynfx.dis import (
    BurstDescriptor,
    DeadReckoning,
    DeadReckoningAlgorithm,
    Detonation,
    DetonationResult,
    EntityState,
    Fire,
    Marking,
)
from dynfx.dis.enums import EntityKind, ForceId
from dynfx.terrain.entities import DEACTIVATED
from dynfx.terrain.frame import WORLD_SIZE, Frame, Vec3
from dynfx.terrain.matrix import HostKey

G = 9.80665
# munition, other domain, USA, guided, ... (damage table: guided HE)
MISSILE_TYPE = (EntityKind.MUNITION, 9, 225, 1, 1, 1, 0)
LAUNCHER_TYPE = (EntityKind.PLATFORM, 1, 225, 1, 1, 1, 0)  # platform, land, USA, tank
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


# -- the PDUs of a flight ----------------------------------------------------------------------------
ASCII = 1  # marking character set


def _vec(frame: Frame, v: Vec3) -> Vec3:
    x = frame.vec_to_ecef(v)
    return (float(x[0]), float(x[1]), float(x[2]))


def _burst() -> BurstDescriptor:
    return BurstDescriptor(
        munition_type=MISSILE_TYPE, warhead=WARHEAD_HE, fuse=FUSE_CONTACT, quantity=1, rate=0
    )


def fire_pdu(f: Flight, owner: HostKey, frame: Frame) -> Fire:
    """The Fire PDU of launching ``f`` from the launcher (entity 1) of host ``owner``."""
    site, host = owner
    return Fire(
        firing_entity_id=(site, host, 1),
        target_entity_id=f.target_entity or (0, 0, 0),
        munition_id=(site, host, f.number),
        event_id=(site, host, f.event),
        location=frame.point_to_ecef(f.p0),
        burst_descriptor=_burst(),
        velocity=_vec(frame, f.v0),
        range=float(((f.target[0] - f.p0[0]) ** 2 + (f.target[1] - f.p0[1]) ** 2) ** 0.5),
    )


def missile_state_pdu(
    f: Flight, t: float, owner: HostKey, frame: Frame, *, deactivated: bool = False
) -> EntityState:
    """The missile's Entity State at engine time ``t`` (dead reckoning FVW, gravity);
    ``deactivated`` at the end of its flight."""
    return EntityState(
        entity_id=(owner[0], owner[1], f.number),
        force_id=ForceId.FRIENDLY,
        entity_type=MISSILE_TYPE,
        linear_velocity=_vec(frame, f.velocity(t)),
        location=frame.point_to_ecef(f.position(t)),
        appearance=DEACTIVATED if deactivated else 0,
        dead_reckoning=DeadReckoning(
            algorithm=DeadReckoningAlgorithm.FVW, linear_acceleration=_vec(frame, (0.0, 0.0, -G))
        ),
        marking=Marking(ASCII, b"MISSILE".ljust(11, b"\0")),
    )


def detonation_pdu(f: Flight, owner: HostKey, frame: Frame) -> Detonation:
    """The Detonation where ``f`` lands: an entity impact on its target entity, if it has one,
    else a ground impact."""
    site, host = owner
    return Detonation(
        firing_entity_id=(site, host, 1),
        target_entity_id=f.target_entity or (0, 0, 0),
        munition_id=(site, host, f.number),
        event_id=(site, host, f.event),
        velocity=_vec(frame, f.velocity(f.lands)),
        location=frame.point_to_ecef(f.target),
        burst_descriptor=_burst(),
        detonation_result=(
            DetonationResult.ENTITY_IMPACT if f.target_entity else DetonationResult.GROUND_IMPACT
        ),
    )


def launcher_state_pdu(launcher: Vec3, owner: HostKey, frame: Frame) -> EntityState:
    """The launcher's heartbeat: entity 1 of host ``owner``, static, marked ``LNCH<host>``."""
    return EntityState(
        entity_id=(owner[0], owner[1], 1),
        force_id=ForceId.FRIENDLY,
        entity_type=LAUNCHER_TYPE,
        location=frame.point_to_ecef(launcher),
        dead_reckoning=DeadReckoning(algorithm=DeadReckoningAlgorithm.STATIC),
        marking=Marking(ASCII, f"LNCH{owner[1]}".encode()[:11].ljust(11, b"\0")),
    )
