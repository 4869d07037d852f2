"""The host matrix (thesis V.B.1): every destructible entity, per owning host, newest first.

The thesis kept a doubly linked list per host; we keep its meaning, not its lists:

- a host appears when it is read from the host file or first seen (V.B.1 a, b, l);
- each host's records are ordered by sequence number, highest first (V.B.1 d, j);
- a record for a known object overwrites the stored one only when its sequence number is newer
  (V.B.1 j) -- so the newest change regarding every object wins whatever order PDUs arrive in;
- a Deletion keeps a tombstone (appearance 0) even for an object never seen (V.B.1 k), so an older
  Create/Modify arriving after it cannot bring the object back;
- :meth:`HostMatrix.select` returns the records regarding one host whose sequence number, time and
  location all lie inside a Request Object's bounds (V.B.1 i; the thesis hard-coded time and place).

Sequence numbers here are *extended* integers (:mod:`dynfx.dis.seq`); the engines convert
to and from the 16-bit wire values. A tombstone holds only what a Deletion carries (object ID,
location, sequence number) so that every host stores the same bytes for it whichever PDUs it saw.
"""

from __future__ import annotations

import hashlib
import json
import struct
from bisect import bisect_left, insort
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from enum import Enum
from typing import Any

from dynfx.dis.enums import Appearance
from dynfx.dis.seq import wire

HostKey = tuple[int, int]  # (site, host)
Vec3 = tuple[float, float, float]
Pair = tuple[float, float]

DELETED = Appearance.DELETED
MAX_OBJECT_ID = 0xFFFF
_F32 = struct.Struct(">f")


def f32(x: float) -> float:
    """``x`` as the nearest 32-bit float (what the wire keeps of an f32 field)."""
    return float(_F32.unpack(_F32.pack(x))[0])


@dataclass(frozen=True, slots=True)
class Record:
    """One destructible entity as the host matrix keeps it: every Create/Modify field.

    ``seq`` is the extended sequence number; ``time`` is the DIS timestamp of the PDU that made
    the change (local bookkeeping for Request Object time bounds; not part of the shared state).
    """

    owner: HostKey
    seq: int
    object_id: int
    object_type: int = 0
    object_material: int = 0
    location: Vec3 = (0.0, 0.0, 0.0)
    orientation: Vec3 = (0.0, 0.0, 0.0)
    height: Pair = (0.0, 0.0)
    length: Pair = (0.0, 0.0)
    width: Pair = (0.0, 0.0)
    appearance: int = Appearance.INTACT
    time: int = 0

    @property
    def deleted(self) -> bool:
        return self.appearance == DELETED

    def canonical(self) -> tuple[Any, ...]:
        """The shared state of the record (what every host must agree on)."""
        return (
            self.owner,
            wire(self.seq),
            self.object_id,
            self.object_type,
            self.object_material,
            self.location,
            self.orientation,
            self.height,
            self.length,
            self.width,
            self.appearance,
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "sequence": {"site": self.owner[0], "host": self.owner[1], "number": wire(self.seq)},
            "object_id": self.object_id,
            "object_type": self.object_type,
            "object_material": self.object_material,
            "location": list(self.location),
            "orientation": list(self.orientation),
            "height": list(self.height),
            "length": list(self.length),
            "width": list(self.width),
            "appearance": self.appearance,
        }


def tombstone(owner: HostKey, seq: int, object_id: int, location: Vec3, time: int = 0) -> Record:
    """The record a Deletion leaves behind (only the Deletion's own fields, appearance 0)."""
    return Record(owner, seq, object_id, location=location, appearance=DELETED, time=time)


_F32X9 = struct.Struct(">9f")


def rounded(rec: Record) -> Record:
    """``rec`` with its 32-bit float fields rounded as the wire rounds them."""
    v = _F32X9.unpack(_F32X9.pack(*rec.orientation, *rec.height, *rec.length, *rec.width))
    return Record(
        rec.owner, rec.seq, rec.object_id, rec.object_type, rec.object_material,
        (float(rec.location[0]), float(rec.location[1]), float(rec.location[2])),
        (v[0], v[1], v[2]), (v[3], v[4]), (v[5], v[6]), (v[7], v[8]), rec.appearance, rec.time,
    )  # fmt: skip


