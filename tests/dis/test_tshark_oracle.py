"""Our decoded Entity State, Fire, Detonation and Environmental Process fields agree with tshark's DIS dissector on real
third-party captures (tshark is an independent implementation; the project's set-up installs it)."""

from __future__ import annotations

import math
import shutil
import subprocess
from pathlib import Path
from typing import Any

import pytest

from dynfx.dis import (
    Decoded,
    Detonation,
    EntityState,
    EnvironmentalProcess,
    Fire,
    decode_datagram,
)
from dynfx.dis.pcap import read_capture
from dynfx.dis.timestamp import from_dis

TSHARK = shutil.which("tshark")
pytestmark = pytest.mark.skipif(
    TSHARK is None, reason="tshark is not installed (apt-get install tshark; make setup does it)"
)

XYZ = ("x", "y", "z")
COMMON = [
    "frame.number",
    "dis.proto_ver",
    "dis.exer_id",
    "dis.pdu_type",
    "dis.proto_fam",
    "dis.pdu_length",
    "dis.timestamp",
]
IDS = ["dis.entity_id_site", "dis.entity_id_application", "dis.entity_id_entity"]
TYPE = [
    "dis.entityKind",
    "dis.entityDomain",
    "dis.country",
    "dis.subcategory",
    "dis.specific",
    "dis.extra",
]
BURST = ["dis.warhead", "dis.fuse", "dis.quality", "dis.rate"]
ENVIRONMENT_TYPE = [
    f"dis.environmental.{n}"
    for n in ("kind", "domain", "class", "category", "subcategory", "specific", "extra")
]
ENVIRONMENTAL = ENVIRONMENT_TYPE + [
    f"dis.environmental.{n}"
    for n in ("model_type", "environment_status_last", "number_of_environment_records",
              "sequence_number")
]  # fmt: skip
FIELDS = (
    COMMON + IDS + TYPE + BURST + ENVIRONMENTAL + [
        "dis.force_id", "dis.num_articulation_params", "dis.appearance", "dis.capabilities",
        "dis.entity_marking", "dis.entity_marking_character_set",
        "dis.site", "dis.application", "dis.event_number",
        "dis.fire.mission_index", "dis.range", "dis.detonation.result",
    ]
    + [f"dis.{v}.{a}" for v in ("entity_linear_velocity", "entity_location", "entity_linear_acceleration",
                               "entity_angular_velocity", "fire.location", "detonation.location",
                               "linear_velocity") for a in XYZ]
    + [f"dis.entity_orientation.{a}" for a in ("psi", "theta", "phi")]
)  # fmt: skip


def tshark_rows(path: Path) -> dict[int, dict[str, list[str]]]:
    assert TSHARK is not None
    cmd = [TSHARK, "-r", str(path), "-d", "udp.port==3000,dis", "-T", "fields", "-E", "separator=\t",
           "-E", "occurrence=a", "-E", "aggregator=|"]  # fmt: skip
    for f in FIELDS:
        cmd += ["-e", f]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True, timeout=120).stdout
    rows = {}
    for line in out.splitlines():
        cells = line.split("\t")
        row = {f: (c.split("|") if c else []) for f, c in zip(FIELDS, cells, strict=True)}
        rows[int(row["frame.number"][0])] = row
    return rows


def close(ours: float, theirs: str, single: bool) -> bool:
    t = float(theirs)
    if math.isnan(ours):
        return math.isnan(t)
    # tshark prints float32 with 6 significant digits (%g) and doubles with 15: ours, printed the
    # same way, must be the same number
    return float(format(ours, ".6g" if single else ".15g")) == t


def ints(row: dict[str, list[str]], name: str) -> list[int]:
    return [int(v, 0) for v in row[name]]


def check_vec(
    row: dict[str, list[str]], prefix: str, vec: tuple[float, ...], single: bool, k: int = 0
) -> None:
    for axis, v in zip(XYZ, vec, strict=True):
        got = row[f"{prefix}.{axis}"]
        assert close(v, got[k], single), (prefix, axis, v, got)


def check_common(row: dict[str, list[str]], item: Decoded) -> None:
    h = item.header
    assert ints(row, "dis.proto_ver") == [h.protocol_version]
    assert ints(row, "dis.exer_id") == [h.exercise_id]
    assert ints(row, "dis.pdu_type") == [h.pdu_type]
    assert ints(row, "dis.proto_fam") == [h.protocol_family]
    assert ints(row, "dis.pdu_length") == [h.length]
    assert abs(float(row["dis.timestamp"][0]) - from_dis(h.timestamp)[0]) < 2e-6


