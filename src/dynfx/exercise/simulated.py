"""The exercise in one process, on the fake-clock network: the same engines, the same stopping rule.

``dynfx exercise`` runs real processes over real UDP for a minute; a fault matrix of dozens of
cells times many seeds cannot. :class:`Simulation` plays one exercise of an
:class:`~dynfx.exercise.plan.ExercisePlan` on :class:`dynfx.netsim.simnet.SimNet` instead, exactly
and reproducibly per seed:

- the terrain manager (with its recorder when it is to be killed) and the players are the engines
  the processes run, made with the processes' settings (:func:`dynfx.exercise.host.player_config`,
  :func:`~dynfx.exercise.host.receiver_faults`): players fire from the start (the last joins at
  ``late_join_at``) until ``duration``, then settle (:func:`dynfx.exercise.host.settle`); the
  view is a passive player;
- loss, duplication and reordering act where each host receives, the terrain manager included;
- ``partition``: the host's datagrams, both ways, are lost for the window;
- ``kill_manager_at``: the terrain manager vanishes with what it had on the wire (SIGKILL) and is
  built again from its recorder :data:`RESTART_DOWN_S` later, as the process would be;
- ``restart_player_at``: player 1 vanishes and comes back as a fresh engine (an empty terrain);
- from the settle time on, every :data:`~dynfx.exercise.convergence.STATUS_PERIOD_S` each host's
  :class:`~dynfx.exercise.convergence.StatusTracker` gives its status and
  :func:`~dynfx.exercise.convergence.decide` says whether the exercise may end, until
  :func:`~dynfx.exercise.convergence.deadline` -- the orchestrator's rule, unchanged.

:func:`run_matrix` runs the fault matrix of ``docs/reliability.md``.
"""

from __future__ import annotations

import functools
import statistics
import tempfile
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dynfx.exercise.convergence import (
    MAX_WAIT_S,
    STATUS_PERIOD_S,
    TERRAIN_MANAGER,
    HostStatus,
    StatusTracker,
    converged_after,
    deadline,
    decide,
    record_differences,
    record_keys,
)
from dynfx.exercise.host import player_config, receiver_faults, settle
from dynfx.exercise.plan import SITE, TERRAIN_MANAGER_HOST, ExercisePlan
from dynfx.netsim.simnet import Drop, SimNet
from dynfx.sansio import Addr, Outgoing
from dynfx.terrain.events import Detonated, Reconciled
from dynfx.terrain.manager import ManagerConfig, TerrainManager
from dynfx.terrain.player import Player
from dynfx.terrain.recorder import Recorder
from dynfx.terrain.world import World

#: the fake wall clock's start (DIS timestamps and the recorder's log read it)
EPOCH = 1_700_000_000.0
#: one-way latency of the fake loopback
LATENCY_S = 0.0005
#: a killed process is back this long after (a Python process that loads its world starts in ~1 s)
RESTART_DOWN_S = 1.0
SETTLE_S = 8.0

#: the stopping rule's signature: (terrain manager's status, every other host's) -> may it end?
Rule = Callable[[HostStatus | None, Mapping[str, HostStatus | None]], bool]


def evidence_rule(manager: HostStatus | None, hosts: Mapping[str, HostStatus | None]) -> bool:
    """The exercise's stopping rule (:func:`dynfx.exercise.convergence.decide`)."""
    return decide(manager, hosts).done


@dataclass
class _Host:
    name: str
    addr: Addr
    host_id: int
    engine: Any  # Player or TerrainManager
    world: World
    tracker: StatusTracker
    joined: float
    first_reconciled: float | None = None

    def status(self) -> HostStatus:
        e = self.engine
        if isinstance(e, Player):
            return self.tracker.snapshot(firing=e.firing, in_flight=e.flight is not None)
        return self.tracker.snapshot()


