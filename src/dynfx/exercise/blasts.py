"""Targets that explode when a Detonation PDU says they were hit — the same fragments on every host.

Every host of the exercise (players and the battlefield view) keeps one :class:`TargetExplosions`.
A Detonation PDU whose result is an entity impact (or entity proximate) and whose target entity is one
of the plan's targets starts that target's explosion in the physical motion model of
:mod:`dynfx.explosions.physical`, seeded from the detonation's event ID, at the impact point the PDU
carries. Nothing else goes into it, so every host computes the same fragments; each host reports a
digest of the fragments at a fixed time after the detonation (:data:`CHECK_S`) and the orchestrator
compares them. The digest costs :data:`CHECK_S` of the motion model's steps, so it is not taken
when the PDU arrives (a view would stall a frame on it): a host that advances its explosions takes
it on the way, when the fragments reach :data:`CHECK_S`, and reading it earlier steps a copy there.

With a ground (a height field) the fragments fly in the target's *level frame* -- its position,
turned by its heading, z up -- and bounce and come to rest on the ground as it is at each step,
craters included; a tilted target's fragments start tilted by its pitch and roll (so a view draws
the fragments under a node placed at the position with the heading only, and the intact model
with ``setHpr(heading, pitch, roll)``). Hosts agree on the fragments as long as they agree on the
ground near the target, which they do but for a crater that reaches one host before the
detonation and another after it.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from dynfx.dis import Detonation
from dynfx.dis.enums import DetonationResult
from dynfx.exercise.targets import Target
from dynfx.explosions.form import ExplodableForm
from dynfx.explosions.physical import (
    EventId,
    FragmentState,
    PhysicalParams,
    Terrain,
    advance,
    advance_to,
    detonate,
    step_index,
)
from dynfx.terrain.frame import Frame
from dynfx.terrain.heightfield import HeightField

#: Seconds after its detonation at which each host digests an explosion's fragments.
CHECK_S = 2.0
#: The detonation results that hit the target entity the PDU names.
ENTITY_HIT_RESULTS = frozenset(
    {DetonationResult.ENTITY_IMPACT, DetonationResult.ENTITY_PROXIMATE_DETONATION}
)


@dataclass(frozen=True)
class GroundBurst:
    """A detonation whose result is no entity hit (a ground impact, a detonation in the air):
    what a view needs to raise its dust from the same event ID on every host."""

    event: EventId
    location: tuple[float, float, float]  # local terrain metres (east, north, up)
    started: float  # this host's clock when the Detonation PDU arrived


#: Detonation results that leave nothing to draw (a dud)
NO_BURST_RESULTS = frozenset({DetonationResult.NONE_OR_DUD})


@dataclass
class Explosion:
    """One target's explosion as this host saw it."""

    target: Target
    event: EventId
    # the impact point in the target's level frame (the model's coordinates, when it is level)
    impact_model: tuple[float, float, float]
    started: float  # this host's clock when the Detonation PDU arrived
    state: FragmentState
    #: the fragments at the detonation, until the digest is taken
    initial: FragmentState | None
    params: PhysicalParams
    checked: str | None = None  # the digest, once taken

    @property
    def check_step(self) -> int:
        """The step (since the detonation) whose fragments the digest is of."""
        return round(CHECK_S * self.params.step_hz)

    @property
    def digest(self) -> str:
        """The fragments' digest :data:`CHECK_S` after the detonation; read before the fragments
        get there, it steps a copy from the detonation's (same bits either way)."""
        if self.checked is None:
            assert self.initial is not None
            self._take(advance(self.params, self.initial, self.check_step))
        assert self.checked is not None
        return self.checked

    def _take(self, at_check: FragmentState) -> None:
        self.checked = fragments_digest(at_check)
        self.initial = None

    def advance_to(self, age: float, *, past_check: bool = True) -> None:
        """Move the fragments to ``age`` seconds after the detonation, taking the digest when
        they pass :data:`CHECK_S`; ``past_check=False``: no further than that (a host that draws
        no fragments needs only the digest)."""
        due = step_index(age, self.params.step_hz) - self.state.start_step
        if self.checked is None and self.state.step <= self.check_step <= due:
            self.state = advance(self.params, self.state, self.check_step - self.state.step)
            self._take(self.state)
        if past_check or self.checked is None:
            self.state = advance_to(self.params, self.state, age)


