"""The exercise's verdicts and its report document, as pure functions of what was gathered.

The orchestrator stops every process, then collects plain data: the terrain manager's matrix dump
(``--dump-matrix``) and its one-line summary, each player's summary JSON (or nothing, when a player
died without writing one), the battlefield view's summary and the traffic the capture tap heard.
:func:`report_doc` turns that into the document written as ``report.json`` / ``report.html``; every
step on the way (:func:`terrain_manager_host`, :func:`compare_explosions`, :func:`late_joiner`,
:func:`verdict`) is a function of its arguments alone, so each can be tested on synthetic summaries.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from dynfx.dis.enums import Appearance, ObjectType
from dynfx.exercise.convergence import dump_record_keys, record_differences
from dynfx.exercise.plan import ExercisePlan

#: The verdict's checks, in the order the report lists them.
TERRAIN_IDENTICAL = "terrain identical on every host"
LATE_JOINER_CONVERGED = "late joiner converged"
CRATERS_MADE = "craters made"
TARGETS_EXPLODED = "targets exploded"
EXPLOSIONS_IDENTICAL = "explosion fragments identical on every host"
GROUND_IDENTICAL = "ground (height field) identical on every host"
CONVERGED_ON_EVIDENCE = "every host reconciled after the terrain manager's last change"

#: Explosions first seen later than this many seconds before the end are not compared: a missile
#: launched just before firing stopped may land while the processes are being stopped.
EXPLOSION_GRACE_S = 1.0

TERRAIN_MANAGER = "terrain-manager"


@dataclass(frozen=True)
class Gathered:
    """What the orchestrator collected at the end of one exercise (plain JSON-like data).

    tm_dump : the terrain manager's ``--dump-matrix`` document, None if it wrote none.
    tm_summary : the terrain manager's one-line summary at exit, None if its log has none.
    tm_address : the terrain manager's ``ADDR:PORT``.
    players : each player's name and summary, None for a player that wrote no summary.
    view : the battlefield view's summary.
    t0 : the exercise's start on the monotonic clock the hosts' ``joined_at`` are read on.
    ended_at : seconds since the start when the exercise ended.
    convergence : how it ended (:func:`dynfx.exercise.convergence.convergence_doc`), None when
        the stopping rule never ran (the exercise was cut short).
    """

    tm_dump: Mapping[str, Any] | None
    tm_summary: Mapping[str, Any] | None
    tm_address: str
    players: Sequence[tuple[str, Mapping[str, Any] | None]]
    view: Mapping[str, Any]
    t0: float
    ended_at: float
    convergence: Mapping[str, Any] | None = None


def _records(dump: Mapping[str, Any] | None) -> list[Mapping[str, Any]]:
    return [r for h in (dump or {}).get("hosts", []) for r in h.get("records", [])]


def count_craters(dump: Mapping[str, Any] | None) -> int:
    """Craters standing in a matrix dump (a deleted one no longer counts)."""
    return sum(
        1
        for r in _records(dump)
        if r.get("object_type") == ObjectType.CRATER and r.get("appearance") != Appearance.DELETED
    )


def _total(d: Mapping[str, Any] | None, key: str) -> int | str:
    """The sum of a per-PDU-type counter in a summary's ``stats`` (or at its top), else ''."""
    if not d:
        return ""
    v = d.get("stats", {}).get(key) or d.get(key)
    return sum(v.values()) if isinstance(v, dict) else ""


def terrain_manager_host(
    dump: Mapping[str, Any] | None, summary: Mapping[str, Any] | None, address: str
) -> dict[str, Any]:
    """The terrain manager's row of the host table, from its matrix dump and its summary line."""
    records = _records(dump)
    tm = summary or {}
    return {
        "name": TERRAIN_MANAGER,
        "address": address,
        "objects": sum(1 for r in records if r.get("appearance") != Appearance.DELETED),
        "records": len(records),
        "terrain_digest": (dump.get("digest") if dump else None) or "",
        "heightfield_digest": tm.get("heightfield_digest", ""),
        "pdus_sent": _total(tm, "pdus_out"),
        "pdus_received": _total(tm, "pdus_in"),
        "stats": tm.get("stats", {}),
        "faults": tm.get("faults", {}),
    }


def host_rows(g: Gathered) -> list[dict[str, Any]]:
    """Every host's summary: the terrain manager, the players (a missing one marked), the view."""
    hosts = [terrain_manager_host(g.tm_dump, g.tm_summary, g.tm_address)]
    for name, s in g.players:
        hosts.append(
            {"name": name, "terrain_digest": "", "missing": True} if s is None else dict(s)
        )
    hosts.append(dict(g.view))
    return hosts