#: told of each record change: (old, new); old None for a new object, new None when dropped
Watch = Callable[[Record | None, Record | None], object]


class Applied(Enum):
    NEW = "new"  # an object this host list had no record of
    NEWER = "newer"  # overwrote an older record of the object
    STALE = "stale"  # older than the stored record: ignored
    DUPLICATE = "duplicate"  # the same sequence number again: ignored
    REFUSED = "refused"  # a table limit: ignored and counted


@dataclass(frozen=True, slots=True)
class Bounds:
    """A Request Object's bounds; all ANDed. Sequence bounds are extended and inclusive."""

    min_seq: int
    max_seq: int
    min_time: int = 0
    max_time: int = 0xFFFFFFFF
    min_location: Vec3 = (-float("inf"), -float("inf"), -float("inf"))
    max_location: Vec3 = (float("inf"), float("inf"), float("inf"))

    @property
    def everywhere(self) -> bool:
        """True when only the sequence bounds limit the selection."""
        return (
            self.min_time == 0
            and self.max_time == 0xFFFFFFFF
            and all(v == -float("inf") or v <= -1e300 for v in self.min_location)
            and all(v == float("inf") or v >= 1e300 for v in self.max_location)
        )

    def admits(self, rec: Record) -> bool:
        if not (self.min_time <= rec.time <= self.max_time):
            return False
        lo, hi, p = self.min_location, self.max_location, rec.location
        return lo[0] <= p[0] <= hi[0] and lo[1] <= p[1] <= hi[1] and lo[2] <= p[2] <= hi[2]


class HostList:
    """One owning host's records, ordered by (extended) sequence number."""

    __slots__ = ("key", "by_object", "_seqs", "_by_seq", "head", "watch")

    def __init__(self, key: HostKey, watch: Watch | None = None) -> None:
        self.key = key
        self.watch = watch  # told of every record that replaces another (the ground follows)
        self.by_object: dict[int, Record] = {}
        self._seqs: list[int] = []  # ascending sequence numbers of current records
        self._by_seq: dict[int, int] = {}  # sequence number -> object ID
        self.head = 0  # newest sequence number regarding this host (0: none yet)

    def __len__(self) -> int:
        return len(self.by_object)

    def apply(self, rec: Record, max_records: int) -> Applied:
        old = self.by_object.get(rec.object_id)
        if old is not None:
            if rec.seq == old.seq:
                return Applied.DUPLICATE
            if rec.seq < old.seq:
                return Applied.STALE
            self._drop_seq(old.seq)
        elif len(self.by_object) >= max_records:
            return Applied.REFUSED
        if rec.seq in self._by_seq:  # one sequence number names one change: keep the first
            return Applied.DUPLICATE if old is None else self._restore(old)
        self.by_object[rec.object_id] = rec
        self._by_seq[rec.seq] = rec.object_id
        if not self._seqs or rec.seq > self._seqs[-1]:
            self._seqs.append(rec.seq)
        else:
            insort(self._seqs, rec.seq)
        self.head = max(self.head, rec.seq)
        if self.watch is not None:
            self.watch(old, rec)
        return Applied.NEW if old is None else Applied.NEWER

    def _restore(self, old: Record) -> Applied:
        self._by_seq[old.seq] = old.object_id
        insort(self._seqs, old.seq)
        return Applied.STALE

    def _drop_seq(self, seq: int) -> None:
        del self._by_seq[seq]
        i = bisect_left(self._seqs, seq)
        del self._seqs[i]

    def newest_first(self) -> list[Record]:
        return [self.by_object[self._by_seq[s]] for s in reversed(self._seqs)]

    def oldest(self) -> Record | None:
        return self.by_object[self._by_seq[self._seqs[0]]] if self._seqs else None

    def in_range(self, lo: int, hi: int) -> list[Record]:
        """Current records with ``lo <= seq <= hi``, ascending."""
        i = bisect_left(self._seqs, lo)
        out: list[Record] = []
        while i < len(self._seqs) and self._seqs[i] <= hi:
            out.append(self.by_object[self._by_seq[self._seqs[i]]])
            i += 1
        return out

    def before(self, seq: int) -> Record | None:
        """The newest current record older than ``seq``."""
        i = bisect_left(self._seqs, seq)
        return self.by_object[self._by_seq[self._seqs[i - 1]]] if i > 0 else None

    def after(self, seq: int) -> Record | None:
        """The oldest current record newer than ``seq``."""
        i = bisect_left(self._seqs, seq + 1)
        return self.by_object[self._by_seq[self._seqs[i]]] if i < len(self._seqs) else None

    def record_at(self, seq: int) -> Record | None:
        oid = self._by_seq.get(seq)
        return None if oid is None else self.by_object[oid]


