"""The terrain-manager engine (thesis V.B.2): owns the terrain, turns detonations into craters,
answers Request ID and Request Object. Sans-IO; see :mod:`dynfx.terrain.engine`.

Rules beyond the thesis (docs/terrain.md):

- **Sequence numbers** regarding each owning host go up by one per change, unbounded inside
  (extended) and 16 bits on the wire. The *window policy* keeps every current record within 65535
  changes of the head: a record about to fall out is re-announced (refreshed) with a new number,
  so a 16-bit number always names one change.
- **Object IDs** are 16 bits per owning host, 0 meaning "new". A host holds at most 32767 current
  records (tombstones included: half the 16-bit window, so refreshes stay cheap). Fresh IDs are
  handed out 1, 2, 3 ...; when the host's table is full (or fresh IDs ran out) the ID of its oldest
  tombstone is reused -- a Create/Modify newer than the Deletion revives the ID on every host --
  and when no tombstone is left the change is refused and counted (``object_ids_exhausted``).
- **Recording**: every change goes to the recorder before its PDU is released; the recorder is
  committed at the start of :meth:`datagrams_to_send`, so nothing reaches the network unrecorded.
- **Replies** are paged (:mod:`dynfx.terrain.wire`) and rate-limited per requester and in total;
  pending reply jobs are bounded per requester and in total, and requesters are bounded too.
"""

from __future__ import annotations

import math
import random
from collections import OrderedDict, deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from typing import Any

from dynfx.dis import (
    CreateModify,
    Deletion,
    Detonation,
    EntityState,
    PointObjectState,
    ReplyId,
    ReplyObject,
    RequestId,
    RequestObject,
)
from dynfx.dis.point_object import crater_appearance
from dynfx.sansio import Addr, Outgoing
from dynfx.terrain.damage import CRATER_RESULTS, IMPACT_RESULTS, DamageTable
from dynfx.terrain.engine import EngineBase
from dynfx.terrain.entities import EntityTable
from dynfx.terrain.frame import Frame
from dynfx.terrain.matrix import (
    _F32X9,
    MAX_OBJECT_ID,
    Applied,
    Bounds,
    HostKey,
    HostMatrix,
    Record,
    tombstone,
)
from dynfx.terrain.recorder import Recorder
from dynfx.terrain.seqspace import MAX_CURRENT, WINDOW, back_from, unwrap, wire
from dynfx.terrain.wire import (
    entries_per_page,
    heads_entries,
    overlapping_pages,
    records_per_page,
    to_create_modify,
    to_deletion,
)

FROM_START = 1  # Request Object minimum 1: "from the first change" (thesis: unknown host -> 1)


@dataclass
class ManagerConfig:
    site: int
    host: int
    exercise_id: int = 1
    protocol_version: int = 6
    hosts: tuple[HostKey, ...] = ()
    max_datagram: int = 1472
    max_hosts: int = 4096
    reply_rate: float = 8e6  # bytes/s to one requester
    reply_burst: float = 256e3
    total_reply_rate: float = 32e6  # bytes/s to all requesters together
    max_requesters: int = 1024
    max_jobs_per_requester: int = 4
    max_jobs: int = 256
    bundle: bool = True  # several Create/Modify PDUs of one instant share a datagram
    log_replies: bool = False  # the PDU log keeps input and changes; replies can be re-derived
    point_objects: bool = False  # announce each crater as a DIS 7 Point Object State PDU too
    seed: int = 0


class _Bucket:
    __slots__ = ("rate", "burst", "tokens", "t")

    def __init__(self, rate: float, burst: float, now: float) -> None:
        self.rate, self.burst, self.tokens, self.t = rate, burst, burst, now

    def refill(self, now: float) -> None:
        if now > self.t:
            self.tokens = min(self.burst, self.tokens + (now - self.t) * self.rate)
            self.t = now

    def wait(self, n: int) -> float:
        """Seconds until ``n`` bytes may go (0 when they may go now)."""
        need = min(n, self.burst) - self.tokens
        return 0.0 if need <= 0 else need / self.rate


