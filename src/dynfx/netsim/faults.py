"""Fault injection (``tc netem`` is not available): loss, duplication, reordering, delay.

:class:`FaultInjector` is sans-IO: given a datagram and the time it arrived it says when each copy
should leave (none when lost). The relay (:mod:`dynfx.net.relay`) and the in-memory test network
(:mod:`dynfx.netsim.simnet`) both use it, seeded, so a failing run can be replayed.
"""

from __future__ import annotations

import random
from dataclasses import dataclass


@dataclass(frozen=True, slots=True)
class FaultSpec:
    loss: float = 0.0  # probability a datagram is dropped
    duplicate: float = 0.0  # probability a datagram is sent twice
    reorder: float = 0.0  # probability a datagram is held back by ``reorder_delay``
    delay: float = 0.0  # fixed one-way delay, seconds
    jitter: float = 0.0  # uniform extra delay 0..jitter, seconds
    reorder_delay: float = 0.02
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("loss", "duplicate", "reorder"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise ValueError(f"FaultSpec.{name}: expected a probability 0..1, got {v}")
        for name in ("delay", "jitter", "reorder_delay"):
            if getattr(self, name) < 0:
                raise ValueError(f"FaultSpec.{name}: expected seconds >= 0")

    @property
    def clean(self) -> bool:
        return not (self.loss or self.duplicate or self.reorder or self.delay or self.jitter)


class FaultInjector:
    def __init__(self, spec: FaultSpec) -> None:
        self.spec = spec
        self.rng = random.Random(spec.seed)
        self.lost = 0
        self.duplicated = 0
        self.reordered = 0
        self.passed = 0

    def schedule(self, now: float) -> list[float]:
        """Departure times for the copies of one datagram that arrived at ``now``."""
        s, r = self.spec, self.rng
        if s.loss and r.random() < s.loss:
            self.lost += 1
            return []
        copies = 2 if s.duplicate and r.random() < s.duplicate else 1
        if copies == 2:
            self.duplicated += 1
        out = []
        for _ in range(copies):
            t = now + s.delay + (r.uniform(0, s.jitter) if s.jitter else 0.0)
            if s.reorder and r.random() < s.reorder:
                t += s.reorder_delay * (0.5 + r.random())
                self.reordered += 1
            out.append(t)
        self.passed += 1
        return out
