"""The player engine (thesis V.B.2): keeps its terrain in step with the terrain manager, fires
missiles one at a time, shows other hosts' entities. Sans-IO; see :mod:`dynfx.terrain.engine`.

Reconciliation (docs/terrain.md):

1. On joining and every ``reconcile_interval`` seconds (thesis: about a minute) send Request ID
   with each known host's newest sequence number (thesis sendReqID).
2. A Reply ID from the terrain manager gives every owning host's head (thesis compareReplyID).
3. Per owning host, the player knows which sequence numbers up to the head it has *resolved*:
   received, or proven superseded by a Reply Object chain (:mod:`dynfx.terrain.wire`). The
   unresolved ones are holes -- including a lost PDU followed by a received one, which the thesis's
   head-only comparison cannot see. One Request Object per owning host with holes asks for the
   span from the first hole to the last (minimum 1 when nothing below is known: thesis's "from
   sequence number 1").
4. Reply Object pages are applied as Create/Modify PDUs (thesis updateTerrain) and resolve what
   they prove; a live Create/Modify that skips numbers schedules a repair after ``repair_delay``
   (a reordered PDU may still come); unresolved holes are asked for again every ``repair_retry``.

Create/Modify, Deletion, Reply ID and Reply Object are accepted only from the terrain manager: its
transport address is configured, or learnt from the first Reply ID whose first entry is the
terrain manager's simulation address (its own entry, which the terrain manager always lists first).
"""

from __future__ import annotations

import math
import random
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from dynfx.dis import (
    CreateModify,
    Deletion,
    Detonation,
    EntityState,
    Header,
    PduType,
    ReplyId,
    ReplyObject,
    RequestId,
    RequestObject,
    SequenceRecord,
)
from dynfx.dis.batch import decode_reply_object_pages, reply_objects_only
from dynfx.dis.batch_state import PduIndex, index_datagrams
from dynfx.dis.paging import entries_per_pdu
from dynfx.dis.seq import WINDOW, unwrap, wire
from dynfx.sansio import Addr, Outgoing
from dynfx.terrain.engine import BATCH_MIN, EngineBase
from dynfx.terrain.entities import DEACTIVATED, TIMEOUT_S, EntityId, EntityTable
from dynfx.terrain.events import (
    Changed,
    Detonated,
    Launched,
    Reconciled,
    Reset,
    TerrainManagerLearnt,
)
from dynfx.terrain.frame import Frame, Vec3
from dynfx.terrain.heightfield import HeightField
from dynfx.terrain.intervals import IntervalSet
from dynfx.terrain.matrix import HostKey, HostMatrix, Record
from dynfx.terrain.missile import (
    CLEARANCE_M,
    FLIGHT_STEP_S,
    Flight,
    detonation_pdu,
    fire_pdu,
    first_impact,
    launcher_position,
    launcher_state_pdu,
    meet_ground,
    missile_state_pdu,
    plan_flight,
)
from dynfx.terrain.wire import from_create_modify, from_deletion, record_rows

FROM_START = 1
STALE_BEHIND = 1024  # a Reply ID head further behind ours means we lost track: start afresh
MIN_EXT = -(1 << 62)
HEARTBEAT_S = 5.0
#: what ``receive_datagram`` does with a PDU of a class: ``handler(pdu, header, addr, now)``
Handler = Callable[[Any, Header, Addr, float], None]
#: a Reply Object record as :func:`dynfx.terrain.wire.record_rows` gives it: its integers
#: (site, host, number, object ID, type, material, appearance) and its twelve floats
PageRow = tuple[Sequence[int], Sequence[float]]


def _row(cm: CreateModify) -> PageRow:
    q = cm.sequence
    return (
        (q.site, q.host, q.number, cm.object_id, cm.object_type, cm.object_material,
         cm.appearance),
        (*cm.location, *cm.orientation, *cm.height, *cm.length, *cm.width),
    )  # fmt: skip


