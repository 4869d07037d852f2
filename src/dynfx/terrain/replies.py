"""The terrain manager's replies: queued per requester, paced by token buckets, bounded.

A Request ID or Request Object becomes a *job*: the Reply ID or Reply Object pages that answer it.
Jobs go out in order, each page when both the requester's bucket (``rate`` bytes/s, ``burst``) and
the bucket of all requesters together (``total_rate``, four bursts) allow it; otherwise
:attr:`ReplyQueue.blocked_until` says when to try again (the engine's ``next_timer()``), so
replies are paced rather than dropped. Requesters (``max_requesters``, idle ones evicted first) and
jobs (``max_jobs_per_requester``, ``max_jobs`` in all) are bounded.
"""

from __future__ import annotations

from collections import OrderedDict, deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from dynfx.sansio import Addr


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


class ReplyQueue:
    def __init__(
        self,
        *,
        rate: float,
        burst: float,
        total_rate: float,
        max_requesters: int,
        max_jobs_per_requester: int,
        max_jobs: int,
    ) -> None:
        self.rate = rate
        self.burst = burst
        self.max_requesters = max_requesters
        self.max_jobs_per_requester = max_jobs_per_requester
        self.max_jobs = max_jobs
        self._jobs: deque[_Job] = deque()
        self._requesters: OrderedDict[Addr, tuple[_Bucket, int]] = OrderedDict()
        self._total = _Bucket(total_rate, burst * 4, 0.0)
        self.blocked_until: float | None = None  # when the next page may go, if one waits

    def admit(self, addr: Addr, now: float) -> str | None:
        """Take a new job from ``addr``; the reason it is dropped instead, or None."""
        entry = self._requesters.get(addr)
        if entry is None:
            if len(self._requesters) >= self.max_requesters:
                idle = next((a for a, (_, n) in self._requesters.items() if n == 0), None)
                if idle is None:
                    return "requester_table_full"
                del self._requesters[idle]
            entry = (_Bucket(self.rate, self.burst, now), 0)
        self._requesters[addr] = entry
        self._requesters.move_to_end(addr)
        if entry[1] >= self.max_jobs_per_requester or len(self._jobs) >= self.max_jobs:
            return "request_queue_full"
        self._requesters[addr] = (entry[0], entry[1] + 1)
        return None

    def add(self, addr: Addr, pages: Iterable[Any], name: str) -> None:
        """Queue the pages of a job that :meth:`admit` took."""
        self._jobs.append(_Job(addr, deque(pages), name))

    def release(
        self,
        now: float,
        encode: Callable[[Any], bytes],
        send: Callable[[bytes, str, Addr], None],
    ) -> None:
        """Send (``send(data, name, dest)``) every page the buckets allow now, in order."""
        self.blocked_until = None
        self._total.refill(now)
        while self._jobs:
            job = self._jobs[0]
            bucket, njobs = self._requesters.get(job.dest, (None, 0))
            if bucket is None:  # pragma: no cover - requesters with jobs are never evicted
                self._jobs.popleft()
                continue
            bucket.refill(now)
            if job.head is None:
                job.head = encode(job.pages[0])
            data = job.head
            wait = max(bucket.wait(len(data)), self._total.wait(len(data)))
            if wait > 1e-6:  # (float rounding must not turn a deadline into a busy loop)
                self.blocked_until = now + wait
                return
            bucket.tokens -= len(data)
            self._total.tokens -= len(data)
            job.pages.popleft()
            job.head = None
            send(data, job.name, job.dest)
            if not job.pages:
                self._jobs.popleft()
                self._requesters[job.dest] = (bucket, njobs - 1)

    @property
    def pending_pages(self) -> int:
        """Reply pages queued and not yet sent."""
        return sum(len(j.pages) for j in self._jobs)

    @property
    def jobs(self) -> int:
        """Jobs (answers to one request each) not yet wholly sent."""
        return len(self._jobs)

    @property
    def requesters(self) -> int:
        """Requesters tracked (each with its bucket)."""
        return len(self._requesters)
