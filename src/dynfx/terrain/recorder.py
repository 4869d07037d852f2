"""The recorder: the terrain manager's state in an embedded SQLite database (WAL).

Thesis V.C: "a recording process ... to provide update information to late joining hosts or in the
case of a system failure ... so that it may be restarted at that state". Every change is written
(and committed) before the PDU that announces it is handed to the network, so a change that was
ever sent survives a crash; a restarted terrain manager loads the same matrix, heads and object-ID
counters and continues the sequence numbers without reusing one. WAL with ``synchronous=NORMAL``
survives a killed process (the data is in the operating system's cache when the commit returns);
``durable=True`` (``synchronous=FULL``) survives power loss too, at a cost in throughput.

One process writes a database at a time (an advisory ``flock`` on the file); a second terrain
manager on the same file gets :class:`dynfx.errors.UserError`. Readers (``dynfx terrain dump``) may
read while it runs.
"""

from __future__ import annotations

import fcntl
import os
import sqlite3
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from dynfx.errors import UserError
from dynfx.sansio import Addr
from dynfx.terrain.matrix import HostKey, HostMatrix, Record

SCHEMA_VERSION = 1
SCHEMA = """
CREATE TABLE IF NOT EXISTS meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS hosts(
  site INTEGER NOT NULL, host INTEGER NOT NULL,
  head INTEGER NOT NULL,            -- extended sequence number of the newest change
  next_object_id INTEGER NOT NULL,  -- next fresh object ID (65536: all used once)
  PRIMARY KEY(site, host));
CREATE TABLE IF NOT EXISTS records(
  site INTEGER NOT NULL, host INTEGER NOT NULL, object_id INTEGER NOT NULL,
  seq INTEGER NOT NULL, object_type INTEGER NOT NULL, object_material INTEGER NOT NULL,
  x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL,
  psi REAL NOT NULL, theta REAL NOT NULL, phi REAL NOT NULL,
  zmin REAL NOT NULL, zmax REAL NOT NULL, xmin REAL NOT NULL, xmax REAL NOT NULL,
  ymin REAL NOT NULL, ymax REAL NOT NULL,
  appearance INTEGER NOT NULL, time INTEGER NOT NULL,
  PRIMARY KEY(site, host, object_id)) WITHOUT ROWID;
CREATE TABLE IF NOT EXISTS pdu_log(
  id INTEGER PRIMARY KEY, t REAL NOT NULL, direction TEXT NOT NULL,
  peer TEXT NOT NULL, data BLOB NOT NULL);
"""


@dataclass(frozen=True, slots=True)
class LoggedPdu:
    id: int
    t: float  # wall-clock seconds (time.time())
    direction: str  # "in" or "out"
    peer: str  # "ADDR:PORT", or "*" for everyone
    data: bytes


def _row(r: Record) -> tuple[Any, ...]:
    return (
        r.owner[0], r.owner[1], r.object_id, r.seq, r.object_type, r.object_material,
        *r.location, *r.orientation, *r.height, *r.length, *r.width, r.appearance, r.time,
    )  # fmt: skip


def _record(row: sqlite3.Row | tuple[Any, ...]) -> Record:
    v = tuple(row)
    return Record(
        owner=(v[0], v[1]), object_id=v[2], seq=v[3], object_type=v[4], object_material=v[5],
        location=(v[6], v[7], v[8]), orientation=(v[9], v[10], v[11]), height=(v[12], v[13]),
        length=(v[14], v[15]), width=(v[16], v[17]), appearance=v[18], time=v[19],
    )  # fmt: skip


@dataclass
class Loaded:
    matrix: HostMatrix
    next_object_id: dict[HostKey, int]


