"""When an exercise may end: on evidence that every host holds the terrain manager's terrain.

Every host -- the terrain manager, each player, the view -- reports a small :class:`HostStatus`
through a side channel that is not DIS: its matrix digest, heads and number of records, when its
matrix last changed, when it last reconciled (a Reply ID, or the Reply Object pages that followed
it, left no hole), and, for a player, whether it is still firing or has a missile in the air. The
processes of ``dynfx exercise`` rewrite one JSON file each about every :data:`STATUS_PERIOD_S`
(:func:`write_status`, atomically); the simulated exercise (:mod:`dynfx.exercise.simulated`) takes
the same snapshot of its engines on its fake clock. Times are seconds since the exercise's start
on the wall clock, which every process of one machine shares.

:func:`decide` is the stopping rule, a pure function of those statuses, used by the orchestrator
and by the simulated exercise alike. The exercise ends when:

1. no more change can come: no player fires or has a missile in flight, and the terrain manager's
   status was written at least :data:`DELIVERY_MARGIN_S` after the last Detonation any player sent
   (so it has heard, or lost, every one);
2. every host's matrix digest equals the terrain manager's;
3. every host's last reconciliation happened after the terrain manager's last change (a restart
   from the recorder counts as a change: it may hold changes that were committed but never sent).

Until then the orchestrator waits, at most :data:`MAX_WAIT_S` past the settle time -- or past the
moment the sky cleared, when a missile was still in flight then (:func:`deadline`); a run that
runs out says which host lacks which records (:func:`record_differences`) and fails its verdict.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Iterable, Mapping
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from dynfx.dis.seq import wire
from dynfx.sansio import Outgoing
from dynfx.terrain.matrix import HostMatrix, Record

#: how often each host rewrites its status
STATUS_PERIOD_S = 0.25
#: longer than a datagram can take on one machine (loopback, plus the receivers' 25-75 ms
#: reordering): a Detonation sent this long ago has reached the terrain manager or is lost; a
#: reconciliation this long after the last change answered a request the change came before
DELIVERY_MARGIN_S = 0.1
#: how long past the settle time the exercise waits for convergence before it fails honestly
MAX_WAIT_S = 30.0
#: a missile still in flight at the settle time moves that wait on until it lands, at most this
#: long (a lofted shot across the battlefield flies for up to about 30 s)
MAX_FLIGHT_S = 60.0

TERRAIN_MANAGER = "terrain-manager"

#: one record as the report names it: (site, host, object ID, 16-bit sequence number)
RecordKey = tuple[int, int, int, int]


@dataclass(frozen=True)
class HostStatus:
    """What one host says about itself at ``written`` (seconds since the exercise's start).

    digest : its host matrix's digest (:meth:`HostMatrix.digest`).
    records, heads : its number of records, and each owning host's (site, host, head).
    started : when this incarnation of the host started (a restarted host starts again).
    last_change : when its matrix last changed, None if never (the terrain manager: also its
        restart from the recorder when that loaded records).
    last_reconciled : its last reconciliation that left no hole (players and the view).
    firing, in_flight, last_detonation : a player's gunner: still firing, a missile in the air,
        when it last sent a Detonation.
    pid : the process that wrote it (a status left by a killed process is not believed).
    """

    name: str
    digest: str
    records: int
    heads: tuple[tuple[int, int, int], ...]
    written: float
    started: float
    last_change: float | None = None
    last_reconciled: float | None = None
    firing: bool = False
    in_flight: bool = False
    last_detonation: float | None = None
    pid: int | None = None

    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["heads"] = [list(h) for h in self.heads]
        return d

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> HostStatus | None:
        """The status in ``d``, None when it is not one (a torn or foreign file)."""
        try:
            return cls(
                name=str(d["name"]),
                digest=str(d["digest"]),
                records=int(d["records"]),
                heads=tuple((int(a), int(b), int(c)) for a, b, c in d["heads"]),
                written=float(d["written"]),
                started=float(d["started"]),
                last_change=_opt(d.get("last_change")),
                last_reconciled=_opt(d.get("last_reconciled")),
                firing=bool(d.get("firing", False)),
                in_flight=bool(d.get("in_flight", False)),
                last_detonation=_opt(d.get("last_detonation")),
                pid=None if d.get("pid") is None else int(d["pid"]),
            )
        except (KeyError, TypeError, ValueError):
            return None


def _opt(v: Any) -> float | None:
    return None if v is None else float(v)


@dataclass(frozen=True)
class Decision:
    """What :func:`decide` found: ``done`` when the exercise may end; otherwise ``waiting`` says,
    per host, what it still waits for. ``last_change`` is the terrain manager's last change."""

    done: bool
    waiting: dict[str, str]
    last_change: float | None
    busy: bool = False  # some host still fires or has a missile in flight

    def describe(self) -> str:
        return "; ".join(f"{k}: {v}" for k, v in sorted(self.waiting.items()))


def decide(
    manager: HostStatus | None,
    hosts: Mapping[str, HostStatus | None],
    *,
    margin: float = DELIVERY_MARGIN_S,
) -> Decision:
    """The stopping rule (the module docstring): may the exercise end now?

    ``manager`` is the terrain manager's status, ``hosts`` every other live host's (None: no
    believable status, which keeps the exercise waiting)."""
    waiting: dict[str, str] = {}
    busy = any(s is not None and (s.firing or s.in_flight) for s in hosts.values())
    if manager is None:
        return Decision(False, {TERRAIN_MANAGER: "no status"}, None, busy)
    last_detonation = max(
        (s.last_detonation for s in hosts.values() if s is not None and s.last_detonation),
        default=None,
    )
    if last_detonation is not None and manager.written < last_detonation + margin:
        waiting[TERRAIN_MANAGER] = "not yet heard from since the last detonation"
    last_change = manager.last_change
    for name, s in sorted(hosts.items()):
        if s is None:
            waiting[name] = "no status"
        elif s.firing:
            waiting[name] = "still firing"
        elif s.in_flight:
            waiting[name] = "a missile in flight"
        elif s.digest != manager.digest:
            waiting[name] = (
                f"terrain differs ({s.records} records, the terrain manager has {manager.records})"
            )
        elif s.last_reconciled is None:
            waiting[name] = "not reconciled yet"
        elif last_change is not None and s.last_reconciled < last_change + margin:
            waiting[name] = "not reconciled since the terrain manager's last change"
    return Decision(not waiting, waiting, last_change, busy)


def deadline(settle_end: float, busy_until: float | None, max_wait_s: float = MAX_WAIT_S) -> float:
    """When the exercise stops waiting: ``max_wait_s`` past the settle time, or past
    ``busy_until`` -- the last time a host still had a missile in flight (or fired) -- when that is
    later, by at most :data:`MAX_FLIGHT_S`. A crater a late missile makes gets the whole wait."""
    start = settle_end
    if busy_until is not None:
        start = min(max(settle_end, busy_until), settle_end + MAX_FLIGHT_S)
    return start + max_wait_s


def converged_after(manager: HostStatus, host: HostStatus) -> float:
    """Seconds from the terrain manager's last change until ``host`` held it (0 when it already
    did: its matrix last changed before, as after a restart from the recorder)."""
    if manager.last_change is None or host.last_change is None:
        return 0.0
    return max(0.0, host.last_change - manager.last_change)


def convergence_doc(
    decision: Decision,
    manager: HostStatus | None,
    hosts: Mapping[str, HostStatus | None],
    *,
    ended: str,
    settle_end: float,
    ended_at: float,
) -> dict[str, Any]:
    """The report's ``convergence`` section: how the exercise ended and how long each host took."""
    per_host: dict[str, dict[str, Any]] = {}
    for name, s in sorted(hosts.items()):
        if s is None:
            per_host[name] = {"status": None}
            continue
        ok = manager is not None and s.digest == manager.digest
        per_host[name] = {
            "digest_equal": ok,
            "records": s.records,
            "last_change_s": _r(s.last_change),
            "last_reconciled_s": _r(s.last_reconciled),
            "after_last_change_s": (
                round(converged_after(manager, s), 3) if ok and manager is not None else None
            ),
            "waiting_for": decision.waiting.get(name, ""),
        }
    times = [h["after_last_change_s"] for h in per_host.values() if h.get("after_last_change_s")]
    return {
        "rule": "every host's digest equals the terrain manager's and every host reconciled "
        "after its last change",
        "ended": ended,  # "converged" or "timeout"
        "converged": decision.done,
        "waiting": decision.waiting,
        "settle_end_s": round(settle_end, 3),
        "ended_at_s": round(ended_at, 3),
        "waited_past_settle_s": round(max(0.0, ended_at - settle_end), 3),
        "last_change_s": _r(decision.last_change),
        "manager_records": None if manager is None else manager.records,
        "hosts": per_host,
        "worst_after_last_change_s": round(max(times, default=0.0), 3),
    }


def _r(v: float | None) -> float | None:
    return None if v is None else round(v, 3)


# ----- which host lacks which records ----------------------------------------------------------
def record_keys(matrix: HostMatrix) -> list[RecordKey]:
    """Every current record of ``matrix`` as (site, host, object ID, sequence number)."""
    return [(r.owner[0], r.owner[1], r.object_id, wire(r.seq)) for r in matrix.records()]


def dump_record_keys(dump: Mapping[str, Any] | None) -> list[RecordKey]:
    """The same keys from a ``--dump-matrix`` document (a record without them is left out)."""
    out: list[RecordKey] = []
    for h in (dump or {}).get("hosts", []):
        for r in h.get("records", []):
            try:
                s = r["sequence"]
                out.append((int(s["site"]), int(s["host"]), int(r["object_id"]), int(s["number"])))
            except (KeyError, TypeError, ValueError):
                continue
    return out


def record_differences(
    manager: Iterable[Iterable[int]], host: Iterable[Iterable[int]]
) -> dict[str, list[list[int]]]:
    """How ``host``'s records differ from the terrain manager's (each as its key).

    lacks : objects the terrain manager has that the host does not (the manager's record);
    stale : objects the host holds at another sequence number (the manager's record);
    extra : objects only the host has (the host's record)."""
    m = {(a, b, c): d for a, b, c, d in (tuple(k) for k in manager)}
    h = {(a, b, c): d for a, b, c, d in (tuple(k) for k in host)}
    return {
        "lacks": [[*k, m[k]] for k in sorted(m) if k not in h],
        "stale": [[*k, m[k]] for k in sorted(m) if k in h and h[k] != m[k]],
        "extra": [[*k, h[k]] for k in sorted(h) if k not in m],
    }


# ----- a host's side of it ----------------------------------------------------------------------
class StatusTracker:
    """Keeps what a host reports: it watches the matrix (every record that changes it) and is told
    of reconciliations and detonations. ``clock``: seconds since the exercise's start."""

    def __init__(
        self,
        name: str,
        matrix: HostMatrix,
        clock: Callable[[], float],
        *,
        changed_at_start: bool = False,
        pid: int | None = None,
    ) -> None:
        self.name = name
        self.matrix = matrix
        self.clock = clock
        self.pid = pid
        self.started = clock()
        self.last_change: float | None = self.started if changed_at_start and len(matrix) else None
        self.last_reconciled: float | None = None
        self.last_detonation: float | None = None
        self._digest: str | None = None
        inner = matrix.watch

        def watch(old: Record | None, new: Record | None) -> None:
            if inner is not None:
                inner(old, new)
            self.last_change = self.clock()
            self._digest = None

        matrix.set_watch(watch)

    def reconciled(self, at: float | None = None) -> None:
        self.last_reconciled = self.clock() if at is None else at

    def detonated(self, at: float | None = None) -> None:
        self.last_detonation = self.clock() if at is None else at

    def digest(self) -> str:
        if self._digest is None:
            self._digest = self.matrix.digest()
        return self._digest

    def snapshot(self, *, firing: bool = False, in_flight: bool = False) -> HostStatus:
        m = self.matrix
        return HostStatus(
            name=self.name,
            digest=self.digest(),
            records=len(m),
            heads=tuple((k[0], k[1], wire(h)) for k, h in m.heads() if m.hosts[k].by_object),
            written=self.clock(),
            started=self.started,
            last_change=self.last_change,
            last_reconciled=self.last_reconciled,
            firing=firing,
            in_flight=in_flight,
            last_detonation=self.last_detonation,
            pid=self.pid,
        )


def write_status(path: Path, status: HostStatus) -> None:
    """Rewrite ``path`` atomically: a reader sees the old status or the new one, never half."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w") as fh:
            json.dump(status.to_json(), fh)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_status(path: Path, pid: int | None = None) -> HostStatus | None:
    """The status in ``path``; None when there is none, it is torn, or ``pid`` did not write it."""
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    s = HostStatus.from_json(doc) if isinstance(doc, dict) else None
    if s is None or (pid is not None and s.pid != pid):
        return None
    return s


class StatusReporter:
    """An engine that also rewrites its host's status file every ``period`` seconds of ``now``
    (the terrain manager's process: the pump calls :meth:`datagrams_to_send` every round).
    Everything else is the wrapped engine's."""

    def __init__(
        self, engine: Any, tracker: StatusTracker, path: Path, period: float = STATUS_PERIOD_S
    ) -> None:
        self.engine = engine
        self.tracker = tracker
        self.path = path
        self.period = period
        self._due = -1e18

    def receive_datagram(self, data: bytes, addr: tuple[str, int], now: float) -> None:
        self.engine.receive_datagram(data, addr, now)

    def datagrams_to_send(self, now: float) -> list[Outgoing]:
        out: list[Outgoing] = self.engine.datagrams_to_send(now)
        if now >= self._due:
            self._due = now + self.period
            write_status(self.path, self.tracker.snapshot())
        return out

    def next_timer(self) -> float | None:
        t: float | None = self.engine.next_timer()
        return t

    def handle_timer(self, now: float) -> None:
        self.engine.handle_timer(now)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.engine, name)


__all__ = [
    "DELIVERY_MARGIN_S",
    "MAX_FLIGHT_S",
    "MAX_WAIT_S",
    "STATUS_PERIOD_S",
    "Decision",
    "HostStatus",
    "StatusReporter",
    "StatusTracker",
    "convergence_doc",
    "converged_after",
    "deadline",
    "decide",
    "dump_record_keys",
    "read_status",
    "record_differences",
    "record_keys",
    "write_status",
]
