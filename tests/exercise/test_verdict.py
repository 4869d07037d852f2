"""The exercise's verdicts on synthetic host summaries: each check comes out False for the fault it
is there to catch, and the report document keeps its keys."""

from __future__ import annotations

import copy
from dataclasses import replace
from typing import Any

import pytest

from dynfx.dis.enums import Appearance, ObjectType
from dynfx.exercise.plan import ExercisePlan
from dynfx.exercise.verdict import (
    CONVERGED_ON_EVIDENCE,
    CRATERS_MADE,
    EXPLOSIONS_IDENTICAL,
    GROUND_IDENTICAL,
    LATE_JOINER_CONVERGED,
    TARGETS_EXPLODED,
    TERRAIN_IDENTICAL,
    Gathered,
    compare_explosions,
    count_craters,
    late_joiner,
    report_doc,
    terrain_differences,
    terrain_manager_host,
)

T0 = 1000.0  # the exercise's start on the hosts' monotonic clock
TM_DIGEST = "d" * 64
GROUND = "g" * 64  # the height field's digest (ground and craters)
BOOM = "1:100:1"


def record(object_type: int, appearance: int, oid: int = 1, seq: int = 1) -> dict[str, Any]:
    return {"sequence": {"site": 1, "host": 2, "number": seq}, "object_id": oid,
            "object_type": object_type, "appearance": appearance}  # fmt: skip


#: the terrain manager's records in ``gathered()`` as (site, host, object ID, sequence number)
TM_RECORDS = [[1, 2, 1, 3], [1, 2, 2, 2], [1, 2, 3, 1]]


def player(name: str, *, late: bool = False, **over: Any) -> dict[str, Any]:
    doc: dict[str, Any] = {
        "name": name,
        "role": "player",
        "address": "127.0.0.11:3000",
        "late": late,
        "joined_at": T0 + (4.0 if late else 0.1),
        "reconciled_at": [T0 + 5.0, T0 + 7.0] if late else [T0 + 2.0],
        "catch_up": {
            "seconds": 0.8,
            "request_id_sent": 1,
            "request_object_sent": 2,
            "reply_object_pdus_received": 3,
        },
        "terrain_digest": TM_DIGEST,
        "heightfield_digest": GROUND,
        "explosion_digests": {} if late else {BOOM: "e1"},
        "explosion_times": {} if late else {BOOM: 6.0},
    }
    doc.update(over)
    return doc


def gathered(**over: Any) -> Gathered:
    """A good exercise: one crater everywhere, one target exploded alike on every early host."""
    g = Gathered(
        tm_dump={
            "hosts": [
                {
                    "site": 1,
                    "host": 1,
                    "records": [
                        record(ObjectType.CRATER, Appearance.INTACT, 1, 3),
                        record(ObjectType.CRATER, Appearance.DELETED, 2, 2),  # filled in again
                        record(ObjectType.BUILDING, Appearance.DAMAGED, 3, 1),
                    ],
                }
            ],
            "digest": TM_DIGEST,
        },
        tm_summary={
            "heightfield_digest": GROUND,
            "stats": {
                "pdus_out": {"reply_id": 2, "create_modify": 3},
                "pdus_in": {"request_id": 4},
            },
        },  # fmt: skip
        tm_address="127.0.0.10:3000",
        players=[("player-1", player("player-1")), ("player-2", player("player-2", late=True))],
        view={
            "name": "view",
            "role": "view",
            "late": False,
            "terrain_digest": TM_DIGEST,
            "heightfield_digest": GROUND,
            "explosion_digests": {BOOM: "e1"},
            "explosion_times": {BOOM: 6.2},
        },  # fmt: skip
        t0=T0,
        ended_at=20.0,
        convergence={"ended": "converged", "converged": True, "worst_after_last_change_s": 0.1},
    )
    return replace(g, **over)


def verdict_of(g: Gathered, loss: float = 0.0) -> dict[str, bool]:
    doc = report_doc(ExercisePlan(players=2, loss=loss), 8.0, g, {}, {}, {})
    return dict(doc["verdict"])