def terrain_identical(tm_digest: str | None, digests: Mapping[str, str]) -> bool:
    """Every host's terrain digest is the terrain manager's (and the manager has one)."""
    return bool(tm_digest) and all(d == tm_digest for d in digests.values())


@dataclass(frozen=True)
class ExplosionComparison:
    """The explosions every host had time to hear, and what each host computed for them.

    compared : target IDs first seen before the cutoff.
    digests : target ID -> the distinct fragment digests hosts reported for it.
    missed : host -> the compared explosions it never saw (only hosts there from the start).
    """

    compared: frozenset[str]
    digests: dict[str, set[str]]
    missed: dict[str, list[str]]

    @property
    def identical(self) -> bool:
        """One digest per target: every host that saw an explosion computed the same fragments."""
        return all(len(v) == 1 for v in self.digests.values())

    @property
    def every_host_saw_all(self) -> bool:
        return not self.missed


def _from_start(hosts: Iterable[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """The hosts that were there from the start and reported (players and the view); a player
    restarted afresh is not: it cannot have seen what exploded before its restart."""
    return [
        h
        for h in hosts
        if h["name"] != TERRAIN_MANAGER
        and not h.get("late")
        and not h.get("missing")
        and not h.get("restarted")
    ]


def compare_explosions(hosts: Sequence[Mapping[str, Any]], cutoff: float) -> ExplosionComparison:
    """Compare the explosions first seen (by any host) before ``cutoff`` seconds.

    Detonations are events, not terrain state: a late joiner cannot have seen what exploded before
    it joined, so only the hosts there from the start must have seen every compared explosion.
    """
    first_seen: dict[str, float] = {}
    for h in hosts:
        for tid, at in (h.get("explosion_times") or {}).items():
            first_seen[tid] = min(at, first_seen.get(tid, at))
    compared = frozenset(tid for tid, at in first_seen.items() if at < cutoff)
    digests: dict[str, set[str]] = {}
    for h in hosts:
        for tid, dg in (h.get("explosion_digests") or {}).items():
            if tid in compared:
                digests.setdefault(tid, set()).add(dg)
    missed = {
        h["name"]: sorted(compared - set(h.get("explosion_digests") or {}))
        for h in _from_start(hosts)
        if compared - set(h.get("explosion_digests") or {})
    }
    return ExplosionComparison(compared, digests, missed)


def late_joiner(
    hosts: Sequence[Mapping[str, Any]], tm_digest: str | None, t0: float
) -> dict[str, Any]:
    """The late joiner's catch-up, {} when there is none. ``joined_at`` is on the hosts' monotonic
    clock; the report counts from the exercise's start ``t0``."""
    late = next((h for h in hosts if h.get("late")), None)
    if late is None:
        return {}
    joined = late.get("joined_at")
    catch = late.get("catch_up") or {}
    return {
        "host": late["name"],
        "joined_at_s": None if joined is None else round(joined - t0, 3),
        "reconciliation_time_s": catch.get("seconds"),
        "request_id_sent_to_catch_up": catch.get("request_id_sent"),
        "request_object_sent_to_catch_up": catch.get("request_object_sent"),
        "reply_object_pdus_to_catch_up": catch.get("reply_object_pdus_received"),
        "reconciliations_during_run": len(late.get("reconciled_at", [])),
        "converged": bool(tm_digest) and late.get("terrain_digest") == tm_digest,
    }


def verdict(
    *,
    tm_digest: str | None,
    digests: Mapping[str, str],
    heightfield_digests: Mapping[str, str] | None = None,
    late: Mapping[str, Any],
    craters: int,
    explosions: ExplosionComparison,
    loss: float,
    converged: bool = False,
) -> dict[str, bool]:
    """The exercise's checks. With loss a host may miss a Detonation PDU (events are not repaired):
    then only the hosts that heard an explosion are compared. ``converged``: the stopping rule
    ended the exercise on evidence (not on its time limit)."""
    return {
        TERRAIN_IDENTICAL: terrain_identical(tm_digest, digests),
        LATE_JOINER_CONVERGED: bool(late.get("converged")),
        CRATERS_MADE: craters > 0,
        TARGETS_EXPLODED: len(explosions.digests) > 0,
        EXPLOSIONS_IDENTICAL: explosions.identical and (explosions.every_host_saw_all or loss > 0),
        GROUND_IDENTICAL: ground_identical(heightfield_digests or {}),
        CONVERGED_ON_EVIDENCE: converged,
    }


def terrain_differences(
    tm_dump: Mapping[str, Any] | None, hosts: Sequence[Mapping[str, Any]]
) -> dict[str, dict[str, list[list[int]]]]:
    """Per host whose terrain is not the terrain manager's: the records (site, host, object ID,
    sequence number) it lacks, holds at another sequence number, or holds that the manager has
    not (:func:`dynfx.exercise.convergence.record_differences`)."""
    tm = dump_record_keys(tm_dump)
    tm_digest = (tm_dump or {}).get("digest")
    out = {}
    for h in hosts:
        if h["name"] == TERRAIN_MANAGER or h.get("terrain_digest") == tm_digest:
            continue
        if h.get("missing"):
            out[h["name"]] = {"lacks": [list(k) for k in tm], "stale": [], "extra": []}
        else:
            out[h["name"]] = record_differences(tm, h.get("matrix_records") or [])
    return out


def ground_identical(digests: Mapping[str, str]) -> bool:
    """Every host's height field (the ground and its craters) has the terrain manager's digest."""
    tm = digests.get(TERRAIN_MANAGER)
    return bool(tm) and all(d == tm for d in digests.values())


def exercise_settings(plan: ExercisePlan, settle_s: float) -> dict[str, Any]:
    """The report's settings table."""
    return {
        "players": plan.players,
        "duration_s": plan.duration_s,
        "settle_s": settle_s,
        "seed": plan.seed,
        "transport": plan.transport,
        "loss": plan.loss,
        "duplication": plan.duplication,
        "reorder": plan.reorder,
        "partition": "none" if plan.partition is None else "{}:{:g}:{:g}".format(*plan.partition),
        "kill_manager_at_s": plan.kill_manager_at,
        "restart_player_at_s": plan.restart_player_at,
        "late_join_at_s": plan.late_join_at,
        "targets": len(plan.targets),
        "cloud_file": plan.cloud_file or "(default cloud)",
        "wind": plan.wind_file or "thesis cells",
    }


def report_doc(
    plan: ExercisePlan,
    settle_s: float,
    gathered: Gathered,
    traffic: Mapping[str, Any],
    frames: Mapping[str, Any],
    screenshots: Mapping[str, str],
) -> dict[str, Any]:
    """The whole report document (``report.json``), verdict included."""
    hosts = host_rows(gathered)
    tm_digest = gathered.tm_dump.get("digest") if gathered.tm_dump else None
    craters = count_craters(gathered.tm_dump)
    digests = {h["name"]: h.get("terrain_digest", "") for h in hosts}
    ground = {h["name"]: h.get("heightfield_digest", "") for h in hosts}
    explosions = compare_explosions(hosts, gathered.ended_at - EXPLOSION_GRACE_S)
    late = late_joiner(hosts, tm_digest, gathered.t0)
    differences = terrain_differences(gathered.tm_dump, hosts)
    for h in hosts:
        h.pop("matrix_records", None)  # the differences name what matters
    convergence = dict(gathered.convergence or {"ended": "not run", "converged": False})
    return {
        "exercise": exercise_settings(plan, settle_s),
        "verdict": verdict(
            tm_digest=tm_digest,
            digests=digests,
            heightfield_digests=ground,
            late=late,
            craters=craters,
            explosions=explosions,
            loss=plan.loss,
            converged=bool(convergence.get("converged")),
        ),
        "terrain": {
            "manager_digest": tm_digest,
            "digests": digests,
            "heightfield_digests": ground,
            "craters": craters,
            "world": {"origin": list(plan.origin), "source": plan.terrain},
            "differences": differences,
        },
        "convergence": convergence,
        "explosions": {k: sorted(v) for k, v in explosions.digests.items()},
        "explosions_missed": explosions.missed,
        "hosts": hosts,
        "traffic": traffic,
        "late_joiner": late,
        "frames": frames,
        "screenshots": screenshots,
        "files": {
            "pcap": "traffic.pcap",
            "recorder": "terrain.sqlite",
            "plan": "plan.json",
        },
    }


__all__ = [
    "CONVERGED_ON_EVIDENCE",
    "CRATERS_MADE",
    "EXPLOSIONS_IDENTICAL",
    "GROUND_IDENTICAL",
    "LATE_JOINER_CONVERGED",
    "TARGETS_EXPLODED",
    "TERRAIN_IDENTICAL",
    "ExplosionComparison",
    "Gathered",
    "compare_explosions",
    "count_craters",
    "exercise_settings",
    "ground_identical",
    "host_rows",
    "late_joiner",
    "report_doc",
    "terrain_identical",
    "terrain_differences",
    "terrain_manager_host",
    "verdict",
]
