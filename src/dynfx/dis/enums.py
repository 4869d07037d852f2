"""Every enumeration dynfx puts on the wire, in one place.

The thesis's draft DIS 3.0 Destructible Entity PDUs never received public type numbers, so dynfx
uses the experimental range 230-235, clear of the values seen in the wild (129-135, 137, 140-144,
150-153, 155-157, 160-161, 170, 201). Appearance 0 means deleted (thesis); the other appearance,
object type and material values are dynfx's own, listed in docs/dis.md. Receivers accept any value
of the field's width (a newer peer may send more), the enumerations only name the known ones.
"""

from __future__ import annotations

from enum import IntEnum, IntFlag


class PduType(IntEnum):
    OTHER = 0
    ENTITY_STATE = 1
    FIRE = 2
    DETONATION = 3
    COLLISION = 4
    SERVICE_REQUEST = 5
    RESUPPLY_OFFER = 6
    RESUPPLY_RECEIVED = 7
    RESUPPLY_CANCEL = 8
    REPAIR_COMPLETE = 9
    REPAIR_RESPONSE = 10
    CREATE_ENTITY = 11
    REMOVE_ENTITY = 12
    START_RESUME = 13
    STOP_FREEZE = 14
    ACKNOWLEDGE = 15
    ACTION_REQUEST = 16
    ACTION_RESPONSE = 17
    DATA_QUERY = 18
    SET_DATA = 19
    DATA = 20
    EVENT_REPORT = 21
    COMMENT = 22
    ELECTROMAGNETIC_EMISSION = 23
    DESIGNATOR = 24
    TRANSMITTER = 25
    SIGNAL = 26
    RECEIVER = 27
    IFF = 28
    UNDERWATER_ACOUSTIC = 29
    SUPPLEMENTAL_EMISSION = 30
    INTERCOM_SIGNAL = 31
    INTERCOM_CONTROL = 32
    AGGREGATE_STATE = 33
    IS_GROUP_OF = 34
    TRANSFER_OWNERSHIP = 35
    IS_PART_OF = 36
    MINEFIELD_STATE = 37
    MINEFIELD_QUERY = 38
    MINEFIELD_DATA = 39
    MINEFIELD_RESPONSE_NACK = 40
    ENVIRONMENTAL_PROCESS = 41
    GRIDDED_DATA = 42
    POINT_OBJECT_STATE = 43
    LINEAR_OBJECT_STATE = 44
    AREAL_OBJECT_STATE = 45
    TSPI = 46
    APPEARANCE = 47
    ARTICULATED_PARTS = 48
    ATTRIBUTE = 72
    # dynfx: the thesis's six Destructible Entity PDUs (experimental range)
    CREATE_MODIFY = 230
    DELETION = 231
    REQUEST_ID = 232
    REPLY_ID = 233
    REQUEST_OBJECT = 234
    REPLY_OBJECT = 235


DESTRUCTIBLE_TYPES = frozenset(range(230, 236))


class ProtocolFamily(IntEnum):
    OTHER = 0  # also what dynfx writes for the Destructible Entity PDUs (the thesis's "unused")
    ENTITY_INFORMATION = 1
    WARFARE = 2
    LOGISTICS = 3
    RADIO_COMMUNICATIONS = 4
    SIMULATION_MANAGEMENT = 5
    DISTRIBUTED_EMISSION_REGENERATION = 6
    ENTITY_MANAGEMENT = 7
    MINEFIELD = 8
    SYNTHETIC_ENVIRONMENT = 9
    SIMULATION_MANAGEMENT_RELIABLE = 10
    LIVE_ENTITY = 11
    NON_REAL_TIME = 12
    INFORMATION_OPERATIONS = 13


class Appearance(IntEnum):
    """Appearance of a destructible entity (32-bit field). 0 = deleted, as the thesis says."""

    DELETED = 0
    INTACT = 1
    DAMAGED = 2
    SMOKING = 3
    FLAMING = 4
    BURNT = 5
    DESTROYED = 6


class ObjectType(IntEnum):
    """What a destructible entity is (16-bit field)."""

    OTHER = 0
    CRATER = 1
    BERM = 2
    DITCH = 3
    BUILDING = 4
    BRIDGE = 5
    TREE = 6
    RUBBLE = 7
    ROAD = 8
    WALL = 9
    VEHICLE_HULK = 10


class Material(IntEnum):
    """What a destructible entity is built of (16-bit field)."""

    OTHER = 0
    SOIL = 1
    SAND = 2
    ROCK = 3
    CONCRETE = 4
    WOOD = 5
    STEEL = 6
    ASPHALT = 7
    WATER = 8
    MUD = 9
    GRASS = 10
    BRICK = 11


class DetonationResult(IntEnum):
    """IEEE 1278.1 detonation result (SISO-REF-010), the values dynfx reads and writes."""

    OTHER = 0
    ENTITY_IMPACT = 1
    ENTITY_PROXIMATE_DETONATION = 2
    GROUND_IMPACT = 3
    GROUND_PROXIMATE_DETONATION = 4
    DETONATION = 5
    NONE_OR_DUD = 6
    HE_HIT_SMALL = 7
    HE_HIT_MEDIUM = 8
    HE_HIT_LARGE = 9
    ARMOR_PIERCING_HIT = 10
    DIRT_BLAST_SMALL = 11
    DIRT_BLAST_MEDIUM = 12
    DIRT_BLAST_LARGE = 13
    WATER_BLAST_SMALL = 14
    WATER_BLAST_MEDIUM = 15
    WATER_BLAST_LARGE = 16
    AIR_HIT = 17
    BUILDING_HIT_SMALL = 18
    BUILDING_HIT_MEDIUM = 19
    BUILDING_HIT_LARGE = 20
    MINE_CLEARING_LINE_CHARGE = 21
    ENVIRONMENT_OBJECT_IMPACT = 22
    ENVIRONMENT_OBJECT_PROXIMATE_DETONATION = 23
    WATER_IMPACT = 24
    AIR_BURST = 25


class DeadReckoningAlgorithm(IntEnum):
    """IEEE 1278.1 dead-reckoning algorithms: F/R = fixed/rotating, P/V = position/velocity,
    W/B = world/body coordinates."""

    OTHER = 0
    STATIC = 1
    FPW = 2
    RPW = 3
    RVW = 4
    FVW = 5
    FPB = 6
    RPB = 7
    RVB = 8
    FVB = 9


class ForceId(IntEnum):
    OTHER = 0
    FRIENDLY = 1
    OPPOSING = 2
    NEUTRAL = 3


class EntityKind(IntEnum):
    """The kind of an entity type, its first field (SISO-REF-010)."""

    OTHER = 0
    PLATFORM = 1
    MUNITION = 2
    LIFE_FORM = 3
    ENVIRONMENTAL = 4
    CULTURAL_FEATURE = 5
    SUPPLY = 6
    RADIO = 7
    EXPENDABLE = 8
    SENSOR_EMITTER = 9


class EntityAppearance(IntFlag):
    """Bits of the Entity State PDU's 32-bit appearance that dynfx reads and writes."""

    DEACTIVATED = 1 << 23  # the entity has left the exercise (IEEE 1278.1 general appearance)


def pdu_name(pdu_type: int) -> str:
    """The enumeration's name in lower case (``entity_state``), or ``type_<n>`` when unknown."""
    try:
        return PduType(pdu_type).name.lower()
    except ValueError:
        return f"type_{pdu_type}"