def only_false(verdict: dict[str, bool]) -> set[str]:
    return {k for k, ok in verdict.items() if not ok}


def test_a_good_exercise_passes_every_check() -> None:
    v = verdict_of(gathered())
    assert list(v) == [TERRAIN_IDENTICAL, LATE_JOINER_CONVERGED, CRATERS_MADE, TARGETS_EXPLODED,
                       EXPLOSIONS_IDENTICAL, GROUND_IDENTICAL, CONVERGED_ON_EVIDENCE]  # fmt: skip
    assert all(v.values()), v


def test_the_report_document_keeps_its_keys_and_figures() -> None:
    plan = ExercisePlan(players=2, duration_s=12.0, seed=4, late_join_s=4.0)
    traffic = {"pdus": 7}
    doc = report_doc(plan, 6.0, gathered(), traffic, {"summary": {}}, {"clouds": "c.png"})
    assert list(doc) == ["exercise", "verdict", "terrain", "convergence", "explosions",
                         "explosions_missed", "hosts", "traffic", "late_joiner", "frames",
                         "screenshots", "files"]  # fmt: skip
    assert doc["exercise"] == {
        "players": 2, "duration_s": 12.0, "settle_s": 6.0, "seed": 4, "transport": "unicast",
        "loss": 0.0, "duplication": 0.0, "reorder": 0.0, "partition": "none",
        "kill_manager_at_s": None, "restart_player_at_s": None, "late_join_at_s": 4.0,
        "targets": 0, "cloud_file": "(default cloud)", "wind": "thesis cells",
    }  # fmt: skip
    assert doc["convergence"]["ended"] == "converged"
    assert doc["terrain"] == {
        "manager_digest": TM_DIGEST,
        "digests": dict.fromkeys(["terrain-manager", "player-1", "player-2", "view"], TM_DIGEST),
        "heightfield_digests": dict.fromkeys(
            ["terrain-manager", "player-1", "player-2", "view"], GROUND
        ),
        "craters": 1,
        "world": {"origin": [36.5967, -121.875, 0.0], "source": "flat"},
        "differences": {},
    }
    assert doc["explosions"] == {BOOM: ["e1"]} and doc["explosions_missed"] == {}
    assert [h["name"] for h in doc["hosts"]] == ["terrain-manager", "player-1", "player-2", "view"]
    assert doc["traffic"] is traffic and doc["screenshots"] == {"clouds": "c.png"}
    assert doc["late_joiner"] == {
        "host": "player-2",
        "joined_at_s": 4.0,
        "reconciliation_time_s": 0.8,
        "request_id_sent_to_catch_up": 1,
        "request_object_sent_to_catch_up": 2,
        "reply_object_pdus_to_catch_up": 3,
        "reconciliations_during_run": 2,
        "converged": True,
    }
    assert doc["files"] == {"pcap": "traffic.pcap", "recorder": "terrain.sqlite",
                            "plan": "plan.json"}  # fmt: skip


def test_terrain_manager_row_from_its_dump_and_summary_line() -> None:
    g = gathered()
    row = terrain_manager_host(g.tm_dump, g.tm_summary, g.tm_address)
    assert row == {
        "name": "terrain-manager",
        "address": "127.0.0.10:3000",
        "objects": 2,  # the deleted crater is a record, not an object
        "records": 3,
        "terrain_digest": TM_DIGEST,
        "heightfield_digest": GROUND,
        "pdus_sent": 5,
        "pdus_received": 4,
        "stats": g.tm_summary["stats"],  # type: ignore[index]
        "faults": {},
    }
    empty = terrain_manager_host(None, None, "a:1")
    assert empty["terrain_digest"] == "" and empty["pdus_sent"] == "" and empty["records"] == 0


def test_one_host_with_another_terrain_fails_terrain_identical() -> None:
    g = gathered(players=[("player-1", player("player-1", terrain_digest="x" * 64)),
                          ("player-2", player("player-2", late=True))])  # fmt: skip
    assert only_false(verdict_of(g)) == {TERRAIN_IDENTICAL}