def check_entity_state(row: dict[str, list[str]], p: EntityState) -> None:
    assert ints(row, "dis.entity_id_site") == [p.entity_id[0]]
    assert ints(row, "dis.entity_id_application") == [p.entity_id[1]]
    assert ints(row, "dis.entity_id_entity") == [p.entity_id[2]]
    assert ints(row, "dis.force_id") == [p.force_id]
    assert ints(row, "dis.num_articulation_params") == [len(p.variable_parameters)]
    for i, name in enumerate(("dis.entityKind", "dis.entityDomain", "dis.country")):
        assert ints(row, name)[:2] == [p.entity_type[i], p.alternative_entity_type[i]]
    for i, name in ((4, "dis.subcategory"), (5, "dis.specific"), (6, "dis.extra")):
        assert ints(row, name)[:2] == [p.entity_type[i], p.alternative_entity_type[i]]
    check_vec(row, "dis.entity_linear_velocity", p.linear_velocity, True)
    check_vec(row, "dis.entity_location", p.location, False)
    for axis, v in zip(("psi", "theta", "phi"), p.orientation, strict=True):
        assert close(v, row[f"dis.entity_orientation.{axis}"][0], True)
    assert ints(row, "dis.appearance") == [p.appearance]
    # Wireshark files the dead-reckoning algorithm under the marking character set's name
    assert ints(row, "dis.entity_marking_character_set") == [
        p.dead_reckoning.algorithm,
        p.marking.character_set,
    ]
    check_vec(row, "dis.entity_linear_acceleration", p.dead_reckoning.linear_acceleration, True)
    check_vec(row, "dis.entity_angular_velocity", p.dead_reckoning.angular_velocity, True)
    if p.marking.character_set == 1:  # tshark shows the text of ASCII markings only
        assert row["dis.entity_marking"] == ([p.marking.string] if p.marking.string else [])
    assert ints(row, "dis.capabilities") == [p.capabilities]


def check_warfare(row: dict[str, list[str]], p: Fire | Detonation) -> None:
    ids = [p.firing_entity_id, p.target_entity_id, p.munition_id]
    for i, name in enumerate(IDS):  # variable parameter records may add more entity IDs after these
        assert ints(row, name)[:3] == [e[i] for e in ids]
    assert ints(row, "dis.site") == [p.event_id[0]]
    assert ints(row, "dis.application") == [p.event_id[1]]
    assert ints(row, "dis.event_number") == [p.event_id[2]]
    b = p.burst_descriptor
    for i, name in enumerate(("dis.entityKind", "dis.entityDomain", "dis.country")):
        assert ints(row, name)[:1] == [b.munition_type[i]]
    assert ints(row, "dis.subcategory")[:1] == [b.munition_type[4]]
    assert [ints(row, n)[0] for n in BURST] == [b.warhead, b.fuse, b.quantity, b.rate]
    if isinstance(p, Fire):
        assert ints(row, "dis.fire.mission_index") == [p.fire_mission_index]
        check_vec(row, "dis.fire.location", p.location, False)
        check_vec(row, "dis.linear_velocity", p.velocity, True)
        assert close(p.range, row["dis.range"][0], True)
    else:
        check_vec(row, "dis.detonation.location", p.location, False)
        check_vec(row, "dis.linear_velocity", p.velocity, True)
        check_vec(row, "dis.entity_location", p.entity_location, True)
        assert ints(row, "dis.detonation.result") == [p.detonation_result]
        assert ints(row, "dis.num_articulation_params") == [len(p.variable_parameters)]


def check_environmental(row: dict[str, list[str]], p: EnvironmentalProcess) -> None:
    assert [ints(row, n)[0] for n in IDS] == list(p.environmental_process_id)
    assert [ints(row, n)[0] for n in ENVIRONMENT_TYPE] == list(p.environment_type)
    assert ints(row, "dis.environmental.model_type") == [p.model_type]
    # tshark names both status bits (0: last, 1: on) "environment_status_last"
    status = p.environment_status
    assert ints(row, "dis.environmental.environment_status_last") == [status & 1, status >> 1 & 1]
    assert ints(row, "dis.environmental.number_of_environment_records") == [len(p.records)]
    assert ints(row, "dis.environmental.sequence_number") == [p.sequence_number]


def test_fields_agree_with_tshark(shared_data: Path) -> None:
    checked = dict.fromkeys(("entity_state", "fire", "detonation", "environmental_process"), 0)
    for path in sorted((shared_data / "dis").glob("*.pcap")):
        rows = tshark_rows(path)
        for d in read_capture(path.read_bytes()).datagrams:
            items = decode_datagram(d.payload)
            first: Any = items[0] if items else None
            if not isinstance(first, Decoded) or first.name not in checked:
                continue  # tshark dissects only the first PDU of a bundle
            row = rows[d.frame]
            check_common(row, first)
            if isinstance(first.pdu, EntityState):
                check_entity_state(row, first.pdu)
            elif isinstance(first.pdu, EnvironmentalProcess):
                check_environmental(row, first.pdu)
            else:
                check_warfare(row, first.pdu)
            checked[first.name] += 1
    assert checked == {
        "entity_state": 163, "fire": 3, "detonation": 2, "environmental_process": 36,
    }  # fmt: skip
