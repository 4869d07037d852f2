"""The exercise's stopping rule: it ends on evidence that every host holds the terrain manager's
terrain, never on a quiet view (the regression of issue 15), and the side channel it reads."""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path
from typing import Any

import pytest

from dynfx.dis import CreateModify, decode_datagram
from dynfx.dis.enums import EntityKind
from dynfx.exercise.convergence import (
    HostStatus,
    StatusReporter,
    StatusTracker,
    converged_after,
    convergence_doc,
    deadline,
    decide,
    dump_record_keys,
    read_status,
    record_differences,
    record_keys,
    write_status,
)
from dynfx.exercise.host import RECONCILE_S
from dynfx.exercise.plan import ExercisePlan
from dynfx.exercise.simulated import Simulation, evidence_rule
from dynfx.sansio import Addr
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.matrix import HostMatrix, Record

D = "a" * 64


def status(name: str, **over: Any) -> HostStatus:
    base: dict[str, Any] = dict(name=name, digest=D, records=3, heads=((1, 2, 3),), written=40.0,
                                started=0.0, last_change=30.0, last_reconciled=39.0)  # fmt: skip
    base.update(over)
    return HostStatus(**base)


def good() -> tuple[HostStatus, dict[str, HostStatus | None]]:
    return status("terrain-manager", last_reconciled=None), {
        "player-1": status("player-1", last_detonation=29.9),
        "view": status("view"),
    }


# ----- the rule ---------------------------------------------------------------------------------
def test_every_host_equal_and_reconciled_after_the_last_change_ends_the_exercise() -> None:
    m, hosts = good()
    d = decide(m, hosts)
    assert d.done and d.waiting == {} and d.last_change == 30.0


@pytest.mark.parametrize(
    ("host", "over", "reason"),
    [
        ("player-1", {"digest": "b" * 64, "records": 2}, "terrain differs (2 records"),
        ("view", {"last_reconciled": None}, "not reconciled yet"),
        ("view", {"last_reconciled": 30.05}, "not reconciled since the terrain manager's last"),
        ("view", {"last_reconciled": 29.0}, "not reconciled since the terrain manager's last"),
        ("player-1", {"firing": True}, "still firing"),
        ("player-1", {"in_flight": True}, "a missile in flight"),
    ],
)
def test_each_missing_piece_of_evidence_keeps_it_waiting_and_says_why(
    host: str, over: dict[str, Any], reason: str
) -> None:
    m, hosts = good()
    hosts[host] = replace(hosts[host], **over)  # type: ignore[arg-type]
    d = decide(m, hosts)
    assert not d.done and set(d.waiting) == {host} and d.waiting[host].startswith(reason)
    assert host in d.describe()


def test_a_host_without_a_status_and_a_manager_without_one_keep_it_waiting() -> None:
    m, hosts = good()
    assert decide(m, {**hosts, "player-2": None}).waiting == {"player-2": "no status"}
    assert not decide(None, hosts).done


def test_the_manager_must_have_been_heard_from_after_the_last_detonation() -> None:
    m, hosts = good()
    late = {**hosts, "player-1": replace(hosts["player-1"], last_detonation=39.95)}  # type: ignore[type-var]
    assert decide(m, late).waiting == {
        "terrain-manager": "not yet heard from since the last detonation"
    }


def test_no_change_at_all_needs_only_one_reconciliation() -> None:
    m, hosts = good()
    m = replace(m, last_change=None)
    assert decide(m, hosts).done
    assert not decide(m, {"view": replace(status("view"), last_reconciled=None)}).done


def test_a_missile_in_flight_moves_the_deadline_on_until_it_lands_within_a_bound() -> None:
    assert deadline(38.0, None) == 68.0  # 30 s past the settle time
    assert deadline(38.0, 30.0) == 68.0  # the sky was clear before the settle time ended
    assert deadline(38.0, 50.0) == 80.0  # the last missile seen in flight at 50 s
    assert deadline(38.0, 500.0) == 38.0 + 60.0 + 30.0, "at most MAX_FLIGHT_S later"
    m, hosts = good()
    assert not decide(m, hosts).busy
    busy = {**hosts, "player-1": replace(status("player-1"), in_flight=True)}
    assert decide(m, busy).busy and decide(None, busy).busy