class _Watched:
    """A host's engine on the network, its events told to its tracker at their fake time."""

    def __init__(self, host: _Host) -> None:
        self.host = host

    def _events(self, now: float) -> None:
        h = self.host
        while (ev := h.engine.next_event()) is not None:
            if isinstance(ev, Reconciled):
                h.tracker.reconciled(now)
                if h.first_reconciled is None:
                    h.first_reconciled = now
            elif isinstance(ev, Detonated):
                h.tracker.detonated(now)

    def receive_datagram(self, data: bytes, addr: Addr, now: float) -> None:
        self.host.engine.receive_datagram(data, addr, now)
        self._events(now)

    def datagrams_to_send(self, now: float) -> list[Outgoing]:
        out: list[Outgoing] = self.host.engine.datagrams_to_send(now)
        return out

    def next_timer(self) -> float | None:
        t: float | None = self.host.engine.next_timer()
        return t

    def handle_timer(self, now: float) -> None:
        self.host.engine.handle_timer(now)
        self._events(now)


@dataclass(frozen=True)
class RunResult:
    """One simulated exercise.

    converged : the stopping rule ended it (not its time limit) and every host's ground agrees.
    ended : "converged" or "timeout"; ended_at, settle_end : seconds.
    last_change : the terrain manager's last change; after_last_change : per host, seconds from
        it until the host held it; worst : the largest of those.
    late_catch_up : the late joiner's first full reconciliation, seconds after it joined.
    differences : per host that differs at the end, what it lacks (only when it did not converge).
    """

    seed: int
    converged: bool
    ended: str
    ended_at: float
    settle_end: float
    last_change: float | None
    after_last_change: dict[str, float]
    worst: float
    late_catch_up: float | None
    records: int
    ground_identical: bool
    waiting: dict[str, str] = field(default_factory=dict)
    differences: dict[str, dict[str, list[list[int]]]] = field(default_factory=dict)
    faults: dict[str, int] = field(default_factory=dict)


