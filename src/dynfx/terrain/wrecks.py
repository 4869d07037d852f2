"""Destroyed things as terrain state: the wreck of a destroyed entity, kept as a destroyed object.

DIS says an entity is destroyed in two ways: a Detonation PDU with an entity-hit result naming it
as the target, or its own Entity State whose appearance damage bits (bits 3-4 of the general
appearance, IEEE 1278.1) read 3, "destroyed". The terrain manager then records the wreck as a
Create/Modify record -- object type vehicle hulk, appearance destroyed -- owned by the entity's own
site:application, so every host holds it, and a late joiner gets it through reconciliation, as it
gets a crater.

Each destroyed entity gets one wreck: :class:`WreckBook` remembers which record is whose. An entity
it does not remember (forgotten from the bounded book, or a terrain manager restarted from its
recorder) claims an unclaimed wreck of its own simulator whose footprint holds its location before
a new one is made, so the heartbeats of a destroyed entity never pile wrecks up.
"""

from __future__ import annotations

from collections import OrderedDict

from dynfx.dis.enums import Appearance, DetonationResult, EntityKind, ObjectType
from dynfx.terrain.matrix import HostKey, Pair, Record

EntityId = tuple[int, int, int]
ObjectKey = tuple[HostKey, int]  # (owner, object ID)

#: the Entity State general appearance's damage field: bits 3-4, 3 = destroyed
DAMAGE_SHIFT = 3
DAMAGE_MASK = 0b11
DAMAGE_DESTROYED = 3
#: Detonation results that destroy the target entity they name (as the exercise's targets explode)
WRECK_RESULTS = frozenset(
    {DetonationResult.ENTITY_IMPACT, DetonationResult.ENTITY_PROXIMATE_DETONATION}
)
#: platform domains whose wreck stays where the entity was destroyed (land, surface)
GROUND_DOMAINS = frozenset({1, 3})
#: entity kinds that leave a wreck besides platforms (cultural features, supplies)
WRECK_KINDS = frozenset({EntityKind.CULTURAL_FEATURE, EntityKind.SUPPLY})
#: the wreck's footprint: half its length and width, and its height (a main battle tank's hull)
HALF_SIZE_M = 3.5
HEIGHT_M = 2.5
#: destroyed entities the book remembers (least recently destroyed forgotten first)
BOOK_LIMIT = 65_536


def reported_destroyed(appearance: int) -> bool:
    """Whether an Entity State appearance says the entity is destroyed."""
    return (appearance >> DAMAGE_SHIFT) & DAMAGE_MASK == DAMAGE_DESTROYED


def leaves_wreck(entity_type: tuple[int, ...] | None) -> bool:
    """Whether a destroyed entity of ``entity_type`` leaves a wreck on the terrain: a land or
    surface platform, a cultural feature or a supply; an entity of a type not heard (None) is
    taken for one. A destroyed aircraft falls elsewhere, a munition or a person is no wreck."""
    if entity_type is None:
        return True
    kind, domain = entity_type[0], entity_type[1]
    if kind == EntityKind.PLATFORM:
        return domain in GROUND_DOMAINS
    return kind in WRECK_KINDS


def names_entity(entity: EntityId) -> bool:
    """Whether a Detonation's target entity ID names one entity (not 0 "none", not 65535 "all")."""
    return all(0 < v < 0xFFFF for v in entity)


def wreck_extents() -> tuple[Pair, Pair, Pair]:
    """A wreck's height, length and width extents (metres about its location)."""
    return (0.0, HEIGHT_M), (-HALF_SIZE_M, HALF_SIZE_M), (-HALF_SIZE_M, HALF_SIZE_M)


def is_wreck(rec: Record) -> bool:
    """Whether ``rec`` is a standing wreck: a destroyed vehicle hulk."""
    return rec.object_type == ObjectType.VEHICLE_HULK and rec.appearance == Appearance.DESTROYED


class WreckBook:
    """Which destroyed entity's wreck each wreck record is (bounded; see the module docstring)."""

    def __init__(self, limit: int = BOOK_LIMIT) -> None:
        self.limit = limit
        self._by_entity: OrderedDict[EntityId, ObjectKey | None] = OrderedDict()
        self._claimed: dict[ObjectKey, EntityId] = {}

    def known(self, entity: EntityId) -> bool:
        """Whether ``entity``'s destruction was handled already (a wreck, or none to make)."""
        return entity in self._by_entity

    def unclaimed(self, rec: Record | None, owner: HostKey) -> bool:
        """Whether ``rec`` is a wreck of ``owner`` that no remembered entity claims."""
        return (
            rec is not None
            and rec.owner == owner
            and is_wreck(rec)
            and (rec.owner, rec.object_id) not in self._claimed
        )

    def note(self, entity: EntityId, wreck: ObjectKey | None) -> None:
        """Remember ``entity`` as destroyed, with its wreck's key (None: it left none)."""
        self._by_entity[entity] = wreck
        if wreck is not None:
            self._claimed[wreck] = entity
        while len(self._by_entity) > self.limit:
            _, old = self._by_entity.popitem(last=False)
            if old is not None:
                self._claimed.pop(old, None)

    def __len__(self) -> int:
        return len(self._by_entity)