@dataclass
class _Job:
    dest: Addr
    pages: deque[Any]  # ReplyId or ReplyObject models still to send
    name: str
    head: bytes | None = None  # the next page, encoded (it may wait for the rate limiter)


class TerrainManager(EngineBase):
    def __init__(
        self,
        config: ManagerConfig,
        *,
        recorder: Recorder | None = None,
        damage: DamageTable | None = None,
        frame: Frame | None = None,
        wall: Callable[[], float] | None = None,
    ) -> None:
        kw: dict[str, Any] = {} if wall is None else {"wall": wall}
        super().__init__(
            config.site,
            config.host,
            exercise_id=config.exercise_id,
            protocol_version=config.protocol_version,
            max_datagram=config.max_datagram,
            frame=frame,
            **kw,
        )
        self.config = config
        self.recorder = recorder
        self.damage = damage or DamageTable.default()
        self.matrix = HostMatrix(config.hosts, max_hosts=config.max_hosts, max_records=MAX_CURRENT)
        self.matrix.add_host(self.address)
        self.next_object_id: dict[HostKey, int] = {}
        if recorder is not None:
            self.next_object_id.update(recorder.load(self.matrix))
        self.entities = EntityTable()
        self._rng = random.Random(config.seed)
        self._jobs: deque[_Job] = deque()
        self._requesters: OrderedDict[Addr, tuple[_Bucket, int]] = OrderedDict()
        self._total = _Bucket(config.total_reply_rate, config.reply_burst * 4, 0.0)
        self._blocked_until: float | None = None
        self.craters = 0
        self._refreshing = False

    # -- changes (thesis sendCM / sendDel) ---------------------------------------------------------
    def _allocate_object_id(self, owner: HostKey) -> int | None:
        nxt = self.next_object_id.get(owner, 1)
        hl = self.matrix.hosts[owner]
        if nxt <= MAX_OBJECT_ID and len(hl) < self.matrix.max_records:
            self.next_object_id[owner] = nxt + 1
            return nxt
        tombs = [r for r in hl.by_object.values() if r.deleted]
        if tombs:  # the oldest tombstone's ID: a newer Create/Modify revives it everywhere
            return min(tombs, key=lambda r: r.seq).object_id
        return None

    def _commit_change(self, rec: Record, name: str) -> Record:
        hl = self.matrix.add_host(rec.owner)
        assert hl is not None
        applied = hl.apply(rec, self.matrix.max_records)
        if applied not in (Applied.NEW, Applied.NEWER):  # pragma: no cover - engine invariant
            raise AssertionError(f"own change not applied: {applied}")
        if self.recorder is not None:
            self.recorder.record_change(rec, self.next_object_id.get(rec.owner, 1))
        pdu = to_deletion(rec) if name == "deletion" else to_create_modify(rec)
        self.send(self.encode(pdu), name, bundle=self.config.bundle)
        self.event("changed", record=rec, pdu=name)
        self._keep_window(rec.owner)
        return rec

    def _keep_window(self, owner: HostKey) -> None:
        """Refresh records about to leave the 16-bit window (see the module docstring)."""
        hl = self.matrix.hosts[owner]
        old = hl.oldest()
        if self._refreshing or old is None or hl.head - old.seq < WINDOW:
            return
        self._refreshing = True
        try:
            self._refresh(owner)
        finally:
            self._refreshing = False

    def _refresh(self, owner: HostKey) -> None:
        hl = self.matrix.hosts[owner]
        for _ in range(len(hl)):
            old = hl.oldest()
            if old is None or hl.head - old.seq < WINDOW:
                return
            fresh = replace(old, seq=hl.head + 1, time=self.header().timestamp)
            self._commit_change(fresh, "deletion" if old.deleted else "create_modify")
            self.stats.pdus_out["refresh"] += 1

    def create_modify(
        self,
        owner: HostKey,
        *,
        object_id: int = 0,
        object_type: int = 1,
        object_material: int = 1,
        location: tuple[float, float, float] = (0.0, 0.0, 0.0),
        orientation: tuple[float, float, float] = (0.0, 0.0, 0.0),
        height: tuple[float, float] = (0.0, 0.0),
        length: tuple[float, float] = (0.0, 0.0),
        width: tuple[float, float] = (0.0, 0.0),
        appearance: int = 1,
    ) -> Record | None:
        """Create (``object_id`` 0: a fresh ID) or modify an object owned by ``owner``."""
        hl = self.matrix.add_host(owner)
        if hl is None:
            self.stats.drops["host_table_full"] += 1
            return None
        if object_id == 0:
            oid = self._allocate_object_id(owner)
            if oid is None:
                self.stats.drops["object_ids_exhausted"] += 1
                self.event("refused", owner=owner, reason="object_ids_exhausted")
                return None
            object_id = oid
        elif object_id not in hl.by_object and len(hl) >= self.matrix.max_records:
            self.stats.drops["object_ids_exhausted"] += 1
            return None
        v = _F32X9.unpack(_F32X9.pack(*orientation, *height, *length, *width))
        rec = Record(
            owner,
            hl.head + 1,
            object_id,
            object_type,
            object_material,
            (float(location[0]), float(location[1]), float(location[2])),
            (v[0], v[1], v[2]),
            (v[3], v[4]),
            (v[5], v[6]),
            (v[7], v[8]),
            appearance,
            self.header().timestamp,
        )  # fmt: skip  (the f32 fields rounded as the wire rounds them)
        return self._commit_change(rec, "create_modify")

    def delete(self, owner: HostKey, object_id: int) -> Record | None:
        hl = self.matrix.hosts.get(owner)
        old = None if hl is None else hl.by_object.get(object_id)
        if hl is None or old is None or old.deleted:
            return None
        rec = tombstone(owner, hl.head + 1, object_id, old.location, self.header().timestamp)
        return self._commit_change(rec, "deletion")

    def test_create(self) -> Record | None:
        """Key ``a``: a test Create/Modify (a building somewhere in the terrain database)."""
        x, y = self._rng.uniform(500, 9500), self._rng.uniform(500, 9500)
        return self.create_modify(
            self.address, object_type=4, object_material=4, location=(x, y, 0.0),
            height=(0.0, 12.0), length=(-10.0, 10.0), width=(-8.0, 8.0),
        )  # fmt: skip

    def test_delete(self) -> Record | None:
        """Key ``d``: a test Deletion of the newest object still standing."""
        newest: Record | None = None
        for r in self.matrix.visible():
            if newest is None or (r.time, r.seq) > (newest.time, newest.seq):
                newest = r
        return None if newest is None else self.delete(newest.owner, newest.object_id)

    # -- detonations -> damage ----------------------------------------------------------------------
    def _detonation(self, pdu: Detonation) -> None:
        owner = (pdu.firing_entity_id[0], pdu.firing_entity_id[1])
        p = self.frame.point_from_ecef(pdu.location)
        if not all(math.isfinite(v) for v in p):
            self.stats.drops["bad_location"] += 1
            return
        bd = pdu.burst_descriptor
        self.entities.remove(tuple(pdu.munition_id))  # type: ignore[arg-type]
        if pdu.detonation_result in CRATER_RESULTS:
            c = self.damage.crater(bd.munition_type, bd.warhead, bd.quantity)
            if c is None:
                return
            r = c.diameter_m / 2.0
            rec = self.create_modify(
                owner, object_type=1, object_material=c.material, location=(p[0], p[1], 0.0),
                height=(-c.depth_m, 0.0), length=(-r, r), width=(-r, r), appearance=1,
            )  # fmt: skip
            if rec is not None:
                self.craters += 1
                self.event("crater", record=rec, rule=c.rule)
                if self.config.point_objects:
                    self._point_object(rec, c.diameter_m, c.depth_m, pdu.location)
        elif pdu.detonation_result in IMPACT_RESULTS:
            hit = self._object_at(p)
            if hit is None:
                return
            after = self.damage.impact(hit.object_type, hit.appearance, bd.warhead)
            if after is not None and after != hit.appearance:
                self.create_modify(
                    hit.owner, object_id=hit.object_id, object_type=hit.object_type,
                    object_material=hit.object_material, location=hit.location,
                    orientation=hit.orientation, height=hit.height, length=hit.length,
                    width=hit.width, appearance=after,
                )  # fmt: skip

    def _point_object(
        self, rec: Record, diameter: float, depth: float, ecef: tuple[float, float, float]
    ) -> None:
        """The crater for simulators that know only standard DIS (Point Object State, 1.1.3)."""
        pos = PointObjectState(
            object_id=(rec.owner[0], rec.owner[1], rec.object_id),
            update_number=wire(rec.seq),
            location=ecef,
            specific_appearance=crater_appearance(diameter, depth),
            requester_id=self.address,
        )
        self.send(self.encode(pos), "point_object_state", bundle=self.config.bundle)

    def _object_at(self, p: tuple[float, float, float]) -> Record | None:
        """The standing non-crater object whose footprint holds ``p`` (5 m tolerance)."""
        best: Record | None = None
        for r in self.matrix.visible():
            if r.object_type == 1:
                continue
            dx, dy = p[0] - r.location[0], p[1] - r.location[1]
            inside = (
                r.length[0] - 5 <= dx <= r.length[1] + 5 and r.width[0] - 5 <= dy <= r.width[1] + 5
            )
            if inside and (best is None or r.seq > best.seq):
                best = r
        return best

    # -- requests -------------------------------------------------------------------------------------
    def _admit_job(self, addr: Addr, now: float) -> bool:
        entry = self._requesters.get(addr)
        if entry is None:
            if len(self._requesters) >= self.config.max_requesters:
                idle = next((a for a, (_, n) in self._requesters.items() if n == 0), None)
                if idle is None:
                    self.stats.drops["requester_table_full"] += 1
                    return False
                del self._requesters[idle]
            entry = (_Bucket(self.config.reply_rate, self.config.reply_burst, now), 0)
        self._requesters[addr] = entry
        self._requesters.move_to_end(addr)
        if (
            entry[1] >= self.config.max_jobs_per_requester
            or len(self._jobs) >= self.config.max_jobs
        ):
            self.stats.drops["request_queue_full"] += 1
            return False
        self._requesters[addr] = (entry[0], entry[1] + 1)
        return True

    def _request_id(self, addr: Addr, now: float) -> None:
        if not self._admit_job(addr, now):
            return
        heads = [(k, h) for k, h in self.matrix.heads() if h > 0 and k != self.address]
        own = heads_entries([(self.address, self.matrix.hosts[self.address].head)])
        # every page starts with the terrain manager's own entry: players recognise it by that,
        # whichever page arrives first
        others = heads_entries(heads)
        n = entries_per_page(self.max_datagram) - 1
        pages = [
            ReplyId(entries=tuple(own + others[i : i + n]))
            for i in range(0, max(len(others), 1), n)
        ]
        self._jobs.append(_Job(addr, deque(pages), "reply_id"))

    def reply_chain(self, pdu: RequestObject) -> tuple[HostKey, list[Record], bool] | None:
        """The records answering ``pdu`` (with brackets when only sequence bounds limit it)."""
        owner = pdu.min_sequence.owner
        hl = self.matrix.hosts.get(owner)
        if hl is None or not hl.by_object:
            return None
        hi_unclamped = unwrap(pdu.max_sequence.number, hl.head)
        hi = min(hi_unclamped, hl.head)
        if pdu.min_sequence.number == FROM_START:
            lo = -(1 << 62)
        else:
            lo = back_from(pdu.max_sequence.number, pdu.min_sequence.number, hi_unclamped)
        b = Bounds(lo, hi, pdu.min_time, pdu.max_time, pdu.min_bounds, pdu.max_bounds)
        chain = self.matrix.select(owner, b)
        if not b.everywhere:
            return owner, chain, False
        prev = hl.before(lo)
        after = hl.after(hi)
        head = hl.record_at(hl.head)
        front = [prev] if prev is not None else ([head] if head is not None else [])
        back = [after] if after is not None else []
        return owner, front + chain + back, True

    def _request_object(self, pdu: RequestObject, addr: Addr, now: float) -> None:
        if pdu.min_sequence.owner != pdu.max_sequence.owner:
            self.stats.drops["bad_request"] += 1
            return
        got = self.reply_chain(pdu)
        if got is None:
            self.stats.drops["unknown_host_requested"] += 1
            return
        if not self._admit_job(addr, now):
            return
        _, chain, _ = got
        pages = overlapping_pages(chain, records_per_page(self.max_datagram))
        replies = [ReplyObject(records=tuple(to_create_modify(r) for r in p)) for p in pages]
        if not replies:  # a filtered request that nothing matched: say so with an empty reply
            replies = [ReplyObject(records=())]
        self._jobs.append(_Job(addr, deque(replies), "reply_object"))

    # -- sans-IO interface ------------------------------------------------------------------------------
    def receive_datagram(self, data: bytes, addr: Addr, now: float) -> None:
        if self.recorder is not None:
            self.recorder.log(self.wall(), "in", f"{addr[0]}:{addr[1]}", data)
        for _header, pdu in self.decode(data, now):
            t = type(pdu)
            if t is Detonation:
                self._detonation(pdu)
            elif t is RequestId:
                self._request_id(addr, now)
            elif t is RequestObject:
                self._request_object(pdu, addr, now)
            elif t is EntityState:
                if (pdu.entity_id[0], pdu.entity_id[1]) != self.address:
                    self.entities.update(pdu, now)
            elif t in (CreateModify, Deletion, ReplyId, ReplyObject):
                # only the terrain manager sends these; anyone else is an impostor or a loop
                self.stats.drops["not_terrain_manager"] += 1

    def datagrams_to_send(self, now: float) -> list[Outgoing]:
        self._flush_bundle()
        if self.recorder is not None:
            # the changes and the datagrams announcing them, written before they are sent
            t = self.wall()
            for data, dest in self._out:
                if dest is None:
                    self.recorder.log(t, "out", "*", data)
            self.recorder.commit()
        self._release_replies(now)
        return self._drain(now)

    def _release_replies(self, now: float) -> None:
        self._blocked_until = None
        self._total.refill(now)
        while self._jobs:
            job = self._jobs[0]
            bucket, njobs = self._requesters.get(job.dest, (None, 0))
            if bucket is None:  # pragma: no cover - requesters with jobs are never evicted
                self._jobs.popleft()
                continue
            bucket.refill(now)
            if job.head is None:
                job.head = self.encode(job.pages[0])
            data = job.head
            wait = max(bucket.wait(len(data)), self._total.wait(len(data)))
            if wait > 1e-6:  # (float rounding must not turn a deadline into a busy loop)
                self._blocked_until = now + wait
                return
            bucket.tokens -= len(data)
            self._total.tokens -= len(data)
            job.pages.popleft()
            job.head = None
            if self.recorder is not None and self.config.log_replies:
                self.recorder.log(self.wall(), "out", f"{job.dest[0]}:{job.dest[1]}", data)
            self.send(data, job.name, job.dest)
            if not job.pages:
                self._jobs.popleft()
                self._requesters[job.dest] = (bucket, njobs - 1)

    def next_timer(self) -> float | None:
        return self._blocked_until

    def handle_timer(self, now: float) -> None:
        self.entities.expire(now)

    @property
    def pending_replies(self) -> int:
        return sum(len(j.pages) for j in self._jobs)

    def hosts_seen(self) -> Iterable[HostKey]:
        return self.matrix.hosts.keys()