class Simulation:
    """One exercise of ``plan`` on the fake-clock network (see the module docstring).

    ``rule``: the stopping rule (default: the exercise's); ``drop``: an extra
    :data:`~dynfx.netsim.simnet.Drop` hook; ``at``: ``(time, action(sim))`` pairs run at their
    time (a test's own events: a change made at the last moment, say)."""

    def __init__(
        self,
        plan: ExercisePlan,
        *,
        settle_s: float = SETTLE_S,
        max_wait_s: float = MAX_WAIT_S,
        rule: Rule = evidence_rule,
        drop: Drop | None = None,
        at: Iterable[tuple[float, Callable[[Simulation], None]]] = (),
        workdir: Path | None = None,
    ) -> None:
        self.plan = plan
        self.settle_s = settle_s
        self.max_wait_s = max_wait_s
        self.rule = rule
        self.extra_drop = drop
        self.actions: list[tuple[float, int, Callable[[Simulation], None]]] = []
        self._n = 0
        self.net = SimNet(latency=LATENCY_S, drop=self._drop)
        self.hosts: dict[str, _Host | None] = {}
        self.by_addr: dict[Addr, str] = {}
        self.workdir = workdir
        self._tmp: tempfile.TemporaryDirectory[str] | None = None
        self.db: Path | None = None
        self.recorder: Recorder | None = None
        if plan.kill_manager_at is not None:  # the recorder is what the restart comes back from
            if workdir is None:
                self._tmp = tempfile.TemporaryDirectory(prefix="dynfx-sim-")
                workdir = Path(self._tmp.name)
            self.db = workdir / f"terrain-{plan.seed}.sqlite"
            self.db.unlink(missing_ok=True)
        self.incarnations: dict[str, int] = {}
        self._injectors: list[Any] = []
        self._schedule(0.0, lambda s: s._start_manager())
        for i in range(plan.players):
            when = plan.late_join_at if i == plan.late_player else 0.0
            self._schedule(when, functools.partial(Simulation._start_player, index=i))
        self._schedule(0.0, lambda s: s._start_view())
        self._schedule(plan.duration_s, lambda s: s._stop_firing())
        if plan.kill_manager_at is not None:
            self._schedule(plan.kill_manager_at, lambda s: s._crash(TERRAIN_MANAGER))
            self._schedule(plan.kill_manager_at + RESTART_DOWN_S, lambda s: s._start_manager())
        if plan.restart_player_at is not None:
            i = plan.restarted_player
            name = f"player-{i + 1}"
            self._schedule(plan.restart_player_at, lambda s: s._crash(name))
            self._schedule(
                plan.restart_player_at + RESTART_DOWN_S,
                lambda s: s._start_player(i, restarted=True),
            )
        for t, action in at:
            self._schedule(t, action)

    # ----- hosts ------------------------------------------------------------------------------
    def _schedule(self, t: float, action: Callable[[Simulation], None]) -> None:
        self._n += 1
        self.actions.append((t, self._n, action))
        self.actions.sort(key=lambda a: (a[0], a[1]))

    def clock(self) -> float:
        return self.net.now

    def wall(self) -> float:
        return EPOCH + self.net.now

    def _add(
        self, name: str, addr: Addr, host_id: int, engine: Any, world: World, **kw: Any
    ) -> None:
        n = self.incarnations[name] = self.incarnations.get(name, -1) + 1
        inj = self.net.set_inbound(addr, receiver_faults(self.plan, host_id, n))
        self._injectors.append(inj)
        tracker = StatusTracker(name, engine.matrix, self.clock, **kw)
        h = _Host(name, addr, host_id, engine, world, tracker, joined=self.net.now)
        self.hosts[name] = h
        self.by_addr[addr] = name
        self.net.add(addr, _Watched(h))

    def _start_manager(self) -> None:
        plan = self.plan
        world = plan.world()
        if self.db is not None:
            self.recorder = Recorder(self.db)
        engine = TerrainManager(
            ManagerConfig(
                SITE,
                TERRAIN_MANAGER_HOST,
                exercise_id=plan.exercise_id,
                protocol_version=plan.protocol_version,
            ),
            wall=self.wall,
            recorder=self.recorder,
            frame=world.frame,
            ground=world.ground,
        )
        self._add(
            TERRAIN_MANAGER, plan.terrain_manager, TERRAIN_MANAGER_HOST, engine, world,
            changed_at_start=True,
        )  # fmt: skip

    def _start_player(self, index: int, *, restarted: bool = False) -> None:
        plan = self.plan
        world = plan.world()
        settling = self.net.now >= plan.duration_s
        config = player_config(plan, "player", index, restarted=restarted, settling=settling)
        engine = Player(config, wall=self.wall, frame=world.frame, ground=world.ground)
        name = f"player-{index + 1}"
        self._add(name, plan.player(index), plan.host_id("player", index), engine, world)

    def _start_view(self) -> None:
        plan = self.plan
        world = plan.world()
        engine = Player(
            player_config(plan, "view", 0), wall=self.wall, frame=world.frame, ground=world.ground
        )
        self._add("view", plan.view, plan.host_id("view"), engine, world)

    def _stop_firing(self) -> None:
        for h in self.hosts.values():
            if h is not None and isinstance(h.engine, Player):
                settle(h.engine)

    def _crash(self, name: str) -> None:
        h = self.hosts.get(name)
        if h is None:
            return
        self.net.crash(h.addr)
        self.hosts[name] = None
        if name == TERRAIN_MANAGER and self.recorder is not None:
            self.recorder.close()  # committed already: the engine commits before it sends
            self.recorder = None

    def _drop(self, now: float, src: Addr, dst: Addr, data: bytes) -> bool:
        p = self.plan.partition
        if p is not None:
            for a in (src, dst):
                if self.by_addr.get(a) == p[0] and self.plan.cut_off(p[0], now):
                    return True
        return self.extra_drop is not None and self.extra_drop(now, src, dst, data)

    @property
    def manager(self) -> TerrainManager | None:
        h = self.hosts.get(TERRAIN_MANAGER)
        engine: TerrainManager | None = None if h is None else h.engine
        return engine

    def statuses(self) -> tuple[HostStatus | None, dict[str, HostStatus | None]]:
        m = self.hosts.get(TERRAIN_MANAGER)
        others = {
            name: (None if h is None else h.status())
            for name, h in self.hosts.items()
            if name != TERRAIN_MANAGER
        }
        return (None if m is None else m.status()), others

    # ----- the run ------------------------------------------------------------------------------
    def run(self) -> RunResult:
        try:
            return self._run()
        finally:
            if self.recorder is not None:
                self.recorder.close()
                self.recorder = None
            if self._tmp is not None:
                self._tmp.cleanup()

    def _run(self) -> RunResult:
        plan = self.plan
        settle_end = plan.duration_s + self.settle_s
        busy_until: float | None = None
        tick = STATUS_PERIOD_S
        t = 0.0
        ended = "timeout"
        while True:
            while self.actions and self.actions[0][0] <= t:
                at, _, action = self.actions.pop(0)
                self.net.run(at)
                action(self)
            self.net.run(t)
            if t >= settle_end - 1e-9:
                manager, hosts = self.statuses()
                if self.rule(manager, hosts):
                    ended = "converged"
                    break
                if decide(manager, hosts).busy:
                    busy_until = t
                if t >= deadline(settle_end, busy_until, self.max_wait_s) - 1e-9:
                    break
            nxt = t + tick
            if self.actions and self.actions[0][0] < nxt:
                nxt = max(t, self.actions[0][0])
            t = nxt
        return self._result(ended, t, settle_end)

    def _result(self, ended: str, ended_at: float, settle_end: float) -> RunResult:
        manager, hosts = self.statuses()
        decision = decide(manager, hosts)
        m = self.hosts.get(TERRAIN_MANAGER)
        grounds = {name: h.world.ground.digest() for name, h in self.hosts.items() if h is not None}
        ground_ok = m is not None and all(g == grounds[TERRAIN_MANAGER] for g in grounds.values())
        after: dict[str, float] = {}
        if manager is not None:
            after = {
                name: round(converged_after(manager, s), 4)
                for name, s in hosts.items()
                if s is not None and s.digest == manager.digest
            }
        late_name = f"player-{self.plan.late_player + 1}"
        late = self.hosts.get(late_name)
        late_catch_up = (
            None
            if late is None or late.first_reconciled is None or self.incarnations[late_name] > 0
            else round(late.first_reconciled - late.joined, 4)
        )
        all_equal = manager is not None and all(
            s is not None and s.digest == manager.digest for s in hosts.values()
        )
        converged = ended == "converged" and all_equal and ground_ok
        differences: dict[str, dict[str, list[list[int]]]] = {}
        if not converged and m is not None:
            tm_keys = record_keys(m.engine.matrix)
            for name, h in self.hosts.items():
                if name == TERRAIN_MANAGER:
                    continue
                keys = [] if h is None else record_keys(h.engine.matrix)
                d = record_differences(tm_keys, keys)
                if any(d.values()):
                    differences[name] = d
        faults = {
            k: sum(getattr(inj, k) for inj in self._injectors)
            for k in ("lost", "duplicated", "reordered")
        }
        return RunResult(
            seed=self.plan.seed,
            converged=converged,
            ended=ended,
            ended_at=round(ended_at, 4),
            settle_end=settle_end,
            last_change=None if manager is None else manager.last_change,
            after_last_change=after,
            worst=max(after.values(), default=0.0),
            late_catch_up=late_catch_up,
            records=0 if manager is None else manager.records,
            ground_identical=ground_ok,
            waiting=decision.waiting,
            differences=differences,
            faults=faults,
        )


