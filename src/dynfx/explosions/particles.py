"""Puff systems: fire, smoke and dust as particle systems of puffs, the same on every host.

The thesis reused Corbin's puffs for its clouds (III.A.1): each puff has an age, a position, a
size and a translucence, moves as a function of them, and goes from the unused queue to the active
queue and back when it reaches its maximum age. These are such systems, for the effects of a
detonation (:mod:`dynfx.explosions.fire`, :mod:`dynfx.explosions.smoke`):

- a :class:`PuffKind` says how one kind of puff is born (when, where, how fast), moves (drag
  towards the wind, buoyancy, gravity), grows, and changes colour, opacity and glow with the
  fraction ``f`` of its life that has passed;
- a :class:`PuffPool` holds a fixed number of *slots* (Corbin's queues): a puff takes a free slot
  when it is born and gives it back when it dies, so a smoke column of 60 puffs draws at most the
  few dozen alive at once and the pool never grows;
- :class:`PuffSystem` is a pool fed on a fixed schedule from one point (a fireball, a smoke
  column); :class:`Trail` is a pool fed at a fixed rate from a moving source (a missile's smoke).

Determinism, as in :mod:`dynfx.explosions.physical`: the random numbers are SplitMix64 of the
detonation's DIS event ID, the kind and the puff's number; motion is stepped at a fixed
:data:`STEP_HZ` counted from the system's start, so the state at the same age is bit for bit the
same at any frame rate and on any host; every per-step operation is element-wise IEEE arithmetic
(no exp, pow, sin or cos on arrays: growth and decay are rational functions of the age). The wind
is an input: hosts that sample the same wind field (:mod:`dynfx.winds`) see the same drift.
:meth:`PuffSystem.digest` is a SHA-256 of the state.

numpy and the standard library only.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]
F32 = NDArray[np.float32]
I64 = NDArray[np.int64]

#: the fixed internal step of every puff system (Hz)
STEP_HZ = 30
#: the wind a puff feels grows with its height h above the ground as h / (h + this), in metres:
#: a quarter of the field's wind at 13 m, half at 40 m (the field's winds are the clouds')
WIND_HEIGHT_M = 40.0
#: a puff's centre stays this share of its radius above the ground
GROUND_CLEARANCE = 0.3
#: the wind at the puffs is sampled every this many steps (and kept between)
WIND_EVERY = 3
#: random numbers drawn per puff: direction (3), place, speed, way (3), life, radii (2), shade,
#: birth, turn, heat
_RANDOMS = 15
#: a puff's picture turns at up to this many radians a second (smoke swirls)
SWIRL = 0.25
_MASK64 = (1 << 64) - 1


class Wind(Protocol):
    """What a puff system needs of a wind field (:class:`dynfx.winds.field.WindField`)."""

    def wind_at(self, xyz: F64, t: float) -> F64: ...


@dataclass(frozen=True)
class Ramp:
    """A piecewise-linear function of ``f`` in [0, 1]: ``values[i]`` at ``at[i]`` (increasing)."""

    at: tuple[float, ...]
    values: tuple[tuple[float, ...], ...]

    def __post_init__(self) -> None:
        if len(self.at) != len(self.values) or not self.at:
            raise ValueError("a ramp needs one value per point")
        if any(b <= a for a, b in zip(self.at, self.at[1:], strict=False)):
            raise ValueError(f"ramp points must increase: {self.at}")
        if len({len(v) for v in self.values}) != 1:
            raise ValueError("every value of a ramp has the same length")

    def __call__(self, f: F64) -> F64:
        """(n, k) values at ``f`` (n,) (clamped to the ends)."""
        v = np.asarray(self.values, dtype=np.float64)
        if len(self.at) == 1:
            return np.broadcast_to(v[0], (len(f), v.shape[1])).copy()
        out = np.empty((len(f), v.shape[1]), dtype=np.float64)
        for c in range(v.shape[1]):
            out[:, c] = np.interp(f, self.at, v[:, c])
        return out


def constant(*value: float) -> Ramp:
    return Ramp((0.0,), (tuple(value),))


@dataclass(frozen=True)
class PuffKind:
    """One kind of puff: its births, motion, growth and look (SI units, seconds of age).

    Births: ``count`` puffs spread evenly over ``emit`` (first, last birth) with a random share of
    the spacing, each living ``life`` (uniform between the two) seconds. They start inside a ball
    of ``source_radius`` about the source (a disc in the ground plane when ``flat_source``) with a
    speed in ``speed``: ``"ball"`` outwards from the source, ``"ring"`` outwards along the ground,
    ``"up"`` upwards in a cone whose horizontal share is ``cone``.

    Motion: the velocity relaxes towards ``wind_share`` of the wind (scaled down near the ground,
    :data:`WIND_HEIGHT_M`) at ``drag`` per second, plus ``buoyancy`` upwards (m/s^2, falling off
    as ``buoyancy_time / (buoyancy_time + age)``) less ``gravity``. Centres stay above the ground.

    Look: the radius grows from ``radius0`` to ``radius1`` (uniform between each pair) as
    ``age / (age + growth_time)``; ``colour`` (rgb) and ``glow`` (0 lit, 1 emissive) are ramps
    over the fraction ``f`` of life (each puff's colour read at ``f +- colour_spread``: some run
    hotter than others), each puff's colour scaled by ``1 +- colour_jitter``; opacity
    rises to ``alpha`` over ``fade_in`` of the life and falls to 0 from ``fade_out`` to the end;
    ``additive`` is the share of the colour added to what is behind instead of covering it.
    """

    name: str
    count: int
    emit: tuple[float, float]
    life: tuple[float, float]
    source_radius: float = 0.5
    flat_source: bool = False
    speed: tuple[float, float] = (0.0, 0.0)
    direction: str = "ball"
    cone: float = 0.3
    drag: float = 1.0
    buoyancy: float = 0.0
    buoyancy_time: float = 1.0
    gravity: float = 0.0
    wind_share: float = 1.0
    radius0: tuple[float, float] = (0.5, 0.5)
    radius1: tuple[float, float] = (1.0, 1.0)
    growth_time: float = 1.0
    colour: Ramp = field(default_factory=lambda: constant(0.5, 0.5, 0.5))
    colour_jitter: float = 0.0
    colour_spread: float = 0.0
    alpha: float = 1.0
    fade_in: float = 0.05
    fade_out: float = 0.5
    glow: Ramp = field(default_factory=lambda: constant(0.0))
    additive: float = 0.0

    def __post_init__(self) -> None:
        if self.count < 1:
            raise ValueError(f"{self.name}: count must be at least 1")
        if not (0.0 <= self.emit[0] <= self.emit[1]):
            raise ValueError(f"{self.name}: emit must be 0 <= first <= last")
        if not (0.0 < self.life[0] <= self.life[1]):
            raise ValueError(f"{self.name}: life must be 0 < shortest <= longest")
        if self.direction not in ("ball", "ring", "up"):
            raise ValueError(f"{self.name}: direction is ball, ring or up")
        if not (0.0 < self.fade_in <= self.fade_out < 1.0):
            raise ValueError(f"{self.name}: need 0 < fade_in <= fade_out < 1")

    @property
    def longest(self) -> float:
        """Seconds from the start until the last puff is gone."""
        return self.emit[1] + self.life[1]


@dataclass
class PuffFrame:
    """What to draw of one or more systems now: one row per live puff."""

    centres: F32  # (n, 3)
    radii: F32  # (n,)
    colours: F32  # (n, 4): rgb and opacity
    glow: F32  # (n,): 0 lit by the sun, 1 emissive
    additive: F32  # (n,): share added to what is behind
    turns: F32  # (n,): the angle (radians) each puff's picture is turned by on screen

    @staticmethod
    def empty() -> PuffFrame:
        z = np.zeros(0, dtype=np.float32)
        return PuffFrame(np.zeros((0, 3), np.float32), z, np.zeros((0, 4), np.float32), z, z, z)

    @staticmethod
    def join(frames: list[PuffFrame]) -> PuffFrame:
        if not frames:
            return PuffFrame.empty()
        return PuffFrame(
            np.concatenate([f.centres for f in frames]),
            np.concatenate([f.radii for f in frames]),
            np.concatenate([f.colours for f in frames]),
            np.concatenate([f.glow for f in frames]),
            np.concatenate([f.additive for f in frames]),
            np.concatenate([f.turns for f in frames]),
        )

    def __len__(self) -> int:
        return len(self.radii)


def _splitmix(x: int) -> int:
    z = (x + 0x9E3779B97F4A7C15) & _MASK64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK64
    return z ^ (z >> 31)


def seed_for(base: int, salt: int) -> int:
    """A 64-bit seed for one kind of puff of one effect: SplitMix64 of both."""
    return _splitmix(_splitmix(base & _MASK64) ^ (salt & _MASK64))


def randoms(seed: int, numbers: I64, k: int = _RANDOMS) -> F64:
    """(n, k) uniform numbers in [0, 1) for puffs ``numbers``: SplitMix64 of ``seed`` and a
    counter per (puff, column), as :func:`dynfx.explosions.physical.uniforms` (no library RNG)."""
    rows = numbers.astype(np.uint64).reshape(-1, 1)
    cols = np.arange(k, dtype=np.uint64)
    counter = np.add(np.multiply(rows, np.uint64(k), dtype=np.uint64), cols, dtype=np.uint64)
    with np.errstate(over="ignore"):
        z = counter * np.uint64(0x9E3779B97F4A7C15) + np.uint64(seed & _MASK64)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        z = z ^ (z >> np.uint64(31))
    out: F64 = (z >> np.uint64(11)).astype(np.float64) * (1.0 / 9007199254740992.0)
    return out


def _unit(v: F64) -> F64:
    n = np.sqrt(v[:, 0] * v[:, 0] + v[:, 1] * v[:, 1] + v[:, 2] * v[:, 2])
    out: F64 = v / np.where(n > 1e-12, n, 1.0)[:, None]
    return out


def initial_motion(kind: PuffKind, u: F64) -> tuple[F64, F64]:
    """(offset from the source, velocity), (n, 3) each, of puffs with random numbers ``u``."""
    n = len(u)
    d = u[:, 0:3] * 2.0 - 1.0  # a random direction: a point in the cube, normalised
    if kind.flat_source:
        d[:, 2] = 0.0
    d = _unit(d)
    # a disc fills evenly with sqrt(u); a ball is left denser at its centre (a hot core)
    r = np.sqrt(u[:, 3]) if kind.flat_source else u[:, 3]
    offset = d * (kind.source_radius * r)[:, None]
    speed = kind.speed[0] + (kind.speed[1] - kind.speed[0]) * u[:, 4]
    if kind.direction == "ball":
        way = _unit(u[:, 5:8] * 2.0 - 1.0)
    elif kind.direction == "ring":
        way = u[:, 5:8] * 2.0 - 1.0
        way[:, 2] = 0.15 * u[:, 7]
        way = _unit(way)
    else:  # up, in a cone
        way = np.empty((n, 3))
        way[:, 0:2] = (u[:, 5:7] * 2.0 - 1.0) * kind.cone
        way[:, 2] = 1.0
        way = _unit(way)
    return offset, way * speed[:, None]


class PuffPool:
    """``size`` slots of puffs in flight and the step that moves them (see the module's doc)."""

    def __init__(
        self, kind: PuffKind, size: int, ground_z: float | None, wind: Wind | None
    ) -> None:
        self.kind = kind
        self.size = size
        self.ground_z = ground_z
        self.wind = wind
        self.wind_t0 = 0.0
        self.step = 0  # internal steps taken
        self.puff = np.full(size, -1, dtype=np.int64)  # the puff number in each slot, -1 free
        self.birth = np.zeros(size)
        self.life = np.ones(size)
        self.r0 = np.zeros(size)
        self.r1 = np.zeros(size)
        self.shade = np.ones(size)
        self.turn = np.zeros(size)  # the picture's angle at birth and its swirl (radians/s)
        self.swirl = np.zeros(size)
        self.heat = np.zeros(size)  # added to f where the colour and glow ramps are read
        self.pos = np.zeros((size, 3))
        self.vel = np.zeros((size, 3))
        self.drift = np.zeros((size, 3))  # the wind each puff's velocity relaxes to

    @property
    def time(self) -> float:
        return self.step / STEP_HZ

    @property
    def alive(self) -> int:
        return int((self.puff >= 0).sum())

    def _place(self, slots: I64, numbers: I64, birth: F64, u: F64, source: F64) -> None:
        """Puffs ``numbers`` born at ``birth`` from ``source`` (n, 3) into ``slots``."""
        k = self.kind
        offset, vel = initial_motion(k, u)
        self.puff[slots] = numbers
        self.birth[slots] = birth
        self.life[slots] = k.life[0] + (k.life[1] - k.life[0]) * u[:, 8]
        self.r0[slots] = k.radius0[0] + (k.radius0[1] - k.radius0[0]) * u[:, 9]
        self.r1[slots] = k.radius1[0] + (k.radius1[1] - k.radius1[0]) * u[:, 10]
        self.shade[slots] = 1.0 + k.colour_jitter * (2.0 * u[:, 11] - 1.0)
        self.turn[slots] = 2.0 * math.pi * u[:, 13]
        self.heat[slots] = k.colour_spread * (2.0 * u[:, 14] - 1.0)
        self.swirl[slots] = SWIRL * (4.0 * (u[:, 13] * 8.0 % 1.0) - 2.0) * 0.5
        self.pos[slots] = source + offset
        self.vel[slots] = vel
        self.drift[slots] = 0.0  # until the next sample of the wind

    def radii(self, age: F64, live: NDArray[np.bool_]) -> F64:
        g = self.kind.growth_time
        r0, r1 = self.r0[live], self.r1[live]
        out: F64 = r0 + (r1 - r0) * (age / (age + g))
        return out

    def advance(self) -> None:
        """One internal step: the live puffs move, those past their life free their slots."""
        k = self.kind
        dt = 1.0 / STEP_HZ
        t = (self.step + 1) / STEP_HZ
        live = self.puff >= 0
        if live.any():
            idx = np.nonzero(live)[0]
            pos, vel = self.pos[idx], self.vel[idx]
            age = np.maximum(t - self.birth[idx], 0.0)
            acc = np.zeros_like(vel)
            if k.drag > 0.0:
                if self.wind is not None and k.wind_share > 0.0 and self.step % WIND_EVERY == 0:
                    self.drift[idx] = self._drift(pos, t)
                acc = (self.drift[idx] - vel) * k.drag
            if k.buoyancy or k.gravity:
                up = k.buoyancy * (k.buoyancy_time / (k.buoyancy_time + age)) - k.gravity
                acc[:, 2] += up
            vel = vel + acc * dt
            pos = pos + vel * dt
            if self.ground_z is not None:
                self._stay_above(pos, vel, age, live)
            self.pos[idx], self.vel[idx] = pos, vel
            dead = idx[age >= self.life[idx]]
            self.puff[dead] = -1
        self.step += 1

    def _drift(self, pos: F64, t: float) -> F64:
        """The wind (times the kind's share, less near the ground) at ``pos`` at time ``t``."""
        assert self.wind is not None
        k = self.kind
        w = np.asarray(self.wind.wind_at(pos, self.wind_t0 + t), dtype=np.float64)
        if self.ground_z is None:  # in the air, far above any ground
            out: F64 = w * k.wind_share
            return out
        h = np.maximum(pos[:, 2] - self.ground_z, 0.0)
        out = w * (k.wind_share * h / (h + WIND_HEIGHT_M))[:, None]
        return out

    def _stay_above(self, pos: F64, vel: F64, age: F64, live: NDArray[np.bool_]) -> None:
        assert self.ground_z is not None
        floor = self.ground_z + GROUND_CLEARANCE * self.radii(age, live)
        low = pos[:, 2] < floor
        if low.any():
            pos[low, 2] = floor[low]
            vel[low, 2] = np.maximum(vel[low, 2], 0.0)
            vel[low, 0:2] *= 0.97  # the ground slows what slides along it

    def frame(self, t: float | None = None) -> PuffFrame:
        """The live puffs at system time ``t`` (default: the last step), moved on from the last
        step by their velocity (for smooth drawing between steps)."""
        k = self.kind
        live = self.puff >= 0
        now = self.time if t is None else max(t, self.time)
        age = np.maximum(now - self.birth[live], 0.0)
        f = np.minimum(age / self.life[live], 1.0)
        ahead = min(now - self.time, 1.0 / STEP_HZ)
        centres = self.pos[live] + self.vel[live] * ahead
        fc = np.clip(f + self.heat[live], 0.0, 1.0)
        rgb = k.colour(fc) * self.shade[live][:, None]
        rise = np.minimum(f / k.fade_in, 1.0)
        fall = np.clip((1.0 - f) / (1.0 - k.fade_out), 0.0, 1.0)
        colours = np.empty((len(f), 4), dtype=np.float32)
        colours[:, 0:3] = np.clip(rgb, 0.0, 1.0)
        colours[:, 3] = k.alpha * rise * fall * fall * (3.0 - 2.0 * fall)  # smooth fade out
        return PuffFrame(
            centres.astype(np.float32),
            self.radii(age, live).astype(np.float32),
            colours,
            k.glow(fc)[:, 0].astype(np.float32),
            np.full(len(f), k.additive, dtype=np.float32),
            (self.turn[live] + self.swirl[live] * age).astype(np.float32),
        )

    def hash_into(self, h: hashlib._Hash) -> None:
        h.update(np.int64(self.step).tobytes())
        h.update(np.ascontiguousarray(self.puff, dtype="<i8").tobytes())
        for a in (self.birth, self.life, self.pos, self.vel, self.drift, self.r0, self.r1):
            h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())