def test_the_view_with_another_terrain_fails_terrain_identical() -> None:
    g = gathered()
    view = dict(g.view, terrain_digest="")
    assert only_false(verdict_of(replace(g, view=view))) == {TERRAIN_IDENTICAL}


def test_no_terrain_manager_dump_fails_terrain_late_joiner_and_craters() -> None:
    v = verdict_of(gathered(tm_dump=None))
    assert only_false(v) == {TERRAIN_IDENTICAL, LATE_JOINER_CONVERGED, CRATERS_MADE}


def test_a_late_joiner_that_never_reconciled_fails_late_joiner_converged() -> None:
    never = player("player-2", late=True, terrain_digest="0" * 64, reconciled_at=[], catch_up={})
    g = gathered(players=[("player-1", player("player-1")), ("player-2", never)])
    v = verdict_of(g)
    assert only_false(v) == {TERRAIN_IDENTICAL, LATE_JOINER_CONVERGED}
    late = late_joiner(report_doc(ExercisePlan(players=2), 8.0, g, {}, {}, {})["hosts"],
                       TM_DIGEST, T0)  # fmt: skip
    assert late["reconciliation_time_s"] is None and late["reconciliations_during_run"] == 0
    assert late["converged"] is False


def test_a_late_joiner_that_died_without_a_summary_fails() -> None:
    g = gathered(players=[("player-1", player("player-1")), ("player-2", None)])
    doc = report_doc(ExercisePlan(players=2), 8.0, g, {}, {}, {})
    assert doc["hosts"][2] == {"name": "player-2", "terrain_digest": "", "missing": True}
    assert doc["late_joiner"] == {}
    assert only_false(doc["verdict"]) == {
        TERRAIN_IDENTICAL,
        LATE_JOINER_CONVERGED,
        GROUND_IDENTICAL,
    }


def test_one_host_with_another_ground_fails_ground_identical() -> None:
    # same matrix, different bits of ground (another DEM, or a crater applied differently)
    g = gathered(players=[("player-1", player("player-1", heightfield_digest="h" * 64)),
                          ("player-2", player("player-2", late=True))])  # fmt: skip
    assert only_false(verdict_of(g)) == {GROUND_IDENTICAL}
    # a terrain manager that reported no ground digest fails it too
    assert GROUND_IDENTICAL in only_false(verdict_of(gathered(tm_summary={"stats": {}})))


def test_no_crater_standing_fails_craters_made() -> None:
    dump = copy.deepcopy(gathered().tm_dump)
    assert dump is not None
    dump["hosts"][0]["records"] = [record(ObjectType.CRATER, Appearance.DELETED)]
    assert count_craters(dump) == 0 and count_craters(None) == 0
    assert only_false(verdict_of(gathered(tm_dump=dump))) == {CRATERS_MADE}


def test_no_explosion_fails_targets_exploded() -> None:
    quiet = {"explosion_digests": {}, "explosion_times": {}}
    g = gathered(
        players=[("player-1", player("player-1", **quiet)),
                 ("player-2", player("player-2", late=True))],
        view={**gathered().view, **quiet},
    )  # fmt: skip
    assert only_false(verdict_of(g)) == {TARGETS_EXPLODED}


def test_an_explosion_seen_two_ways_fails_explosions_identical() -> None:
    # the same target's explosion, computed differently on the view: two digests for one target
    g = gathered()
    view = dict(g.view, explosion_digests={BOOM: "e2"})
    doc = report_doc(ExercisePlan(players=2), 8.0, replace(g, view=view), {}, {}, {})
    assert doc["explosions"] == {BOOM: ["e1", "e2"]}
    assert only_false(doc["verdict"]) == {EXPLOSIONS_IDENTICAL}
    # loss excuses a missed Detonation, never different fragments
    assert only_false(verdict_of(replace(g, view=view), loss=0.3)) == {EXPLOSIONS_IDENTICAL}


def test_a_host_there_from_the_start_that_missed_an_explosion_fails_unless_lossy() -> None:
    g = gathered()
    view = dict(g.view, explosion_digests={}, explosion_times={})
    doc = report_doc(ExercisePlan(players=2), 8.0, replace(g, view=view), {}, {}, {})
    assert doc["explosions_missed"] == {"view": [BOOM]}
    assert only_false(doc["verdict"]) == {EXPLOSIONS_IDENTICAL}
    assert all(verdict_of(replace(g, view=view), loss=0.3).values())


