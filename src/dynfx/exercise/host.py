"""One exercise host: a terrain player engine, the plan's targets and their explosions, one socket.

Players run it as their own process (the hidden subcommand ``dynfx exercise-host PLAN --index I``);
the battlefield view runs the same class in-process and draws what it holds. The explodable forms
of the targets come in from the caller (the cli loads the models), so this layer never imports the
viewer. Data flows one way:
socket -> fault injection (the exercise's loss, duplication and reordering, applied where a datagram
arrives, so source addresses stay true for the terrain manager's filter) -> the sans-IO
:class:`dynfx.terrain.player.Player` engine and :class:`TargetExplosions` -> state the view reads.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import Any

from dynfx.dis import Decoded, Detonation, decode_datagram
from dynfx.dis.enums import EntityKind
from dynfx.exercise.blasts import TargetExplosions
from dynfx.exercise.plan import SITE, TERRAIN_MANAGER_HOST, ExercisePlan
from dynfx.exercise.targets import Target
from dynfx.explosions.form import ExplodableForm
from dynfx.net.faulty import FaultyTransport
from dynfx.net.pump import Pump
from dynfx.net.udp import TransportConfig, UdpTransport
from dynfx.netsim.faults import FaultInjector, FaultSpec
from dynfx.sansio import Addr
from dynfx.terrain.events import Changed, Reconciled
from dynfx.terrain.player import Player, PlayerConfig

#: Request ID period of the exercise's players: short, so that a lossy exercise settles in seconds
RECONCILE_S = 2.0


def aim_at(plan: ExercisePlan, index: int) -> Any:
    """The gunner of player ``index``: its share of the targets (target j belongs to player
    j mod players), one missile each on its even shots; every other missile at open ground.

    Each target is hit once: a Detonation PDU is an event that no reconciliation repeats, so a
    second hit would explode the target again on a host that missed the first (a late joiner).
    """
    mine = [t for j, t in enumerate(plan.targets) if j % plan.players == index]

    def aim(rng: Any, launcher: tuple[float, float, float], shot: int) -> tuple[Any, Any]:
        if shot % 2 == 0 and shot // 2 < len(mine):
            t: Target = mine[shot // 2]
            x, y, z = t.position
            return (x, y, z + 1.0), t.entity  # the hull, about a metre above the ground
        return None, None  # the engine's own choice: somewhere on open ground

    return aim


class ExerciseHost:
    """A player (``role="player"``) or the passive battlefield view (``role="view"``)."""

    def __init__(
        self,
        plan: ExercisePlan,
        role: str,
        index: int,
        forms: Mapping[str, ExplodableForm],
        clock: Any = time.monotonic,
        epoch: float | None = None,
    ) -> None:
        self.plan = plan
        self.role = role
        self.index = index
        self.clock = clock
        self.epoch = time.time() if epoch is None else epoch  # the exercise's start, wall clock
        self.explosion_times: dict[str, float] = {}
        self.address: Addr = plan.player(index) if role == "player" else plan.view
        host = plan.host_id(role, index)
        config = PlayerConfig(
            site=SITE,
            host=host,
            terrain_manager=(SITE, TERRAIN_MANAGER_HOST),
            exercise_id=plan.exercise_id,
            protocol_version=plan.protocol_version,
            terrain_manager_addr=plan.terrain_manager,
            fire_interval=plan.fire_interval_s,
            auto_fire=role == "player",
            seed=plan.seed,
            reconcile_interval=RECONCILE_S,
            aim=aim_at(plan, index) if role == "player" else None,
        )
        self.world = plan.world()
        self.engine = Player(
            config, wall=time.time, frame=self.world.frame, ground=self.world.ground
        )
        self.blasts = TargetExplosions(
            plan.targets, forms, frame=self.engine.frame, ground=self.world.ground
        )
        self.faults = FaultInjector(
            FaultSpec(
                loss=plan.loss,
                duplicate=plan.duplication,
                reorder=plan.reorder,
                reorder_delay=0.05,
                seed=plan.seed * 1000 + host,
            )
        )
        inner = UdpTransport(
            TransportConfig(
                "unicast",
                self.address,
                tuple(p for p in plan.peers() if p != self.address),
                tap=plan.tap,
            )
        )
        self.transport = FaultyTransport(
            inner,
            self.faults,
            clock,
            on_send=lambda d: self._observe(d, self.address, self.clock()),
        )
        self.pump_ = Pump(self.engine, self.transport, clock=clock, on_datagram=self._observe)
        self.joined_at: float | None = None
        self.reconciled_at: list[float] = []
        self.catch_up: dict[str, float] = {}
        self.last_change = 0.0  # when the terrain last changed here (a Create/Modify or Deletion)

    # ----- the loop -------------------------------------------------------------------------
    def pump(self, timeout: float = 0.0) -> None:
        """Receive, run due timers and send; wait at most ``timeout`` seconds for traffic."""
        if self.joined_at is None:
            self.joined_at = self.clock()
        self.pump_.poll(timeout)
        now = self.clock()
        while (ev := self.engine.next_event()) is not None:
            if isinstance(ev, Changed):
                self.last_change = now
            elif isinstance(ev, Reconciled):
                if not self.reconciled_at:  # the catch-up: what it took to get the terrain
                    out = self.engine.stats.pdus_out
                    self.catch_up = {
                        "seconds": now - (self.joined_at or now),
                        "request_id_sent": out.get("request_id", 0),
                        "request_object_sent": out.get("request_object", 0),
                        "reply_object_pdus_received": self.engine.stats.pdus_in.get(
                            "reply_object", 0
                        ),
                    }
                self.reconciled_at.append(now)
        self.blasts.advance(now)

    def _observe(self, data: bytes, addr: Addr, now: float) -> None:
        for item in decode_datagram(data):
            if (
                isinstance(item, Decoded)
                and type(item.pdu) is Detonation
                and item.header.exercise_id == self.plan.exercise_id
            ):
                ex = self.blasts.observe(item.pdu, now)
                if ex is not None:
                    key = "{}:{}:{}".format(*ex.target.entity)
                    self.explosion_times[key] = round(time.time() - self.epoch, 3)

    def missiles_in_flight(self) -> int:
        """Munitions (entity kind 2) this host is dead-reckoning now."""
        return sum(
            1
            for t in self.engine.entities.entities.values()
            if t.pdu.entity_type[0] == EntityKind.MUNITION
        )

    def close(self) -> None:
        self.transport.close()

    # ----- what it reports ------------------------------------------------------------------
    def summary(self) -> dict[str, Any]:
        m = self.engine.matrix
        stats = self.engine.stats.to_json()
        return {
            "name": f"player-{self.index + 1}" if self.role == "player" else "view",
            "role": self.role,
            "address": f"{self.address[0]}:{self.address[1]}",
            "host": [SITE, self.engine.host],
            "late": self.role == "player" and self.index == self.plan.late_player,
            "joined_at": self.joined_at,
            "reconciled_at": self.reconciled_at,
            "catch_up": self.catch_up,
            "holes": sum(len(h) for h in self.engine.holes().values()),
            "objects": sum(1 for _ in m.visible()),
            "records": sum(1 for _ in m.records()),
            "terrain_digest": m.digest(),
            "heightfield_digest": self.world.ground.digest(),
            "craters_in_ground": len(self.world.ground.craters),
            "missiles_fired": self.engine.fired,
            "explosions": len(self.blasts.explosions),
            "explosion_digests": self.blasts.digests(),
            "explosion_times": self.explosion_times,
            "pdus_sent": sum(stats["pdus_out"].values()),
            "pdus_received": sum(stats["pdus_in"].values()),
            "stats": stats,
            "faults": {
                "lost": self.faults.lost,
                "duplicated": self.faults.duplicated,
                "reordered": self.faults.reordered,
            },
        }
