"""The damage table: JSON rules (built in and ``--damage FILE``), first match wins."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from dynfx.dis import (
    Appearance,
    BurstDescriptor,
    Detonation,
    DetonationResult,
    Header,
    ObjectType,
    encode_pdu,
)
from dynfx.errors import UserError
from dynfx.terrain.damage import CRATER_RESULTS, IMPACT_RESULTS, DamageTable
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.missile import MISSILE_TYPE, WARHEAD_HE

SHELL = (2, 9, 225, 2, 14, 1, 0)  # 155 mm HE artillery
ROCKET = (2, 1, 222, 6, 1, 0, 0)  # a munition no built-in rule names (category 6)


def wall() -> float:
    return 0.0


def _write(tmp_path: Path, doc: object) -> Path:
    p = tmp_path / "rules.json"
    p.write_text(json.dumps(doc))
    return p


def test_the_built_in_table_picks_by_munition_and_warhead_and_scales_with_quantity() -> None:
    t = DamageTable.default()
    c = t.crater(MISSILE_TYPE, WARHEAD_HE, 1)
    assert c is not None and (c.rule, c.diameter_m, c.depth_m) == ("guided missile HE", 6.0, 1.5)
    eight = t.crater(MISSILE_TYPE, WARHEAD_HE, 8)
    assert eight is not None and eight.diameter_m == pytest.approx(12.0)  # cube root of 8
    shell = t.crater(SHELL, WARHEAD_HE, 1)
    assert shell is not None and shell.rule == "HE artillery 155 mm"
    other = t.crater(ROCKET, 0, 1)
    assert other is not None and other.rule == "default crater (the thesis's)"
    assert t.impact(ObjectType.BUILDING, Appearance.INTACT, 0) == Appearance.DAMAGED
    assert t.impact(ObjectType.BUILDING, Appearance.DAMAGED, 0) == Appearance.FLAMING
    assert t.impact(ObjectType.BUILDING, Appearance.DESTROYED, 0) is None  # nothing left to do


def test_detonation_results_that_crater_and_that_damage() -> None:
    assert sorted(CRATER_RESULTS) == [3, 4]  # ground impact, ground proximate
    assert sorted(IMPACT_RESULTS) == [1, 2, 5, 22, 23]


def test_user_rules_come_first_and_the_built_in_ones_still_apply(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        {
            "craters": [
                {"name": "big rocket", "munition": "2.1.222.6.*.*.*", "warhead": "*",
                 "diameter_m": 30.0, "depth_m": 5.0, "material": 3},
                {"name": "dud shells", "munition": "2.9.225.2.14.*.*", "warhead": 1000,
                 "diameter_m": 0, "depth_m": 0},
            ],
            "impacts": [{"name": "one hit destroys", "object_type": 4, "from": [1], "to": 6}],
        },
    )  # fmt: skip
    t = DamageTable.load(path)
    rocket = t.crater(ROCKET, 0, 1)
    assert rocket is not None and (rocket.rule, rocket.diameter_m, rocket.material) == (
        "big rocket",
        30.0,
        3,
    )
    shell = t.crater(SHELL, WARHEAD_HE, 1)
    assert shell is not None and shell.rule == "dud shells" and shell.diameter_m == 0.0
    guided = t.crater(MISSILE_TYPE, WARHEAD_HE, 1)
    assert guided is not None and guided.rule == "guided missile HE"  # built in
    assert t.impact(ObjectType.BUILDING, Appearance.INTACT, 0) == Appearance.DESTROYED
    assert t.impact(ObjectType.BRIDGE, Appearance.INTACT, 0) == Appearance.DESTROYED  # built in


def test_the_terrain_manager_applies_the_damage_rules_it_is_given(tmp_path: Path) -> None:
    path = _write(
        tmp_path,
        {
            "craters": [{"name": "big rocket", "munition": "2.1.222.6.*.*.*", "diameter_m": 30.0,
                         "depth_m": 5.0, "material": 3}],
            "impacts": [{"name": "one hit destroys", "object_type": 4, "from": [1], "to": 6}],
        },
    )  # fmt: skip
    tm = TerrainManager(ManagerConfig(1, 1), wall=wall, damage=DamageTable.load(path))
    building = tm.create_random_object()
    assert building is not None
    where = tm.frame.point_to_ecef((building.location[0], building.location[1], 0.0))
    open_ground = tm.frame.point_to_ecef((50.0, 50.0, 0.0))

    def detonate(at: tuple[float, float, float], result: DetonationResult) -> None:
        det = Detonation(
            firing_entity_id=(1, 10, 1),
            location=at,
            burst_descriptor=BurstDescriptor(munition_type=ROCKET, quantity=1),
            detonation_result=result,
        )
        tm.receive_datagram(encode_pdu(det, Header()), ("127.0.0.10", 3000), 0.0)

    detonate(open_ground, DetonationResult.AIR_BURST)
    detonate(open_ground, DetonationResult.NONE_OR_DUD)
    assert tm.craters == 0 and len(tm.matrix) == 1  # results that change nothing
    detonate(open_ground, DetonationResult.GROUND_PROXIMATE_DETONATION)
    assert tm.craters == 1
    crater = next(r for r in tm.matrix.visible() if r.object_type == ObjectType.CRATER)
    assert crater.length == (-15.0, 15.0) and crater.height == (-5.0, 0.0)  # the user's rule
    assert crater.object_material == 3 and crater.owner == (1, 10)
    detonate(where, DetonationResult.ENTITY_IMPACT)
    hit = tm.matrix.get(building.owner, building.object_id)
    assert hit is not None and hit.appearance == Appearance.DESTROYED and tm.craters == 1


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        (b"\xff\xfe\x00", "not a text file"),  # was a UnicodeDecodeError traceback
        (b'{"craters": ', "not JSON (line 1"),
        (b"[1, 2]", "expected a JSON object"),
        (b'{"craters": 5}', "'craters' must be a list"),  # was a TypeError traceback
        (b'{"impacts": {"a": 1}}', "'impacts' must be a list"),
        (b'{"craters": [7]}', "craters[0]: expected an object"),
        (b'{"craters": [{"munition": "2.1.*", "diameter_m": 1, "depth_m": 1}]}', "7 dot-separated"),
        (b'{"craters": [{"munition": "2.x.*.*.*.*.*", "diameter_m": 1, "depth_m": 1}]}',
         "neither a number"),
        (b'{"craters": [{"munition": 2, "diameter_m": 1, "depth_m": 1}]}', "must be a string"),
        (b'{"craters": [{"diameter_m": -1, "depth_m": 1}]}', "diameter_m: expected a non-negative"),
        (b'{"craters": [{"diameter_m": 1}]}', "depth_m: expected a non-negative number, got None"),
        (b'{"craters": [{"diameter_m": 1, "depth_m": 1, "warhead": 1.5}]}', "warhead: expected"),
        (b'{"impacts": [{"from": [1, "two"], "to": 2}]}', "from: expected a list of appearance"),
        (b'{"impacts": [{"from": [true], "to": 2}]}', "from: expected a list of appearance"),
        (b'{"impacts": [{"from": [1]}]}', "to: expected a whole number, got None"),
        (b'{"impacts": [{"from": [1], "to": "*"}]}', "to: expected a whole number"),  # was 0
    ],
)  # fmt: skip
def test_bad_rules_files_are_one_clear_user_error(
    tmp_path: Path, content: bytes, needle: str
) -> None:
    path = tmp_path / "rules.json"
    path.write_bytes(content)
    with pytest.raises(UserError) as err:
        DamageTable.load(path)
    assert needle in str(err.value) and str(path) in str(err.value), str(err.value)


def test_a_missing_rules_file_is_a_user_error(tmp_path: Path) -> None:
    with pytest.raises(UserError, match="--damage .*missing.json: cannot read"):
        DamageTable.load(tmp_path / "missing.json")


def test_the_terrain_manager_command_refuses_a_bad_damage_file_in_one_line(tmp_path: Path) -> None:
    path = tmp_path / "rules.json"
    path.write_bytes(b'{"craters": 5}')
    r = subprocess.run(
        [sys.executable, "-m", "dynfx", "terrain-manager", "--site", "1", "--host", "1",
         "--bind", "127.0.0.1:0", "--peer", "127.0.0.1:9", "--headless", "--duration", "0",
         "--damage", str(path)],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert (
        r.stderr.strip().splitlines() == [r.stderr.strip()]
        and "'craters' must be a list" in r.stderr
    )
