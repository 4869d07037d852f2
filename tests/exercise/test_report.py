"""Exercise report figures, plan validation, targets and identical explosions — no processes."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from dynfx.errors import UserError
from dynfx.exercise.plan import ExercisePlan
from dynfx.exercise.report import (
    WIRE_OVERHEAD_BYTES,
    Datagram,
    render_html,
    traffic_summary,
    wire_bytes,
    write_report,
)
from dynfx.exercise.targets import Target, place_targets, target_egg


def test_wire_bytes_count_ethernet_framing_and_the_minimum_frame() -> None:
    # a 92-byte Create/Modify: 92 + 8 UDP + 20 IP + 14 MAC + 4 FCS + 8 preamble + 12 gap
    assert wire_bytes(92) == 92 + 66
    assert WIRE_OVERHEAD_BYTES == 66
    # a 1-byte payload still fills the 46-byte minimum IP packet (18 bytes of padding)
    assert wire_bytes(1) == 46 - 28 + 66


def test_traffic_summary_shares_of_ethernet_by_hand() -> None:
    # two hosts sending 30 Create/Modify PDUs a second each for 10 s (the thesis's first test)
    dgs = [
        Datagram(t / 60.0, ("127.0.0.1", 3000), ("127.0.0.2", 3000), b"\0" * 92) for t in range(600)
    ]
    s = traffic_summary(dgs, 10.0, [["CreateModify"]] * 600)
    bits = 600 * (92 + 66) * 8
    assert s["bytes_on_wire"] == 600 * 158
    assert s["share_10mbit_percent"] == pytest.approx(100 * bits / 10.0 / 10e6)
    assert s["share_1gbit_percent"] == pytest.approx(100 * bits / 10.0 / 1e9)
    assert s["pdus_by_type"] == {"CreateModify": 600}
    assert sum(s["pdu_rate"]["by_type"]["CreateModify"]) == 600
    assert s["pdu_rate"]["by_type"]["CreateModify"][0] == 60


def test_report_files_and_page(tmp_path: Path) -> None:
    frames = [
        {
            "frame": i,
            "frame_ms": 30.0 + i,
            "simulate_ms": 1.0,
            "sync_ms": 2.0,
            "draw_ms": 20.0,
            "wall_s": i / 30,
        }
        for i in range(20)
    ]
    doc = {
        "exercise": {"players": 3},
        "verdict": {"terrain identical on every host": True, "late joiner converged": False},
        "traffic": traffic_summary([], 1.0, []),
        "frames": {"summary": {"mean_fps": 30.0}, "samples": frames},
        "hosts": [{"name": "player-1", "terrain_digest": "ab" * 32}],
    }
    j, h = write_report(doc, tmp_path)
    page = h.read_text()
    assert "late joiner converged" in page and ">NO<" in page and ">yes<" in page
    assert (tmp_path / "frame_time.png").stat().st_size > 1000
    assert json.loads(j.read_text())["plots"]["frame_time"] == "frame_time.png"
    assert "<img src='frame_time.png'" in render_html(json.loads(j.read_text()))


@pytest.mark.parametrize(
    "kwargs, flag",
    [
        ({"players": 0}, "--players"),
        ({"loss": 1.0}, "--loss"),
        ({"duration_s": 0.0}, "--duration"),
        ({"address_base": "10.0.0.1"}, "127.0.0.0/8"),
        ({"address_base": "nonsense"}, "--address-base"),
        ({"fire_interval_s": 0.0}, "--fire-interval"),
        ({"late_join_s": -1.0}, "--late-join"),
    ],
)
def test_plan_refuses_bad_settings(kwargs: dict, flag: str) -> None:
    with pytest.raises(UserError, match=flag):
        ExercisePlan(**kwargs)


def test_a_plan_file_with_bad_settings_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "plan.json"
    path.write_text(json.dumps({"players": 0}))
    with pytest.raises(UserError, match=r"plan\.json: not a dynfx exercise plan \(--players"):
        ExercisePlan.load(path)


def test_plan_addresses_round_trip_and_stay_distinct(tmp_path: Path) -> None:
    targets = tuple(place_targets(3, ["m.egg"], 7, 1, (5000.0, 5000.0), 1000.0))
    plan = ExercisePlan(players=4, targets=targets, address_base="127.0.5.10")
    peers = plan.peers()
    assert len(set(peers)) == len(peers) == 1 + 4 + 2
    assert plan.terrain_manager == ("127.0.5.10", 3000) and plan.tap == ("127.0.5.16", 3000)
    again = ExercisePlan.load(plan.save(tmp_path / "plan.json"))
    assert again == plan
    assert place_targets(3, ["m.egg"], 7, 1, (5000.0, 5000.0), 1000.0) == list(targets)
    assert all(isinstance(t, Target) and abs(t.position[0] - 5000) <= 1000 for t in targets)


def test_target_model_is_plated_boxes_facing_outwards(tmp_path: Path) -> None:
    from dynfx.exercise.targets import _BOXES, write_target_model
    from dynfx.viewer.models import load_explodable

    egg = target_egg()
    assert "Z-up" in egg
    form = load_explodable(write_target_model(tmp_path / "target.egg"))
    assert form.num_quads == egg.count("<Polygon>") > 5 * 6, "faces are cut into plates"
    centres, normals = form.centroids(), form.normals()

    def on_face_facing_out(c: np.ndarray, n: np.ndarray) -> bool:
        for _, centre, half, _ in _BOXES:
            d = c - np.asarray(centre)
            axis = int(np.argmax(np.abs(n)))
            on_face = abs(abs(d[axis]) - half[axis]) < 1e-3
            outwards = np.sign(d[axis]) == np.sign(n[axis])
            if on_face and outwards and all(abs(d[i]) <= half[i] + 1e-3 for i in range(3)):
                return True
        return False

    assert all(on_face_facing_out(c, n) for c, n in zip(centres, normals, strict=True))


def test_same_detonation_same_fragments_on_two_hosts() -> None:
    from dynfx.dis import Detonation
    from dynfx.dis.enums import DetonationResult
    from dynfx.exercise.blasts import TargetExplosions
    from dynfx.explosions.form import GeoSet, Primitive, convert
    from dynfx.terrain.frame import Frame

    # a 1 m cube of 12 triangles standing on the ground
    c = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], dtype=np.float64)
    faces = [
        (0, 1, 3),
        (0, 3, 2),
        (4, 6, 7),
        (4, 7, 5),
        (0, 4, 5),
        (0, 5, 1),
        (2, 3, 7),
        (2, 7, 6),
        (0, 2, 6),
        (0, 6, 4),
        (1, 5, 7),
        (1, 7, 3),
    ]
    geoset = GeoSet(
        primitive=Primitive.TRIANGLES, coords=c, index=np.array(faces, dtype=np.int64).ravel()
    )
    form = convert([geoset])
    target = Target((1, 100, 1), (500.0, 600.0, 0.0), 30.0, "cube")
    frame = Frame()
    det = Detonation(
        firing_entity_id=(1, 2, 1),
        target_entity_id=(1, 100, 1),
        munition_id=(1, 2, 5),
        event_id=(1, 2, 9),
        location=frame.point_to_ecef((500.3, 600.2, 0.5)),
        detonation_result=DetonationResult.ENTITY_IMPACT,
    )
    a = TargetExplosions((target,), {"cube": form}, frame=frame)
    b = TargetExplosions((target,), {"cube": form}, frame=Frame())
    ea, eb = a.observe(det, now=3.0), b.observe(det, now=99.0)
    assert ea is not None and eb is not None and ea.digest == eb.digest
    assert a.observe(det, now=4.0) is None, "one explosion per target"
    other = TargetExplosions((target,), {"cube": form}, frame=frame)
    from dataclasses import replace

    ec = other.observe(replace(det, event_id=(1, 2, 10)), now=0.0)
    assert ec is not None and ec.digest != ea.digest, "the event ID seeds the fragments"
    miss = TargetExplosions((target,), {"cube": form}, frame=frame)
    assert (
        miss.observe(replace(det, detonation_result=DetonationResult.GROUND_IMPACT), now=0.0)
        is None
    )
    near = TargetExplosions((target,), {"cube": form}, frame=frame)
    proximate = DetonationResult.ENTITY_PROXIMATE_DETONATION
    en = near.observe(replace(det, detonation_result=proximate), now=0.0)
    assert en is not None and en.digest == ea.digest, "a proximate detonation explodes it too"
    assert near.digests() == {"1:100:1": ea.digest}
    assert miss.observe(replace(det, target_entity_id=(1, 100, 2)), now=0.0) is None
    a.advance(3.0 + 1.0)
    assert a.explosions[(1, 100, 1)].state.step == 120
