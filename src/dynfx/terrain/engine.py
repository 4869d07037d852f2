"""What the terrain-manager and player engines share: decoding with filters, counters, output.

Engines are sans-IO (h11 / aioquic habits): ``receive_datagram(data, addr, now)``,
``datagrams_to_send(now)``, ``next_timer()``, ``handle_timer(now)``, ``next_event()``. They never
touch a socket or a clock; adapters in :mod:`dynfx.net` move the bytes and pass the time. ``now`` is
the adapter's clock (monotonic, or a fake one); the wall clock, which DIS timestamps and the
recorder's PDU log need, is the ``wall`` callable every engine is given when it is made.
"""

from __future__ import annotations

from collections import Counter, deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from dynfx.dis import DecodeError, Header, decode_datagram, encode_pdu
from dynfx.dis.batch_state import PduIndex
from dynfx.dis.timestamp import from_clock
from dynfx.sansio import Addr, Outgoing
from dynfx.terrain.events import Event
from dynfx.terrain.frame import Frame
from dynfx.terrain.heightfield import HeightField
from dynfx.terrain.matrix import HostMatrix

BANDWIDTH_WINDOW_S = 5.0
#: rounds of fewer datagrams are taken one datagram at a time (the arrays' fixed cost is more)
BATCH_MIN = 8
MAX_EVENTS = 10_000


@dataclass
class Stats:
    """Counters for the status panel and the tests; every drop is counted by its reason."""

    pdus_in: Counter[str] = field(default_factory=Counter)
    pdus_out: Counter[str] = field(default_factory=Counter)
    drops: Counter[str] = field(default_factory=Counter)
    #: Detonation PDUs of this exercise by the firing simulator (site, application)
    detonations_by_simulator: Counter[tuple[int, int]] = field(default_factory=Counter)
    datagrams_in: int = 0
    datagrams_out: int = 0
    bytes_in: int = 0
    bytes_out: int = 0
    _window: deque[tuple[float, int]] = field(default_factory=deque)

    def traffic(self, now: float, n: int) -> None:
        self._window.append((now, n))
        while self._window and now - self._window[0][0] > BANDWIDTH_WINDOW_S:
            self._window.popleft()

    def bandwidth_bps(self, now: float) -> float:
        """Bits per second of UDP payload in and out over the last few seconds."""
        while self._window and now - self._window[0][0] > BANDWIDTH_WINDOW_S:
            self._window.popleft()
        return 8.0 * sum(n for _, n in self._window) / BANDWIDTH_WINDOW_S

    def simulators(self) -> dict[str, int]:
        """Detonations by firing simulator, keyed ``"site:application"``, in key order."""
        return {f"{s}:{a}": n for (s, a), n in sorted(self.detonations_by_simulator.items())}

    def to_json(self) -> dict[str, Any]:
        return {
            "pdus_in": dict(self.pdus_in),
            "pdus_out": dict(self.pdus_out),
            "drops": dict(self.drops),
            "detonations_by_simulator": self.simulators(),
            "datagrams_in": self.datagrams_in,
            "datagrams_out": self.datagrams_out,
            "bytes_in": self.bytes_in,
            "bytes_out": self.bytes_out,
        }