def test_convergence_time_is_from_the_managers_last_change_to_the_hosts() -> None:
    m, hosts = good()
    assert converged_after(m, replace(status("view"), last_change=31.5)) == pytest.approx(1.5)
    assert converged_after(m, replace(status("view"), last_change=20.0)) == 0.0  # had it already
    doc = convergence_doc(decide(m, hosts), m, hosts, ended="converged", settle_end=38.0,
                          ended_at=40.0)  # fmt: skip
    assert doc["converged"] and doc["ended"] == "converged" and doc["waited_past_settle_s"] == 2.0
    assert doc["last_change_s"] == 30.0 and set(doc["hosts"]) == {"player-1", "view"}


def test_record_differences_name_what_is_lacking_stale_and_extra() -> None:
    tm = [(1, 2, 1, 5), (1, 2, 2, 6), (1, 1, 1, 1)]
    host = [(1, 2, 1, 4), (1, 3, 1, 1)]
    assert record_differences(tm, host) == {
        "lacks": [[1, 1, 1, 1], [1, 2, 2, 6]],
        "stale": [[1, 2, 1, 5]],
        "extra": [[1, 3, 1, 1]],
    }
    assert record_differences(tm, tm) == {"lacks": [], "stale": [], "extra": []}


# ----- the side channel -------------------------------------------------------------------------
def test_a_status_file_round_trips_and_a_torn_or_foreign_one_is_not_believed(
    tmp_path: Path,
) -> None:
    p = tmp_path / "player-1.status.json"
    s = status("player-1", pid=os.getpid(), firing=True, last_detonation=12.5)
    write_status(p, s)
    assert read_status(p) == s and read_status(p, pid=os.getpid()) == s
    assert read_status(p, pid=os.getpid() + 1) is None, "left by another (killed) process"
    p.write_text('{"name": "x"')
    assert read_status(p) is None
    p.write_text(json.dumps({"name": "x"}))
    assert read_status(p) is None
    assert read_status(tmp_path / "none.json") is None
    assert [f.name for f in tmp_path.iterdir()] == [p.name], "no temporary file is left"


def test_the_tracker_sees_every_change_and_keeps_the_grounds_watch() -> None:
    t = [0.0]
    m = HostMatrix()
    seen: list[Any] = []
    m.set_watch(lambda old, new: seen.append(new))
    tr = StatusTracker("view", m, lambda: t[0])
    assert tr.snapshot().last_change is None and tr.snapshot().digest == m.digest()
    t[0] = 5.0
    rec = Record((1, 2), 1, 1, 1, 1, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0, 0), (0, 0), (0, 0), 1, 0)
    m.apply(rec)
    s = tr.snapshot()
    assert seen == [rec], "the ground still follows the matrix"
    assert s.last_change == 5.0 and s.records == 1 and s.heads == ((1, 2, 1),)
    assert s.digest == m.digest()
    tr.reconciled(6.0)
    tr.detonated()
    assert tr.snapshot().last_reconciled == 6.0 and tr.snapshot().last_detonation == 5.0
    assert record_keys(m) == [(1, 2, 1, 1)]
    assert dump_record_keys(m.to_json()) == [(1, 2, 1, 1)]


def test_a_restarted_manager_that_loaded_records_counts_its_restart_as_a_change() -> None:
    m = HostMatrix()
    rec = Record((1, 2), 1, 1, 1, 1, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0, 0), (0, 0), (0, 0), 1, 0)
    m.apply(rec)
    assert (
        StatusTracker("terrain-manager", m, lambda: 7.0, changed_at_start=True).last_change == 7.0
    )
    assert StatusTracker("tm", HostMatrix(), lambda: 7.0, changed_at_start=True).last_change is None