@dataclass
class PlayerConfig:
    site: int
    host: int
    terrain_manager: HostKey
    exercise_id: int = 1
    protocol_version: int = 6
    max_datagram: int = 1472
    terrain_manager_addr: Addr | None = None
    reconcile_interval: float = 60.0
    repair_delay: float = 0.25
    repair_retry: float = 0.5
    fire_interval: float = 10.0
    auto_fire: bool = False
    max_missiles: int | None = None
    #: send the launcher's Entity State heartbeat (a passive follower, a stealth view, does not)
    announce: bool = True
    seed: int = 0
    speed: float = 300.0
    es_interval: float = 1.0
    max_hosts: int = 4096
    # the gunner: aim(rng, launcher, shot) -> (target point or None, target entity ID or None);
    # shot counts from 0. A target entity makes the Detonation an entity impact on it.
    aim: Callable[[random.Random, Vec3, int], tuple[Vec3 | None, EntityId | None]] | None = None
    # over a ground: metres the arcs pass over the ground under their straight line (None: no
    # loft, the plain arc for the speed, which a ridge in the way stops)
    clearance: float | None = CLEARANCE_M


@dataclass
class HostSync:
    """What a player knows of one owning host's sequence numbers (extended)."""

    head: int
    resolved: IntervalSet = field(default_factory=IntervalSet)
    asked: float = -1e18  # when a Request Object last went out
    heard: float = -1e18  # when a Reply Object page last came in

    def holes(self) -> list[tuple[int, int]]:
        return self.resolved.gaps(self.head - WINDOW + 1, self.head)