def schedule(kind: PuffKind, u: F64) -> F64:
    """Birth times (count,) of a kind's puffs: evenly spaced over ``emit``, each moved on by a
    random share (at most 0.8) of the spacing; increasing."""
    n = kind.count
    e0, e1 = kind.emit
    spacing = (e1 - e0) / n
    births: F64 = e0 + spacing * (np.arange(n) + 0.8 * u[:, 12])
    return births


def pool_size(births: F64, lives: F64) -> int:
    """The most puffs alive at once (each alive on [birth, birth + life))."""
    ends = births + lives
    times = np.concatenate([births, ends])
    delta = np.concatenate([np.ones(len(births)), -np.ones(len(ends))])
    order = np.lexsort((delta, times))  # at a tie the death comes first
    return max(1, int(np.cumsum(delta[order]).max()))


class PuffSystem:
    """One kind of puff born on a fixed schedule from ``source``; see the module's doc.

    ``seed`` is the effect's (from the detonation's event ID), ``salt`` tells its kinds apart;
    ``ground_z`` is the ground's height under the source; ``wind`` is sampled at the puffs at
    ``wind_t0`` plus the system's age.
    """

    def __init__(
        self,
        kind: PuffKind,
        source: tuple[float, float, float] | F64,
        seed: int,
        salt: int,
        ground_z: float,
        wind: Wind | None = None,
        wind_t0: float = 0.0,
    ) -> None:
        self.kind = kind
        self.source = np.asarray(source, dtype=np.float64).reshape(3)
        self.seed = seed_for(seed, salt)
        self.u = randoms(self.seed, np.arange(kind.count, dtype=np.int64))
        self.births = schedule(kind, self.u)
        lives = kind.life[0] + (kind.life[1] - kind.life[0]) * self.u[:, 8]
        self.pool = PuffPool(kind, pool_size(self.births, lives), ground_z, wind)
        self.pool.wind_t0 = wind_t0
        # the step at whose end each puff appears (born during it; 0: there from the start)
        self._birth_step = np.ceil(self.births * STEP_HZ - 1e-9).astype(np.int64)
        self._next = 0  # the next puff to be born
        self._births()

    @property
    def time(self) -> float:
        return self.pool.time

    @property
    def finished(self) -> bool:
        """Every puff was born and has died: the system is over, its slots free."""
        return self._next >= self.kind.count and self.pool.alive == 0

    def _births(self) -> None:
        step = self.pool.step
        end = self._next
        while end < self.kind.count and self._birth_step[end] <= step:
            end += 1
        if end == self._next:
            return
        numbers = np.arange(self._next, end, dtype=np.int64)
        free = np.nonzero(self.pool.puff < 0)[0][: len(numbers)]
        if len(free) < len(numbers):  # cannot happen: the pool holds the most alive at once
            raise RuntimeError(f"{self.kind.name}: puff pool of {self.pool.size} is full")
        self.pool._place(free, numbers, self.births[numbers], self.u[numbers], self.source[None, :])
        # born during the step just taken: moved on by the share of it they lived
        lived = self.pool.time - self.births[numbers]
        self.pool.pos[free] += self.pool.vel[free] * lived[:, None]
        if self.pool.ground_z is not None:
            pos, vel = self.pool.pos[free], self.pool.vel[free]
            live = np.zeros(self.pool.size, dtype=bool)
            live[free] = True
            self.pool._stay_above(pos, vel, np.maximum(lived, 0.0), live)
            self.pool.pos[free], self.pool.vel[free] = pos, vel
        self._next = end

    def advance_to(self, age: float) -> PuffSystem:
        """Take every internal step due by ``age`` seconds after the start; returns self."""
        target = math.floor(age * STEP_HZ + 1e-6)
        while self.pool.step < target and not self.finished:
            self.pool.advance()
            self._births()
        if self.finished:
            self.pool.step = max(self.pool.step, target)
        return self

    def frame(self, age: float | None = None) -> PuffFrame:
        return self.pool.frame(age)

    def digest(self) -> str:
        h = hashlib.sha256()
        h.update(self.kind.name.encode())
        self.pool.hash_into(h)
        return h.hexdigest()