class HostMatrix:
    """Every owning host's destructible entities. Bounded: ``max_hosts`` lists of at most
    ``max_records`` records (a flood of invented hosts cannot exhaust memory)."""

    def __init__(
        self, hosts: Iterable[HostKey] = (), *, max_hosts: int = 4096, max_records: int = 65535
    ) -> None:
        self.max_hosts = max_hosts
        self.max_records = max_records
        self.hosts: dict[HostKey, HostList] = {}
        self.watch: Watch | None = None
        for key in hosts:
            self.add_host(key)

    def add_host(self, key: HostKey) -> HostList | None:
        """The host's list, made empty if it is new; ``None`` when the host table is full."""
        hl = self.hosts.get(key)
        if hl is None:
            if len(self.hosts) >= self.max_hosts:
                return None
            hl = self.hosts[key] = HostList(key, self.watch)
        return hl

    def set_watch(self, watch: Watch | None) -> None:
        """Call ``watch(old, new)`` on every change of a record from now on (``old`` None for a
        new object, ``new`` None when a host's records are dropped)."""
        self.watch = watch
        for hl in self.hosts.values():
            hl.watch = watch

    def drop_host(self, key: HostKey) -> None:
        """Forget every record of ``key`` (a host that restarted), telling the watcher."""
        hl = self.hosts.pop(key, None)
        if hl is not None and self.watch is not None:
            for r in hl.by_object.values():
                self.watch(r, None)

    def apply(self, rec: Record) -> Applied:
        """Add a Create/Modify (or a tombstone) to the matrix (thesis updateCM / updateDel)."""
        hl = self.add_host(rec.owner)
        if hl is None:
            return Applied.REFUSED
        return hl.apply(rec, self.max_records)

    def get(self, key: HostKey, object_id: int) -> Record | None:
        hl = self.hosts.get(key)
        return None if hl is None else hl.by_object.get(object_id)

    def select(self, key: HostKey, bounds: Bounds) -> list[Record]:
        """Records regarding ``key`` inside every bound (thesis sendReplyObj), oldest first."""
        hl = self.hosts.get(key)
        if hl is None:
            return []
        return [r for r in hl.in_range(bounds.min_seq, bounds.max_seq) if bounds.admits(r)]

    def heads(self) -> list[tuple[HostKey, int]]:
        """Each host's newest sequence number, hosts in ID order (thesis sendReqID/sendReplyID)."""
        return [(k, self.hosts[k].head) for k in sorted(self.hosts)]

    def records(self) -> Iterator[Record]:
        for k in sorted(self.hosts):
            yield from self.hosts[k].newest_first()

    def visible(self) -> Iterator[Record]:
        """Records a draw process shows (thesis get_DestEnt): deleted ones are left out."""
        for hl in self.hosts.values():
            for r in hl.by_object.values():
                if not r.deleted:
                    yield r

    def __len__(self) -> int:
        return sum(len(h) for h in self.hosts.values())

    def to_json(self) -> dict[str, Any]:
        """The matrix as the thesis's printMatrix lists it: hosts in ID order, records newest first."""
        return {
            "hosts": [
                {
                    "site": k[0],
                    "host": k[1],
                    "head": wire(self.hosts[k].head),
                    "records": [r.to_json() for r in self.hosts[k].newest_first()],
                }
                for k in sorted(self.hosts)
                if self.hosts[k].by_object  # empty place holders are not shared state
            ],
            "digest": self.digest(),
        }

    def digest(self) -> str:
        """SHA-256 over a canonical form of the shared state (hosts with records, heads, records)."""
        h = hashlib.sha256()
        for k in sorted(self.hosts):
            hl = self.hosts[k]
            if not hl.by_object:
                continue  # an empty place holder is not state (the thesis's padding -1 node)
            h.update(json.dumps([k, wire(hl.head)]).encode())
            for r in hl.newest_first():
                h.update(json.dumps(r.canonical()).encode())
        return h.hexdigest()