class Player(EngineBase):
    def __init__(
        self,
        config: PlayerConfig,
        *,
        wall: Callable[[], float],
        frame: Frame | None = None,
        ground: HeightField | None = None,
    ) -> None:
        """``wall``: the wall clock (seconds since the epoch) of the DIS timestamps it sends;
        ``ground``: the height field its missiles fly over and its matrix's craters deform."""
        super().__init__(
            config.site,
            config.host,
            wall=wall,
            exercise_id=config.exercise_id,
            protocol_version=config.protocol_version,
            max_datagram=config.max_datagram,
            frame=frame,
            ground=ground,
        )
        self.entries_per_page = entries_per_pdu(config.max_datagram)
        self.config = config
        self.matrix = HostMatrix(max_hosts=config.max_hosts)
        self.follow_ground(self.matrix)
        self.sync: dict[HostKey, HostSync] = {}
        self.tm_addr: Addr | None = config.terrain_manager_addr
        self.entities = EntityTable()
        self.rng = random.Random(config.seed * 7919 + config.site * 65536 + config.host)
        self.launcher: Vec3 = launcher_position(config.site, config.host, ground=self.ground)
        self.firing = config.auto_fire
        self.flight: Flight | None = None
        self._checked = 0.0  # flight time up to which the flight's path was checked live
        self.fired = 0
        self.detonations: list[Vec3] = []
        self.last_reconciled: float | None = None
        self.joined_at: float | None = None  # engine time of the first Request ID
        self._started = False
        self._reqid_at = 0.0
        self._repair_at: float | None = None
        self._fire_at: float | None = None
        self._es_at: float | None = None
        self._heartbeat_at = 0.0
        self._event_no = 0
        self._handlers: dict[type, Handler] = {
            CreateModify: self._on_live,
            Deletion: self._on_live,
            ReplyId: self._on_reply_id,
            ReplyObject: self._on_reply_object,
            EntityState: self._on_entity_state,
            Detonation: self._on_detonation,
        }

    # -- reconciliation -------------------------------------------------------------------------------
    def _host(self, key: HostKey, number: int) -> HostSync | None:
        s = self.sync.get(key)
        if s is None:
            if self.matrix.add_host(key) is None or len(self.sync) >= self.config.max_hosts:
                self.stats.drops["host_table_full"] += 1
                return None
            s = self.sync[key] = HostSync(head=number)
        return s

    def _reset(self, key: HostKey, number: int) -> HostSync:
        self.matrix.drop_host(key)
        self.matrix.add_host(key)
        s = self.sync[key] = HostSync(head=number)
        self.emit(Reset(key))
        return s

    def _apply(self, s: HostSync, rec_seq: int) -> None:
        if rec_seq > s.head:
            s.head = rec_seq
        s.resolved.add(rec_seq, rec_seq)

    def _on_live(
        self, pdu: CreateModify | Deletion, header: Header, addr: Addr, now: float
    ) -> None:
        if not self._from_tm(addr, pdu):
            return
        key = pdu.sequence.owner
        s = self._host(key, pdu.sequence.number)
        if s is None:
            return
        old_head = s.head
        ext = unwrap(pdu.sequence.number, s.head)
        if isinstance(pdu, CreateModify):
            rec, kind = from_create_modify(pdu, ext, header.timestamp), PduType.CREATE_MODIFY
        else:
            rec, kind = from_deletion(pdu, ext, header.timestamp), PduType.DELETION
        applied = self.matrix.apply(rec)
        self.emit(Changed(rec, kind, applied))
        self._apply(s, ext)
        if ext > old_head + 1 or s.holes():
            self._schedule_repair(now + self.config.repair_delay)

    def _on_reply_id(self, pdu: ReplyId, header: Header, addr: Addr, now: float) -> None:
        if not self._from_tm(addr, pdu):
            return
        for e in pdu.entries:
            key = e.owner
            s = self.sync.get(key)
            if s is None:
                s = self._host(key, e.number)
                if s is None:
                    continue
                if e.number == 0:  # listed without changes (the terrain manager's own entry)
                    s.resolved.add(MIN_EXT, 0)
            else:
                ext = unwrap(e.number, s.head)
                if ext > s.head:
                    s.head = ext
                elif s.head - ext > STALE_BEHIND:
                    s = self._reset(key, e.number)
        self.last_reconciled = now
        if any(s.holes() for s in self.sync.values()):
            self._schedule_repair(now)
        else:
            self.emit(Reconciled(len(self.sync)))

    def _on_reply_object(self, pdu: ReplyObject, header: Header, addr: Addr, now: float) -> None:
        if not self._from_tm(addr, pdu):
            return
        if pdu.records:
            self._apply_page([_row(cm) for cm in pdu.records], now)

    def _apply_page(self, rows: Sequence[PageRow], now: float) -> None:
        """One Reply Object page (its records as rows, in the page's order): the records go into
        the matrix, and the numbers the page proves resolved are marked so."""
        site, host = rows[0][0][0], rows[0][0][1]
        key = (site, host)
        if any(n[0] != site or n[1] != host for n, _ in rows):
            self.stats.drops["bad_reply"] += 1
            return
        s = self._host(key, rows[0][0][2])
        if s is None:
            return
        s.heard = now
        exts: list[int] = []
        hl = self.matrix.add_host(key)  # the page is one host's: its list takes the run
        if hl is None:  # pragma: no cover - _host made the list
            return
        apply, limit = hl.apply, self.matrix.max_records
        for (_, _, number, oid, otype, material, app), f in rows:
            ext = unwrap(number, s.head)
            apply(
                Record(
                    key, ext, oid, otype, material, (f[0], f[1], f[2]), (f[3], f[4], f[5]),
                    (f[6], f[7]), (f[8], f[9]), (f[10], f[11]), app,
                ),
                limit,
            )  # fmt: skip
            if ext > s.head:
                s.head = ext
            exts.append(ext)
        start = 0
        if len(exts) >= 2 and exts[0] >= exts[1]:  # head first: nothing current below exts[1]
            s.resolved.add(MIN_EXT, exts[1])
            s.resolved.add(exts[0], exts[0])
            start = 1
        # each ascending run of the chain is proven whole: its records, and nothing current between
        run = exts[start]
        for a, b in zip(exts[start:], exts[start + 1 :], strict=False):
            if b <= a:
                s.resolved.add(run, a)
                run = b
        s.resolved.add(run, exts[-1])
        s.resolved.trim_below(s.head - WINDOW + 1 - 1)
        if not s.holes():
            self.last_reconciled = now
            s.asked = s.heard = -1e18  # answered: the next host may be asked at once
            if not any(h.holes() for h in self.sync.values()):
                self.emit(Reconciled(len(self.sync)))
            else:
                self._schedule_repair(now)

    def _schedule_repair(self, at: float) -> None:
        if self._repair_at is None or at < self._repair_at:
            self._repair_at = at

    def _repair(self, now: float) -> None:
        """Ask for the holes of one owning host at a time: the next host's Request Object goes
        when the last one's answer is in (flow control by the receiver: a reply never waits
        behind another of ours at the terrain manager, so its silence means loss), or when
        ``repair_retry`` passed without a page."""
        self._repair_at = None
        wanting = [(key, self.sync[key]) for key in sorted(self.sync) if self.sync[key].holes()]
        if not wanting:
            return
        if not any(now - max(s.asked, s.heard) < self.config.repair_retry for _, s in wanting):
            key, s = wanting[0]
            holes = s.holes()
            lo, hi = holes[0][0], holes[-1][1]
            bottom = s.head - WINDOW + 1
            lo_wire = FROM_START if lo <= bottom or lo <= 1 else wire(lo)
            req = RequestObject(
                min_sequence=SequenceRecord(key[0], key[1], lo_wire),
                max_sequence=SequenceRecord(key[0], key[1], wire(hi)),
            )
            self.send(self.encode(req), "request_object", self.tm_addr)
            s.asked = now
        self._schedule_repair(now + self.config.repair_retry)

    def request_id(self, now: float) -> None:
        """Thesis sendReqID: each known host's newest sequence number."""
        entries = [SequenceRecord(k[0], k[1], wire(h)) for k, h in self.matrix.heads() if h > 0]
        n = self.entries_per_page
        for i in range(0, max(len(entries), 1), n):
            self.send(
                self.encode(RequestId(entries=tuple(entries[i : i + n]))),
                "request_id",
                self.tm_addr,
            )
        self._reqid_at = now + self.config.reconcile_interval

    def holes(self) -> dict[HostKey, list[tuple[int, int]]]:
        return {k: h for k, s in self.sync.items() if (h := s.holes())}

    # -- missiles (their PDUs: dynfx.terrain.missile) ------------------------------------------------
    def start_firing(self, now: float) -> None:
        """Key ``end``: periodic firing starts (the first missile now, if the launcher is free)."""
        self.firing = True
        if self.flight is None:
            self._fire_at = now

    def reset_launcher(self) -> None:
        """Key ``delete``: the launcher stops and forgets its missile."""
        self.firing = False
        self.flight = None
        self._fire_at = None
        self._es_at = None

    def fire(self, now: float) -> Flight | None:
        if self.flight is not None:
            return None  # one at a time
        if self.config.max_missiles is not None and self.fired >= self.config.max_missiles:
            self.firing = False
            return None
        target: Vec3 | None = None
        entity: EntityId | None = None
        if self.config.aim is not None:
            target, entity = self.config.aim(self.rng, self.launcher, self.fired)
        self.fired += 1
        self._event_no += 1
        f = plan_flight(
            self.rng,
            self.launcher,
            now,
            1 + self.fired,
            self._event_no,
            self.config.speed,
            target,
            ground=self.ground,
            clearance=self.config.clearance,
        )
        if self.ground is not None:
            f = meet_ground(f, self.ground)  # a ridge in the way ends it there
        if entity is not None:
            f = replace(f, target_entity=entity)
        self.flight = f
        self._checked = 0.0
        self.send(self.encode(fire_pdu(f, self.address, self.frame)), "fire")
        self._missile_state(now)
        self.emit(Launched(f.number, f.target))
        return f

    def _missile_state(self, now: float, deactivated: bool = False) -> None:
        f = self.flight
        if f is None:
            return
        es = missile_state_pdu(f, now, self.address, self.frame, deactivated=deactivated)
        self.send(self.encode(es), "entity_state")
        self._es_at = None if deactivated else now + self.config.es_interval

    def _check_ground(self, now: float) -> None:
        """Check the path flown since the last check (whole chords of the flight's grid) against
        the ground as it is now -- a crater may have changed it since the launch: the flight
        ends at the first hit, which makes it due now."""
        f, ground = self.flight, self.ground
        if f is None or ground is None:
            return
        flown = now - f.launched
        until = (
            f.duration if flown >= f.duration else math.floor(flown / FLIGHT_STEP_S) * FLIGHT_STEP_S
        )
        if until <= self._checked:
            return
        hit = first_impact(f, ground, self._checked, until)
        if hit is None:
            self._checked = until
        else:
            self.flight = replace(f, duration=hit[0], impact=hit[1])

    def _detonate(self, now: float) -> None:
        f = self.flight
        assert f is not None
        det = detonation_pdu(f, self.address, self.frame)
        self._missile_state(f.lands, deactivated=True)
        self.send(self.encode(det), "detonation")
        self.detonations.append(f.point)
        self.emit(Detonated(f.number, f.point))
        self.flight = None
        if self.firing:
            self._fire_at = max(now, f.launched + self.config.fire_interval)

    def _heartbeat(self, now: float) -> None:
        if not self.config.announce:
            self._heartbeat_at = math.inf
            return
        es = launcher_state_pdu(self.launcher, self.address, self.frame)
        self.send(self.encode(es), "entity_state")
        self._heartbeat_at = now + HEARTBEAT_S

    # -- sans-IO interface -------------------------------------------------------------------------------
    def _from_tm(self, addr: Addr, pdu: Any) -> bool:
        """Whether ``addr`` speaks for the terrain (Create/Modify, Deletion, Reply ID, Reply
        Object); the PDU is counted as dropped when it does not."""
        if self.tm_addr is not None:
            if addr == self.tm_addr:
                return True
        elif (
            type(pdu) is ReplyId
            and pdu.entries
            and pdu.entries[0].owner == tuple(self.config.terrain_manager)
        ):
            self.tm_addr = addr  # learnt: from now on only this address speaks for the terrain
            self.emit(TerrainManagerLearnt(addr))
            return True
        self.stats.drops["not_terrain_manager"] += 1
        return False

    def _on_entity_state(self, pdu: EntityState, header: Header, addr: Addr, now: float) -> None:
        if (pdu.entity_id[0], pdu.entity_id[1]) == self.address:
            return
        if pdu.appearance & DEACTIVATED:
            self.entities.remove(tuple(pdu.entity_id))  # type: ignore[arg-type]
        else:
            self.entities.update(pdu, now)

    def _on_detonation(self, pdu: Detonation, header: Header, addr: Addr, now: float) -> None:
        self.entities.remove(tuple(pdu.munition_id))  # type: ignore[arg-type]

    def receive_datagrams(self, batch: Sequence[tuple[bytes, Addr]], now: float) -> None:
        """A receive round's datagrams, in order: the same as :meth:`receive_datagram` on each,
        with the terrain manager's datagrams of nothing but Reply Object pages (a catch-up)
        decoded in one step and applied page by page."""
        tm = self.tm_addr
        if tm is None or len(batch) < BATCH_MIN:
            for data, addr in batch:
                self.receive_datagram(data, addr, now)
            return
        datagrams = [data for data, _ in batch]
        idx = index_datagrams(datagrams)
        pages = reply_objects_only(datagrams, self.exercise_id, idx).tolist()
        self.in_runs(
            batch,
            [f and addr == tm for f, (_, addr) in zip(pages, batch, strict=True)],
            lambda run, index: self._receive_reply_pages(run, now, index),
            lambda data, addr: self.receive_datagram(data, addr, now),
            idx,
        )

    def _receive_reply_pages(
        self, datagrams: list[bytes], now: float, index: PduIndex | None
    ) -> None:
        self.count_in(datagrams, now)
        arrays, counts = decode_reply_object_pages(datagrams, index)
        self.stats.pdus_in[ReplyObject.NAME] += len(counts)
        ints, floats = record_rows(arrays)
        rows: list[PageRow] = list(zip(ints, floats, strict=True))
        start = 0
        for n in counts:
            if n:
                self._apply_page(rows[start : start + n], now)
            start += n

    def receive_datagram(self, data: bytes, addr: Addr, now: float) -> None:
        for header, pdu in self.decode(data, now):
            self.handle_pdu(header, pdu, addr, now)

    def handle_pdu(self, header: Header, pdu: Any, addr: Addr, now: float) -> None:
        """One decoded PDU from ``addr``; a class the player does not handle is ignored."""
        handler = self._handlers.get(type(pdu))
        if handler is not None:
            handler(pdu, header, addr, now)

    def next_timer(self) -> float | None:
        if not self._started:
            return 0.0
        ts = [self._reqid_at, self._heartbeat_at]
        for t in (self._repair_at, self._fire_at, self._es_at):
            if t is not None:
                ts.append(t)
        if self.flight is not None:
            ts.append(self.flight.lands)
        if self.entities.entities:
            ts.append(next(iter(self.entities.entities.values())).received + TIMEOUT_S)
        return min(ts)

    def handle_timer(self, now: float) -> None:
        if not self._started:
            self._started = True
            self.joined_at = now
            self.request_id(now)
            self._heartbeat(now)
            if self.firing:
                self._fire_at = now
        if now >= self._reqid_at:
            self.request_id(now)
        if now >= self._heartbeat_at:
            self._heartbeat(now)
        if self._repair_at is not None and now >= self._repair_at:
            self._repair(now)
        if self.flight is not None:
            self._check_ground(now)
        if self.flight is not None and now >= self.flight.lands:
            self._detonate(now)
        if self.flight is not None and self._es_at is not None and now >= self._es_at:
            self._missile_state(now)
        if self._fire_at is not None and now >= self._fire_at and self.flight is None:
            self._fire_at = None
            if self.firing:
                self.fire(now)
        self.entities.expire(now)

    def datagrams_to_send(self, now: float) -> list[Outgoing]:
        return self._drain(now)