def simulate(plan: ExercisePlan, **kw: Any) -> RunResult:
    """One simulated exercise of ``plan`` (keywords: :class:`Simulation`'s)."""
    return Simulation(plan, **kw).run()


# ----- the fault matrix -------------------------------------------------------------------------
LOSSES = (0.0, 0.1, 0.3, 0.5)
DUP_REORDER = 0.1  # duplication and reordering, when on (the command: 0.1 each)
EVENTS = ("none", "partition", "kill-manager", "restart-player")
PARTITIONED = ("player-1", "view", "terrain-manager", "player-2")
PARTITION_S = 5.0


@dataclass(frozen=True)
class Cell:
    """One cell of the fault matrix: receivers' loss, duplication/reordering on or off, and one
    event (none, a partition, a terrain-manager kill, a player restart)."""

    loss: float
    dup_reorder: bool
    event: str

    @property
    def label(self) -> str:
        dr = "dup+reorder" if self.dup_reorder else "-"
        return f"loss {self.loss:g} / {dr} / {self.event}"

    def plan(self, seed: int, **over: Any) -> ExercisePlan:
        """The cell's exercise for ``seed``: the default exercise (3 players, the last joining at
        12 s, 30 s of firing every 3 s) with the cell's faults; the event's time and the
        partitioned host vary with the seed, over the firing."""
        kw: dict[str, Any] = {
            "seed": seed,
            "loss": self.loss,
            "duplication": DUP_REORDER if self.dup_reorder else 0.0,
            "reorder": DUP_REORDER if self.dup_reorder else 0.0,
        }
        when = 4.0 + (seed * 7919 % 220) / 10.0  # 4.0 .. 25.9 s
        if self.event == "partition":
            kw["partition"] = (PARTITIONED[seed % len(PARTITIONED)], when, PARTITION_S)
        elif self.event == "kill-manager":
            kw["kill_manager_at"] = when
        elif self.event == "restart-player":
            kw["restart_player_at"] = when
        elif self.event != "none":
            raise ValueError(f"unknown event {self.event!r}")
        kw.update(over)
        return ExercisePlan(**kw)