def test_the_status_reporter_rewrites_the_file_as_the_pump_goes(tmp_path: Path) -> None:
    tm = TerrainManager(ManagerConfig(1, 1), wall=lambda: 1e9)
    t = [0.0]
    path = tmp_path / "terrain-manager.status.json"
    r = StatusReporter(tm, StatusTracker("terrain-manager", tm.matrix, lambda: t[0]), path, 0.25)
    r.datagrams_to_send(100.0)
    first = read_status(path)
    assert first is not None and first.records == 0
    t[0] = 1.0
    tm.create_random_object()
    r.datagrams_to_send(100.1)  # not due yet
    assert read_status(path) == first
    r.datagrams_to_send(100.3)
    now = read_status(path)
    assert now is not None and now.records == 1 and now.last_change == 1.0
    assert r.matrix is tm.matrix, "everything else is the engine's"


# ----- the regression: the old rule stopped on a quiet view -------------------------------------
QUIET_S = 3 * RECONCILE_S  # the old rule: the view's terrain unchanged this long, no missile seen


def _view_quiet(sim: Simulation) -> bool:
    """The stopping rule before issue 15 (``orchestrator.tick``): the view host's own terrain has
    been quiet for QUIET_S and it sees no missile in flight."""
    view = sim.hosts["view"]
    assert view is not None
    munitions = sum(
        1
        for e in view.engine.entities.entities.values()
        if e.pdu.entity_type[0] == EntityKind.MUNITION
    )
    return munitions == 0 and sim.net.now - (view.tracker.last_change or 0.0) >= QUIET_S


def _lost_last_change(rule: str) -> tuple[Simulation, Any, Record]:
    """A clean exercise in which, at the moment the old rule would stop, the terrain manager makes
    one more change and its Create/Modify is lost to every host. Then ``rule`` decides."""
    plan = ExercisePlan(players=2, duration_s=12.0, late_join_s=4.0, fire_interval_s=2.0, seed=3)
    made: list[Record] = []
    tm_addr: Addr = plan.terrain_manager

    def drop(now: float, src: Addr, dst: Addr, data: bytes) -> bool:
        return (
            bool(made)
            and src == tm_addr
            and any(type(getattr(it, "pdu", None)) is CreateModify for it in decode_datagram(data))
        )

    sim: Simulation

    def decide_(manager: HostStatus | None, hosts: Any) -> bool:
        if not made:
            if _view_quiet(sim):  # the old rule's moment: one more change, lost to everyone
                rec = sim.manager.create_random_object()  # type: ignore[union-attr]
                assert rec is not None
                made.append(rec)
            return False
        return _view_quiet(sim) if rule == "old" else evidence_rule(manager, hosts)

    sim = Simulation(plan, settle_s=4.0, rule=decide_, drop=drop)
    return sim, sim.run(), made[0]


def test_the_old_rule_stops_with_every_host_missing_the_managers_last_change() -> None:
    _, r, rec = _lost_last_change("old")
    lost = [1, 1, rec.object_id, rec.seq]  # the terrain manager's own test object
    assert not r.converged
    assert r.differences and all(d["lacks"] == [lost] for d in r.differences.values())
    assert set(r.differences) == {"player-1", "player-2", "view"}


def test_the_new_rule_waits_for_the_reconciliation_that_repairs_it() -> None:
    sim, r, rec = _lost_last_change("new")
    assert r.converged and r.ended == "converged", r
    assert r.last_change is not None and r.ended_at > r.last_change
    manager, hosts = sim.statuses()
    assert manager is not None
    for name, s in hosts.items():
        assert s is not None and s.digest == manager.digest, name
        assert s.last_reconciled is not None and s.last_reconciled > r.last_change, name
        assert (1, 1, rec.object_id, rec.seq) in [
            tuple(k) for k in record_keys(sim.hosts[name].engine.matrix)
        ]  # type: ignore[union-attr]
    assert r.worst > 0 and r.worst == max(r.after_last_change.values())