class Trail:
    """Smoke puffs left behind a moving source (a missile): one every ``spacing`` metres of its
    path, at the place and time the source passed there (linear between the positions
    :meth:`follow` is given).

    Puff ``k`` takes slot ``k`` modulo the pool, which holds every puff of the longest life of a
    source at ``max_speed``: the pool is recycled without search (a faster source's oldest puffs
    give their slots up early).
    """

    def __init__(
        self,
        kind: PuffKind,
        spacing: float,
        seed: int,
        start: float,
        ground_z: float | None = None,
        wind: Wind | None = None,
        max_speed: float = 400.0,
    ) -> None:
        self.kind = kind
        self.spacing = spacing
        self.seed = seed_for(seed, 0x7A11)
        self.start = start
        size = math.ceil(kind.life[1] * max_speed / spacing) + 1
        self.pool = PuffPool(kind, size, ground_z, wind)
        self.pool.wind_t0 = start
        self._made = 0  # puffs born so far
        self._path = 0.0  # metres the source has come
        self._last: tuple[float, F64] | None = None
        self.stopped = False

    @property
    def finished(self) -> bool:
        return self.stopped and self.pool.alive == 0

    def follow(self, t: float, position: tuple[float, float, float] | F64 | None) -> None:
        """Advance to time ``t``; the source is at ``position`` now (None: it is gone and the
        trail only fades where it is)."""
        if position is None:
            self.stopped = True
        elif not self.stopped:
            here = np.asarray(position, dtype=np.float64).reshape(3)
            if self._last is not None and t > self._last[0]:
                self._emit(t, here)
            self._last = (t, here)
        target = math.floor((t - self.start) * STEP_HZ + 1e-6)
        while self.pool.step < target:
            self.pool.advance()

    def _emit(self, now: float, here: F64) -> None:
        assert self._last is not None
        t0, p0 = self._last
        d = here - p0
        length = math.sqrt(float(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]))
        travelled = self._path + length
        first = self._made
        end = math.floor(travelled / self.spacing + 1e-9) + 1
        self._path = travelled
        if end <= first or length <= 0.0:
            return
        numbers = np.arange(first, end, dtype=np.int64)
        along = np.clip((numbers * self.spacing - (travelled - length)) / length, 0.0, 1.0)
        src = p0 + d * along[:, None]
        births = t0 + (now - t0) * along - self.start
        self.pool._place(
            numbers % self.pool.size, numbers, births, randoms(self.seed, numbers), src
        )
        self._made = end

    def frame(self, t: float | None = None) -> PuffFrame:
        return self.pool.frame(None if t is None else t - self.start)


__all__ = [
    "STEP_HZ",
    "PuffFrame",
    "PuffKind",
    "PuffPool",
    "PuffSystem",
    "Ramp",
    "Trail",
    "Wind",
    "constant",
    "initial_motion",
    "pool_size",
    "randoms",
    "schedule",
    "seed_for",
]