def cells() -> list[Cell]:
    """Every cell: loss x duplication/reordering x event (the baseline is the first)."""
    return [Cell(loss, dr, ev) for ev in EVENTS for dr in (False, True) for loss in LOSSES]


@dataclass(frozen=True)
class CellResult:
    cell: Cell
    runs: tuple[RunResult, ...]

    @property
    def failures(self) -> list[RunResult]:
        return [r for r in self.runs if not r.converged]

    def stats(self) -> dict[str, Any]:
        worst = [r.worst for r in self.runs if r.converged]
        late = [r.late_catch_up for r in self.runs if r.late_catch_up is not None]
        waited = [max(0.0, r.ended_at - r.settle_end) for r in self.runs if r.converged]
        return {
            "cell": self.cell.label,
            "loss": self.cell.loss,
            "dup_reorder": self.cell.dup_reorder,
            "event": self.cell.event,
            "runs": len(self.runs),
            "failures": len(self.failures),
            "failed_seeds": [r.seed for r in self.failures],
            "after_last_change_s": summary(worst),
            "late_joiner_catch_up_s": summary(late),
            "waited_past_settle_s": summary(waited),
        }


def summary(values: Sequence[float]) -> dict[str, float | None]:
    """Median, 95th percentile (nearest rank) and worst of ``values``."""
    if not values:
        return {"median": None, "p95": None, "worst": None}
    v = sorted(values)
    p95 = v[min(len(v) - 1, max(0, -(-95 * len(v) // 100) - 1))]
    return {
        "median": round(statistics.median(v), 4),
        "p95": round(p95, 4),
        "worst": round(v[-1], 4),
    }


def run_cell(cell: Cell, seeds: Iterable[int], **kw: Any) -> CellResult:
    return CellResult(cell, tuple(simulate(cell.plan(s), **kw) for s in seeds))


def run_matrix(
    seeds: Iterable[int], selected: Iterable[Cell] | None = None, **kw: Any
) -> list[CellResult]:
    """Every cell (or ``selected``) over ``seeds``."""
    seeds = list(seeds)
    return [run_cell(c, seeds, **kw) for c in (cells() if selected is None else selected)]


def markdown_table(results: Sequence[CellResult]) -> str:
    """The matrix as the Markdown table of ``docs/reliability.md``."""

    def f(v: float | None) -> str:
        return "-" if v is None else f"{v:.3f}"

    rows = [
        "| loss | dup+reorder | event | runs | failures | after the last change: median / p95 / "
        "worst (s) | late joiner catch-up: median / p95 / worst (s) | waited past the settle "
        "time: median / worst (s) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in results:
        s = r.stats()
        a, lj, w = s["after_last_change_s"], s["late_joiner_catch_up_s"], s["waited_past_settle_s"]
        rows.append(
            f"| {r.cell.loss:g} | {'on' if r.cell.dup_reorder else 'off'} | {r.cell.event} | "
            f"{s['runs']} | {s['failures']} | {f(a['median'])} / {f(a['p95'])} / {f(a['worst'])} | "
            f"{f(lj['median'])} / {f(lj['p95'])} / {f(lj['worst'])} | "
            f"{f(w['median'])} / {f(w['worst'])} |"
        )
    return "\n".join(rows) + "\n"


__all__ = [
    "EVENTS",
    "LOSSES",
    "RESTART_DOWN_S",
    "Cell",
    "CellResult",
    "RunResult",
    "Simulation",
    "cells",
    "evidence_rule",
    "markdown_table",
    "run_cell",
    "run_matrix",
    "simulate",
    "summary",
]