class Recorder:
    """Append-style writer of changes and PDUs; :meth:`commit` makes them durable."""

    def __init__(self, path: Path, *, durable: bool = False, log_pdus: bool = True) -> None:
        self.path = Path(path)
        self.log_pdus = log_pdus
        self._lock: IO[bytes] | None = None
        self._dirty = False
        self._records: list[tuple[Any, ...]] = []
        self._hosts: dict[HostKey, tuple[int, int, int, int]] = {}
        self._log: list[tuple[float, str, str, bytes]] = []
        self.commits = 0  # transactions written by :meth:`commit`
        try:
            self._lock = open(self.path, "ab")  # noqa: SIM115 - held for the recorder's life
            fcntl.flock(self._lock.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            self._close_lock()
            raise UserError(
                f"--db {self.path}: locked by another terrain manager (one writer at a time)"
            ) from None
        except OSError as exc:
            self._close_lock()
            raise UserError(f"--db {self.path}: cannot open ({exc.strerror})") from None
        try:
            self.db = sqlite3.connect(self.path, isolation_level=None, timeout=2.0)
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute(f"PRAGMA synchronous={'FULL' if durable else 'NORMAL'}")
            check = self.db.execute("PRAGMA quick_check").fetchone()
            if check is None or check[0] != "ok":
                raise sqlite3.DatabaseError(f"integrity check says {check[0] if check else '?'}")
            self.db.executescript(SCHEMA)
            ver = self.db.execute("SELECT value FROM meta WHERE key='schema'").fetchone()
            if ver is None:
                self.db.execute("INSERT INTO meta VALUES('schema', ?)", (str(SCHEMA_VERSION),))
            elif ver[0] != str(SCHEMA_VERSION):
                raise sqlite3.DatabaseError(f"schema version {ver[0]}, expected {SCHEMA_VERSION}")
        except sqlite3.OperationalError as exc:
            self._close_lock()
            if "locked" in str(exc) or "busy" in str(exc):
                raise UserError(f"--db {self.path}: database is locked ({exc})") from None
            raise UserError(f"--db {self.path}: cannot use the database ({exc})") from None
        except sqlite3.DatabaseError as exc:
            self._close_lock()
            raise UserError(
                f"--db {self.path}: not a dynfx recorder database or corrupt ({exc}); "
                "the file was left untouched"
            ) from None

    def _close_lock(self) -> None:
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    # -- reading ---------------------------------------------------------------------------------
    def load(self, matrix: HostMatrix) -> dict[HostKey, int]:
        """Fill ``matrix`` with the recorded state; returns each host's next fresh object ID."""
        return _load_into(self.db, matrix)

    # -- writing (inside one transaction until commit) -------------------------------------------
    def record_change(self, rec: Record, next_object_id: int) -> None:
        """Queue a change for the next :meth:`commit` (one transaction per batch)."""
        self._records.append(_row(rec))
        self._hosts[rec.owner] = (rec.owner[0], rec.owner[1], rec.seq, next_object_id)
        self._dirty = True

    def log(self, t: float, direction: str, peer: str, data: bytes) -> None:
        if self.log_pdus:
            self._log.append((t, direction, peer, data))
            self._dirty = True

    @property
    def pending(self) -> bool:
        return self._dirty

    def commit(self) -> None:
        """Write everything queued in one transaction; returns once it is in the database."""
        if not self._dirty:
            return
        db = self.db
        db.execute("BEGIN")
        try:
            db.executemany(
                "INSERT OR REPLACE INTO records VALUES(?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?,?)",
                self._records,
            )
            db.executemany(
                "INSERT INTO hosts VALUES(?,?,?,?) ON CONFLICT(site,host) DO UPDATE SET "
                "head=max(head, excluded.head), next_object_id=excluded.next_object_id",
                list(self._hosts.values()),
            )
            db.executemany(
                "INSERT INTO pdu_log(t, direction, peer, data) VALUES(?,?,?,?)", self._log
            )
            db.execute("COMMIT")
        except BaseException:
            db.execute("ROLLBACK")
            raise
        self._records.clear()
        self._hosts.clear()
        self._log.clear()
        self._dirty = False
        self.commits += 1

    def close(self) -> None:
        try:
            self.commit()
            self.db.close()
        finally:
            self._close_lock()


def _load_into(db: sqlite3.Connection, matrix: HostMatrix) -> dict[HostKey, int]:
    nxt: dict[HostKey, int] = {}
    for site, host, _head, next_oid in db.execute(
        "SELECT site, host, head, next_object_id FROM hosts"
    ):
        matrix.add_host((site, host))
        nxt[(site, host)] = next_oid
    for row in db.execute("SELECT * FROM records ORDER BY site, host, seq"):
        matrix.apply(_record(row))
    return nxt


def open_readonly(path: Path) -> sqlite3.Connection:
    """A read-only connection for ``dynfx terrain dump``; UserError for anything unusable."""
    if not Path(path).is_file():
        raise UserError(f"--db {path}: no such file")
    try:
        db = sqlite3.connect(f"file:{os.fspath(path)}?mode=ro", uri=True, timeout=2.0)
        db.execute("SELECT count(*) FROM records").fetchone()
        db.execute("SELECT count(*) FROM hosts").fetchone()
    except sqlite3.DatabaseError as exc:
        raise UserError(f"--db {path}: not a dynfx recorder database or corrupt ({exc})") from None
    return db


def read_matrix(path: Path) -> HostMatrix:
    db = open_readonly(path)
    try:
        m = HostMatrix(max_hosts=1 << 30)
        _load_into(db, m)
        return m
    except sqlite3.DatabaseError as exc:
        raise UserError(f"--db {path}: cannot read the recorded matrix ({exc})") from None
    finally:
        db.close()


def read_log(path: Path) -> Iterator[LoggedPdu]:
    db = open_readonly(path)
    try:
        for row in db.execute("SELECT id, t, direction, peer, data FROM pdu_log ORDER BY id"):
            yield LoggedPdu(row[0], row[1], row[2], row[3], bytes(row[4]))
    except sqlite3.DatabaseError as exc:
        raise UserError(f"--db {path}: cannot read the PDU log ({exc})") from None
    finally:
        db.close()


def _addr(text: str, port: int) -> Addr:
    host, _, p = text.rpartition(":")
    try:
        return (host, int(p)) if host else ("255.255.255.255", port)
    except ValueError:
        return ("255.255.255.255", port)


def export_pcap(path: Path, out: IO[bytes], *, own: str = "127.0.0.1:3000") -> int:
    """Write the PDU log as a classic pcap (Ethernet/IPv4/UDP, port 3000); returns the count."""
    from dynfx.dis.pcap import write_pcap

    me = _addr(own, 3000)

    def frames() -> Iterator[tuple[float, bytes, Addr, Addr]]:
        for p in read_log(path):
            peer = _addr(p.peer, 3000) if p.peer != "*" else ("255.255.255.255", 3000)
            src, dst = (peer, me) if p.direction == "in" else (me, peer)
            yield p.t, p.data, src, dst

    return write_pcap(out, frames())
