"""Other hosts' entities, kept from their Entity State PDUs and dead-reckoned between them."""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from dynfx.dis import DeadReckoningAlgorithm, EntityState
from dynfx.dis.deadreckon import extrapolate as dead_reckon
from dynfx.dis.enums import EntityAppearance
from dynfx.terrain.frame import Frame, Vec3

EntityId = tuple[int, int, int]
TIMEOUT_S = 12.0  # DIS: an entity not heard from for 12 s (2.4 heartbeats of 5 s) is gone
DEACTIVATED = int(EntityAppearance.DEACTIVATED)  # the Entity State appearance bit (23)


@dataclass(slots=True)
class Tracked:
    pdu: EntityState
    received: float  # engine time of the newest Entity State PDU


def extrapolate(pdu: EntityState, dt: float) -> Vec3:
    """Dead-reckoned ECEF location ``dt`` seconds after ``pdu`` (IEEE 1278.1 algorithms 1-9 by
    :mod:`dynfx.dis.deadreckon`); an algorithm outside 0-9 from a remote host counts as static."""
    p = pdu.location
    alg = pdu.dead_reckoning.algorithm
    if dt <= 0 or not DeadReckoningAlgorithm.STATIC < alg <= DeadReckoningAlgorithm.FVB:
        return (float(p[0]), float(p[1]), float(p[2]))
    loc, _ = dead_reckon(
        alg,
        p,
        pdu.orientation,
        pdu.linear_velocity,
        pdu.dead_reckoning.linear_acceleration,
        pdu.dead_reckoning.angular_velocity,
        dt,
    )
    out = np.asarray(loc, dtype=np.float64).reshape(3)
    if not np.all(np.isfinite(out)):
        return (float(p[0]), float(p[1]), float(p[2]))
    return (float(out[0]), float(out[1]), float(out[2]))


class EntityTable:
    """Bounded table (least recently heard evicted first) of remote entities."""

    def __init__(self, limit: int = 4096) -> None:
        self.limit = limit
        self.entities: OrderedDict[EntityId, Tracked] = OrderedDict()
        self.evicted = 0

    def update(self, pdu: EntityState, now: float) -> None:
        eid = tuple(pdu.entity_id)
        if eid in self.entities:
            self.entities.move_to_end(eid)  # type: ignore[arg-type]
        self.entities[eid] = Tracked(pdu, now)  # type: ignore[index]
        while len(self.entities) > self.limit:
            self.entities.popitem(last=False)
            self.evicted += 1

    def remove(self, eid: EntityId) -> None:
        self.entities.pop(eid, None)

    def expire(self, now: float) -> None:
        while self.entities:
            eid, t = next(iter(self.entities.items()))
            if t.received + TIMEOUT_S > now:
                break
            del self.entities[eid]

    def positions(self, now: float, frame: Frame) -> list[tuple[EntityId, Vec3, int]]:
        """(entity ID, local ENU position, entity kind) of each entity at ``now``."""
        out: list[tuple[EntityId, Vec3, int]] = []
        for eid, t in self.entities.items():
            if t.pdu.appearance & DEACTIVATED:
                continue
            out.append(
                (
                    eid,
                    frame.point_from_ecef(extrapolate(t.pdu, now - t.received)),
                    t.pdu.entity_type[0],
                )
            )
        return out

    def __len__(self) -> int:
        return len(self.entities)