def test_the_late_joiner_need_not_have_seen_what_exploded_before_it_joined() -> None:
    g = gathered()
    assert not g.players[1][1]["explosion_digests"]  # type: ignore[index]
    assert all(verdict_of(g).values())


def test_an_explosion_in_the_last_second_is_not_compared() -> None:
    g = gathered()
    late_boom = "1:100:2"
    p1 = player("player-1", explosion_digests={BOOM: "e1", late_boom: "f1"},
                explosion_times={BOOM: 6.0, late_boom: 19.5})  # fmt: skip
    g = replace(g, players=[("player-1", p1), g.players[1]])
    hosts = report_doc(ExercisePlan(players=2), 8.0, g, {}, {}, {})["hosts"]
    cmp = compare_explosions(hosts, cutoff=g.ended_at - 1.0)
    assert cmp.compared == {BOOM} and cmp.every_host_saw_all and cmp.identical
    assert all(verdict_of(g).values())
    # had it landed earlier, the view's missing it would count
    assert not compare_explosions(hosts, cutoff=25.0).every_host_saw_all


@pytest.mark.parametrize(
    ("missing_key", "failed"),
    [("explosion_digests", {EXPLOSIONS_IDENTICAL}), ("explosion_times", set())],
)
def test_summaries_without_explosion_fields(missing_key: str, failed: set[str]) -> None:
    # a summary without digests saw no explosion; without times it still reports its digests
    g = gathered()
    view = {k: v for k, v in g.view.items() if k != missing_key}
    assert only_false(verdict_of(replace(g, view=view))) == failed


def test_an_exercise_that_ran_out_of_time_fails_converged_on_evidence() -> None:
    timeout = {"ended": "timeout", "converged": False, "waiting": {"view": "terrain differs"}}
    assert only_false(verdict_of(gathered(convergence=timeout))) == {CONVERGED_ON_EVIDENCE}
    # an exercise cut short never ran the stopping rule: that is no evidence either
    assert only_false(verdict_of(gathered(convergence=None))) == {CONVERGED_ON_EVIDENCE}


def test_the_report_names_the_records_a_host_lacks_or_holds_differently() -> None:
    g = gathered(
        players=[
            ("player-1", player("player-1", terrain_digest="x" * 64,
                                matrix_records=[[1, 2, 1, 2], [1, 2, 3, 1], [1, 2, 9, 4]])),
            ("player-2", None),  # died without a summary: it lacks everything
        ]
    )  # fmt: skip
    doc = report_doc(ExercisePlan(players=2), 8.0, g, {}, {}, {})
    assert doc["terrain"]["differences"] == {
        "player-1": {"lacks": [[1, 2, 2, 2]], "stale": [[1, 2, 1, 3]], "extra": [[1, 2, 9, 4]]},
        "player-2": {"lacks": TM_RECORDS, "stale": [], "extra": []},
    }
    assert all("matrix_records" not in h for h in doc["hosts"]), "the keys stay out of the table"
    assert terrain_differences(g.tm_dump, [{"name": "view", "terrain_digest": TM_DIGEST}]) == {}


def test_a_restarted_player_need_not_have_seen_what_exploded_before_its_restart() -> None:
    g = gathered(players=[("player-1", player("player-1", restarted=True,
                                              explosion_digests={}, explosion_times={})),
                          ("player-2", player("player-2", late=True))])  # fmt: skip
    assert all(verdict_of(g).values())
    assert report_doc(ExercisePlan(players=2), 8.0, g, {}, {}, {})["explosions_missed"] == {}


def test_the_terrain_manager_row_counts_the_faults_where_it_receives() -> None:
    faults = {"lost": 3, "duplicated": 1, "reordered": 2, "cut_off_in": 0, "cut_off_out": 0}
    g = gathered()
    row = terrain_manager_host(g.tm_dump, {**(g.tm_summary or {}), "faults": faults}, "a:1")
    assert row["faults"] == faults