def _to_model(target: Target, p: np.ndarray) -> np.ndarray:
    """A local-terrain point in the target's level frame (translation, then heading): the model's
    coordinates when the target stands level."""
    d = p - np.asarray(target.position, dtype=np.float64)
    h = math.radians(target.heading_deg)
    c, s = math.cos(h), math.sin(h)
    # Panda3D heading turns +y towards -x: model = R(-h) (world - position)
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])


def fragments_digest(state: FragmentState) -> str:
    """SHA-256 of the fragments' centres and orientations (float64 bytes, little-endian)."""
    h = hashlib.sha256()
    h.update(np.ascontiguousarray(state.centres, dtype="<f8").tobytes())
    h.update(np.ascontiguousarray(state.orientations, dtype="<f8").tobytes())
    return h.hexdigest()


@dataclass
class TargetExplosions:
    """The plan's targets on one host, and their explosions when hit; ``ground``: the height
    field the fragments fall on (None: the plane z = 0)."""

    targets: tuple[Target, ...]
    forms: Mapping[str, ExplodableForm]  # model path -> explodable form
    frame: Frame = field(default_factory=Frame)
    params: PhysicalParams = field(default_factory=PhysicalParams)
    explosions: dict[tuple[int, int, int], Explosion] = field(default_factory=dict)
    ignored: int = 0
    ground: HeightField | None = None
    #: detonations that hit no target, by event ID (site, application, event number)
    bursts: dict[tuple[int, int, int], GroundBurst] = field(default_factory=dict)

    def observe(self, pdu: Detonation, now: float) -> Explosion | None:
        """Start the explosion a Detonation PDU asks for (once per target); returns it, or None.
        A detonation that is no entity hit is kept in :attr:`bursts` (once per event ID)."""
        if pdu.detonation_result not in ENTITY_HIT_RESULTS:
            self._burst(pdu, now)
            return None
        e = pdu.target_entity_id
        tid = (int(e[0]), int(e[1]), int(e[2]))
        target = next((t for t in self.targets if t.entity == tid), None)
        if target is None or tid in self.explosions:
            self.ignored += target is None
            return None
        impact = self.frame.from_ecef(np.asarray(pdu.location, dtype=np.float64))
        local = _to_model(target, impact)
        event = EventId(*(int(x) for x in pdu.event_id))
        form = self.forms[target.model]
        tilt = (target.pitch_deg, target.roll_deg)
        if self.ground is None:
            state0 = detonate(form, local, event, self.params, ground_z=0.0, tilt_deg=tilt)
        else:
            terrain = Terrain(self.ground, target.position, target.heading_deg)
            state0 = detonate(form, local, event, self.params, terrain=terrain, tilt_deg=tilt)
        ex = Explosion(
            target=target,
            event=event,
            impact_model=(float(local[0]), float(local[1]), float(local[2])),
            started=now,
            state=state0,
            initial=state0,
            params=self.params,
        )
        self.explosions[tid] = ex
        return ex

    def _burst(self, pdu: Detonation, now: float) -> None:
        key = (int(pdu.event_id[0]), int(pdu.event_id[1]), int(pdu.event_id[2]))
        if pdu.detonation_result in NO_BURST_RESULTS or key in self.bursts:
            return
        p = self.frame.from_ecef(np.asarray(pdu.location, dtype=np.float64))
        loc = (float(p[0]), float(p[1]), float(p[2]))
        self.bursts[key] = GroundBurst(EventId(*key), loc, now)

    def advance(self, now: float, *, past_check: bool = True) -> None:
        """Move every explosion to this host's time ``now`` (fixed internal steps), taking each
        digest on the way; ``past_check=False``: no explosion beyond its digest (a host that
        draws no fragments)."""
        for ex in self.explosions.values():
            ex.advance_to(now - ex.started, past_check=past_check)

    def digests(self) -> dict[str, str]:
        return {"{}:{}:{}".format(*tid): ex.digest for tid, ex in sorted(self.explosions.items())}

    @property
    def num_fragments(self) -> int:
        return sum(len(ex.state.centres) for ex in self.explosions.values())
