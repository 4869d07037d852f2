"""What the terrain engines did or saw, for viewers, logs and tests (``engine.next_event()``).

One frozen class per kind; consumers dispatch on the class (``match ev: case Changed(): ...``).
"""

from __future__ import annotations

from dataclasses import dataclass

from dynfx.dis import PduType
from dynfx.sansio import Addr
from dynfx.terrain.frame import Vec3
from dynfx.terrain.matrix import Applied, HostKey, Record


@dataclass(frozen=True, slots=True)
class Changed:
    """A change entered the host matrix: made by the terrain manager, or received by a player
    live (``applied`` says what the matrix did with it: a stale or duplicate one changes nothing)."""

    record: Record
    pdu: PduType  # CREATE_MODIFY or DELETION
    applied: Applied


@dataclass(frozen=True, slots=True)
class CraterMade:
    """The terrain manager turned a detonation into a crater (after its :class:`Changed`)."""

    record: Record
    rule: str  # the damage table rule that matched


@dataclass(frozen=True, slots=True)
class Refused:
    """The terrain manager refused a new object: ``reason`` is also counted in ``stats.drops``."""

    owner: HostKey
    reason: str


@dataclass(frozen=True, slots=True)
class Reset:
    """A player lost track of a host (a Reply ID far behind) and starts it afresh."""

    host: HostKey


@dataclass(frozen=True, slots=True)
class Reconciled:
    """A player holds every change up to each known host's head: no holes are left."""

    hosts: int


@dataclass(frozen=True, slots=True)
class TerrainManagerLearnt:
    """A player learnt the terrain manager's transport address from its Reply ID."""

    addr: Addr


@dataclass(frozen=True, slots=True)
class Launched:
    """A player fired a missile (entity number ``number``) at ``target`` (local frame)."""

    number: int
    target: Vec3


@dataclass(frozen=True, slots=True)
class Detonated:
    """A player's missile ``number`` detonated at ``location`` (local frame)."""

    number: int
    location: Vec3


Event = (
    Changed
    | CraterMade
    | Refused
    | Reset
    | Reconciled
    | TerrainManagerLearnt
    | Launched
    | Detonated
)
