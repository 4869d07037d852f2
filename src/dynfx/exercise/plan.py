"""The exercise plan: every setting of one `dynfx exercise` run, and what follows from them.

The orchestrator writes the plan as ``plan.json`` in the output folder; every host process reads the
same file, so all hosts agree on addresses, targets, the seed and the timetable without any
handshake beyond DIS itself.
"""

from __future__ import annotations

import ipaddress
import json
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from dynfx.errors import UserError
from dynfx.exercise.targets import Target
from dynfx.net.udp import GROUP, TransportConfig
from dynfx.sansio import Addr
from dynfx.terrain.frame import ORIGIN
from dynfx.terrain.world import World

#: The site ID every dynfx host of an exercise uses; host IDs are 1 (terrain manager), 2.. players.
SITE = 1
TERRAIN_MANAGER_HOST = 1
#: the receivers' reordering holds a datagram back 25-75 ms (half to one and a half of this)
REORDER_DELAY_S = 0.05


@dataclass(frozen=True)
class ExercisePlan:
    """One exercise. Times are seconds since the exercise start (wall clock: the network is real)."""

    players: int = 3
    duration_s: float = 30.0
    seed: int = 1
    exercise_id: int = 1
    protocol_version: int = 6
    transport: str = "unicast"  # unicast | broadcast | multicast
    address_base: str = "127.0.0.10"  # terrain manager; players, the view and the tap follow
    port: int = 3000
    broadcast_address: str = "127.255.255.255"
    multicast_group: str = GROUP
    late_join_s: float | None = None  # when the last player joins (default 40 % of the duration)
    fire_interval_s: float = 3.0
    loss: float = 0.0
    duplication: float = 0.0
    reorder: float = 0.0
    cloud_file: str | None = None
    wind_file: str | None = None
    targets: tuple[Target, ...] = field(default_factory=tuple)
    out_dir: str = "out/exercise"
    origin: tuple[float, float, float] = ORIGIN  # the local frame's origin: lat, lon, alt
    terrain: str = "flat"  # what the ground was made from (a DEM's path, "default", "flat")
    ground_file: str | None = None  # the ground every host loads (World.save); None: flat
    # faults beyond the receivers' loss, duplication and reordering (docs/exercise.md, "Faults")
    partition: tuple[str, float, float] | None = None  # host name, start s, seconds cut off
    kill_manager_at: float | None = (
        None  # SIGKILL the terrain manager, restart it from its recorder
    )
    restart_player_at: float | None = None  # SIGKILL player-1, start it afresh (empty terrain)
    # across machines (docs/exercise.md, "Across machines"): a host name's own IPv4 address
    # (terrain-manager, player-N, view), in place of its address_base offset
    addresses: dict[str, str] = field(default_factory=dict)
    settle_s: float = 8.0  # after the firing, for reconciliation (a --role host's deadline)
    epoch: float | None = None  # the exercise's start, Unix time; None: when the exercise starts

    def world(self) -> World:
        """The exercise's world: the saved ground, or level ground at the origin."""
        if self.ground_file is not None:
            return World.load(Path(self.ground_file))
        return World.flat(self.origin)

    def __post_init__(self) -> None:
        if not 1 <= self.players <= 32:
            raise UserError(f"--players must be 1..32, got {self.players}")
        if not self.duration_s > 0:
            raise UserError(f"--duration must be positive, got {self.duration_s}")
        if not self.fire_interval_s > 0:
            raise UserError(f"--fire-interval must be > 0 seconds, got {self.fire_interval_s}")
        if self.late_join_s is not None and not self.late_join_s >= 0:
            raise UserError(f"--late-join must be >= 0 seconds, got {self.late_join_s}")
        for name in ("loss", "duplication", "reorder"):
            v = getattr(self, name)
            if not 0.0 <= v < 1.0:
                raise UserError(f"--{name} must be a fraction in [0, 1), got {v}")
        if self.partition is not None:
            name, start, seconds = self.partition
            if name not in self.host_names():
                raise UserError(
                    f"--partition: no host {name!r} (the hosts are {', '.join(self.host_names())})"
                )
            if not (start >= 0 and seconds > 0):
                raise UserError(
                    f"--partition {name}:{start:g}:{seconds:g}: START must be >= 0 and SECONDS > 0"
                )
        for flag, at in (
            ("--kill-manager-at", self.kill_manager_at),
            ("--restart-player-at", self.restart_player_at),
        ):
            if at is not None and not at > 0:
                raise UserError(f"{flag} must be > 0 seconds, got {at:g}")
        if self.transport not in ("unicast", "broadcast", "multicast"):
            raise UserError(
                f"--transport must be unicast, broadcast or multicast, not {self.transport}"
            )
        try:
            base = ipaddress.IPv4Address(self.address_base)
        except ValueError:
            raise UserError(
                f"--address-base must be an IPv4 address, got {self.address_base!r}"
            ) from None
        for name, address in self.addresses.items():
            if name not in self.host_names():
                raise UserError(
                    f"--address {name}={address}: no host {name!r} "
                    f"(the hosts are {', '.join(self.host_names())})"
                )
            try:
                ipaddress.IPv4Address(address)
            except ValueError:
                raise UserError(
                    f"--address {name}={address}: expected an IPv4 address such as 10.0.0.2"
                ) from None
        if self.transport == "unicast" and not base.is_loopback:
            raise UserError(
                f"--address-base {base} is not a 127.0.0.0/8 address: unicast exercises on one machine "
                "use loopback addresses (use --transport broadcast/multicast on a LAN)"
            )
        if int(base) % 256 + self.players + 3 > 255:
            raise UserError(f"--address-base {base} leaves no room for {self.players} players")

    # ----- derived -------------------------------------------------------------------------
    @property
    def late_join_at(self) -> float:
        return 0.4 * self.duration_s if self.late_join_s is None else self.late_join_s

    def _address(self, name: str, offset: int) -> str:
        """Host ``name``'s address: its own in ``addresses``, else ``address_base`` + ``offset``."""
        if name in self.addresses:
            return self.addresses[name]
        return str(ipaddress.IPv4Address(self.address_base) + offset)

    @property
    def terrain_manager(self) -> Addr:
        return (self._address("terrain-manager", 0), self.port)

    def player(self, index: int) -> Addr:
        """Address of player ``index`` (0-based); the last player is the late joiner."""
        return (self._address(f"player-{index + 1}", 1 + index), self.port)

    @property
    def view(self) -> Addr:
        """The battlefield view: a passive host that draws everything it hears."""
        return (self._address("view", 1 + self.players), self.port)

    @property
    def tap(self) -> Addr:
        """The capture tap: hears every datagram (it is in every peer list) and writes the pcap.
        On a LAN (broadcast, multicast) the view's own socket is the tap: see :meth:`lan`."""
        return (self._address("tap", 2 + self.players), self.port)

    @property
    def lan(self) -> bool:
        """Whether the hosts broadcast or multicast (a LAN) rather than send to peer lists."""
        return self.transport != "unicast"

    def address_of(self, name: str) -> Addr:
        """The address of host ``name`` (as :meth:`host_names` calls it)."""
        if name == "terrain-manager":
            return self.terrain_manager
        if name == "view":
            return self.view
        return self.player(int(name.removeprefix("player-")) - 1)

    def transport_config(self, name: str) -> TransportConfig:
        """The UDP transport of host ``name``: its peer list and the tap (unicast), or the
        broadcast address or multicast group, bound to its own address (echoes suppressed)."""
        own = self.address_of(name)
        if not self.lan:
            peers = tuple(p for p in self.peers() if p != own)
            return TransportConfig("unicast", own, peers, tap=self.tap)
        return TransportConfig(
            self.transport, own, broadcast=self.broadcast_address, group=self.multicast_group
        )

    def host_id(self, role: str, index: int = 0) -> int:
        if role == "terrain-manager":
            return TERRAIN_MANAGER_HOST
        if role == "player":
            return 2 + index
        if role == "view":
            return 2 + self.players
        raise ValueError(role)

    def peers(self) -> list[Addr]:
        """Every host's address (each host sends to all but itself; unicast transport)."""
        return (
            [self.terrain_manager]
            + [self.player(i) for i in range(self.players)]
            + [self.view, self.tap]
        )

    @property
    def late_player(self) -> int:
        return self.players - 1

    @property
    def restarted_player(self) -> int:
        """The player ``restart_player_at`` restarts: the first (the late joiner only when alone)."""
        return 0

    def host_names(self) -> list[str]:
        """Every host's name, as the report and ``--partition`` call them."""
        return ["terrain-manager"] + [f"player-{i + 1}" for i in range(self.players)] + ["view"]

    def cut_off(self, name: str, t: float) -> bool:
        """Whether host ``name`` is partitioned away at ``t`` seconds since the start."""
        if self.partition is None or self.partition[0] != name:
            return False
        _, start, seconds = self.partition
        return start <= t < start + seconds

    # ----- files ---------------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        d = asdict(self)
        d["targets"] = [t.to_json() for t in self.targets]
        return d

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> ExercisePlan:
        d = dict(d)
        d["targets"] = tuple(Target.from_json(t) for t in d.get("targets", []))
        d["addresses"] = {str(k): str(v) for k, v in d.get("addresses", {}).items()}
        if "origin" in d:
            d["origin"] = tuple(float(v) for v in d["origin"])
        if d.get("partition") is not None:
            name, start, seconds = d["partition"]
            d["partition"] = (str(name), float(start), float(seconds))
        return cls(**d)

    def save(self, path: Path) -> Path:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(self.to_json(), indent=2))
        tmp.replace(path)
        return path

    @classmethod
    def load(cls, path: Path) -> ExercisePlan:
        try:
            return cls.from_json(json.loads(path.read_text()))
        except (OSError, ValueError, KeyError, TypeError, UserError) as exc:
            raise UserError(f"{path}: not a dynfx exercise plan ({exc})") from None