class EngineBase:
    """Counters, events, bundled output and the exercise filter."""

    def __init__(
        self,
        site: int,
        host: int,
        *,
        wall: Callable[[], float],
        exercise_id: int = 1,
        protocol_version: int = 6,
        max_datagram: int = 1472,
        frame: Frame | None = None,
        ground: HeightField | None = None,
    ) -> None:
        self.site = site
        self.host = host
        self.exercise_id = exercise_id
        self.protocol_version = protocol_version
        self.max_datagram = max_datagram
        self.frame = frame or Frame()
        self.ground = ground  # the height field craters deform (None: no ground kept)
        self.wall = wall  # seconds since the epoch (time.time, or a fake clock in tests)
        self.stats = Stats()
        self.events: deque[Event] = deque(maxlen=MAX_EVENTS)
        self._out: deque[Outgoing] = deque()
        self._bundle: list[bytes] = []
        self._bundle_len = 0
        self._header: Header | None = None

    @property
    def address(self) -> tuple[int, int]:
        return (self.site, self.host)

    def follow_ground(self, matrix: HostMatrix) -> None:
        """Make the ground hold the craters of ``matrix``, and follow its every change."""
        if self.ground is not None:
            self.ground.rebuild(matrix.records())
            matrix.set_watch(self.ground.follow)

    def ground_digest(self) -> str | None:
        return None if self.ground is None else self.ground.digest()

    # -- output ----------------------------------------------------------------------------------
    def header(self) -> Header:
        """The header of PDUs sent now; one per batch (each receive or send round) is enough,
        as a timestamp's 1.7 us resolution is far finer than a batch."""
        h = self._header
        if h is None:
            h = self._header = Header(
                protocol_version=self.protocol_version,
                exercise_id=self.exercise_id,
                timestamp=from_clock(self.wall()),
            )
        return h

    def encode(self, pdu: Any) -> bytes:
        return encode_pdu(pdu, self.header())

    def send(
        self, data: bytes, name: str, dest: Addr | None = None, *, bundle: bool = False
    ) -> None:
        """Queue one PDU; ``bundle`` lets several PDUs to everyone share a datagram."""
        self.stats.pdus_out[name] += 1
        if not bundle or dest is not None:
            self._flush_bundle()
            self._out.append((data, dest))
            return
        if self._bundle_len + len(data) > self.max_datagram:
            self._flush_bundle()
        self._bundle.append(data)
        self._bundle_len += len(data)

    def send_bundled(self, pdus: bytes, size: int, name: str) -> None:
        """Queue back-to-back PDUs of ``size`` bytes each to everyone, sharing datagrams exactly
        as :meth:`send` with ``bundle`` would share them one by one."""
        n = len(pdus) // size
        self.stats.pdus_out[name] += n
        i = 0
        while i < n:
            room = (self.max_datagram - self._bundle_len) // size
            if room <= 0:
                self._flush_bundle()
                room = max(1, self.max_datagram // size)
            k = min(room, n - i)
            self._bundle.append(pdus[i * size : (i + k) * size])
            self._bundle_len += k * size
            i += k

    def _flush_bundle(self) -> None:
        if self._bundle:
            self._out.append((b"".join(self._bundle), None))
            self._bundle.clear()
            self._bundle_len = 0

    def _drain(self, now: float) -> list[Outgoing]:
        self._header = None
        self._flush_bundle()
        out = list(self._out)
        self._out.clear()
        for data, _ in out:
            self.stats.datagrams_out += 1
            self.stats.bytes_out += len(data)
            self.stats.traffic(now, len(data))
        return out

    def emit(self, event: Event) -> None:
        self.events.append(event)

    def next_event(self) -> Event | None:
        return self.events.popleft() if self.events else None

    # -- input -----------------------------------------------------------------------------------
    @staticmethod
    def in_runs(
        batch: Sequence[tuple[bytes, Addr]],
        fast: Sequence[bool],
        run: Callable[[list[bytes], PduIndex | None], None],
        one: Callable[[bytes, Addr], None],
        index: PduIndex,
    ) -> None:
        """Hand each run of consecutive datagrams that ``fast`` passes to ``run`` (in batch,
        with ``index`` when the run is the whole round) and every other datagram to ``one``, in
        arrival order."""
        if all(fast):
            run([data for data, _ in batch], index)
            return
        i, n = 0, len(batch)
        while i < n:
            j = i
            while j < n and fast[j]:
                j += 1
            if j > i:
                run([data for data, _ in batch[i:j]], None)
                i = j
            else:
                one(*batch[i])
                i += 1

    def count_in(self, datagrams: Sequence[bytes], now: float) -> None:
        """Count datagrams decoded in batch as :meth:`decode` counts each."""
        self._header = None
        st = self.stats
        for data in datagrams:
            st.datagrams_in += 1
            st.bytes_in += len(data)
            st.traffic(now, len(data))

    def decode(self, data: bytes, now: float) -> list[tuple[Header, Any]]:
        """The PDUs of a datagram that belong to this exercise (the rest counted and dropped)."""
        self._header = None
        self.stats.datagrams_in += 1
        self.stats.bytes_in += len(data)
        self.stats.traffic(now, len(data))
        out: list[tuple[Header, Any]] = []
        for it in decode_datagram(data):
            if isinstance(it, DecodeError):
                self.stats.drops["decode_error"] += 1
                continue
            if it.header.exercise_id != self.exercise_id:
                self.stats.drops["other_exercise"] += 1
                continue
            self.stats.pdus_in[it.name] += 1
            out.append((it.header, it.pdu))
        return out
