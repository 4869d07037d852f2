"""A ready-to-run wind world: the 50-puff rule applied to a designed cloud, motion parameters and
the initial population, in one call (used by ``dynfx winds`` and reusable by the exercise).

:func:`make_scenario` fills the world with copies of one cloud (the thesis's way);
:func:`make_field_scenario` with clouds of several designs and sizes, one each (a natural sky);
:func:`scenario_for` asks a cloud design which (its ``field_clouds(seed)``). Either way
:attr:`Scenario.puffs` (a :class:`FieldLayout`) says, puff by puff, what the viewers draw: each
puff's offset from its cloud's middle puff, size, shade and outward normal.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from dynfx.winds.cells import CellField
from dynfx.winds.field import FloatArray, IntArray, WindField, World
from dynfx.winds.population import (
    CloudLayout,
    CloudState,
    MotionParams,
    initial_state,
    layout_for,
    middle_index,
    state_at,
)

# One cloud for the wind world: centres (p, 3), sizes (p,), shades (p,) or None (all 1), outward
# normals (p, 3) or None (none), the index of its middle puff or None (the thesis's, p // 2).
CloudPuffs = tuple[FloatArray, FloatArray, FloatArray | None, FloatArray | None, int | None]


class FieldSource(Protocol):
    """A cloud design as the wind world sees it (:class:`dynfx.clouds.cloudfile.CloudDesign`)."""

    def field_clouds(self, seed: int = 0) -> Sequence[CloudPuffs]: ...

    def spawn_z(self) -> tuple[float, float] | None: ...


@dataclass(frozen=True, slots=True)
class FieldLayout:
    """Every puff of the world, cloud by cloud (the clouds' puffs are contiguous, in order).

    offsets : (P, 3) float64
        Each puff's centre relative to its cloud's middle puff.
    sizes : (P,) float64
        Radius, metres.
    shades : (P,) float64
        Brightness multiplier (``PuffField.update(shades=)``; 1: evenly lit).
    normals : (P, 3) float64
        Outward direction in its cloud (``PuffField.update(normals=)``; zero: none).
    cloud : (P,) int32
        The cloud (row of the population state) each puff belongs to.
    clouds : int
        Number of clouds.
    default_used : bool
        True when the thesis's default 5-puff cloud stands in (a file cloud of over 50 puffs).
    """

    offsets: FloatArray
    sizes: FloatArray
    shades: FloatArray
    normals: FloatArray
    cloud: IntArray
    clouds: int
    default_used: bool = False

    @property
    def total_puffs(self) -> int:
        return int(self.sizes.shape[0])

    @property
    def puffs_per_cloud(self) -> int:
        """Puffs per cloud, on average (rounded)."""
        return int(round(self.total_puffs / max(self.clouds, 1)))

    def counts(self) -> IntArray:
        """(clouds,) puffs in each cloud."""
        out: IntArray = np.bincount(self.cloud, minlength=self.clouds).astype(np.int32)
        return out

    def centres(self, position: FloatArray, out: np.ndarray | None = None) -> np.ndarray:
        """``(P, 3)`` float32 world centres of every puff, from the clouds' middle puffs
        ``position (clouds, 3)``; ``out`` is filled in place when given."""
        if out is None:
            out = np.empty((self.total_puffs, 3), dtype=np.float32)
        np.add(np.take(position, self.cloud, axis=0), self.offsets, out=out, casting="unsafe")
        return out

    @classmethod
    def copies(
        cls,
        layout: CloudLayout,
        shades: FloatArray | None = None,
        normals: FloatArray | None = None,
    ) -> FieldLayout:
        """``layout.clouds`` copies of its one cloud (the thesis's 50-puff rule). ``shades`` and
        ``normals`` are the design's (per puff of one cloud), ignored where the default cloud
        stands in."""
        p, m = layout.puffs_per_cloud, layout.clouds
        sh = np.ones(p) if shades is None or layout.default_used else np.asarray(shades, float)
        nm = (
            np.zeros((p, 3))
            if normals is None or layout.default_used
            else np.asarray(normals, float).reshape(p, 3)
        )
        return cls(
            offsets=np.tile(layout.offsets, (m, 1)),
            sizes=np.tile(layout.sizes, m),
            shades=np.tile(sh, m),
            normals=np.tile(nm, (m, 1)),
            cloud=np.repeat(np.arange(m, dtype=np.int32), p),
            clouds=m,
            default_used=layout.default_used,
        )

    @classmethod
    def of(cls, clouds: Sequence[CloudPuffs]) -> FieldLayout:
        """One cloud per entry, each offset from its middle puff."""
        offs, sizes, shades, normals, owner = [], [], [], [], []
        for k, (c, s, sh, nm, ref) in enumerate(clouds):
            c = np.asarray(c, dtype=np.float64).reshape(-1, 3)
            s = np.asarray(s, dtype=np.float64).reshape(-1)
            p = c.shape[0]
            if p == 0 or s.shape[0] != p:
                raise ValueError(f"cloud {k}: need one size per puff and at least one puff")
            mid = middle_index(p) if ref is None else int(ref)
            if not 0 <= mid < p:
                raise ValueError(f"cloud {k}: middle puff {mid} out of 0..{p - 1}")
            offs.append(c - c[mid])
            sizes.append(s)
            shades.append(np.ones(p) if sh is None else np.asarray(sh, float).reshape(p))
            normals.append(np.zeros((p, 3)) if nm is None else np.asarray(nm, float).reshape(p, 3))
            owner.append(np.full(p, k, dtype=np.int32))
        if not offs:
            raise ValueError("a field needs at least one cloud")
        return cls(
            offsets=np.concatenate(offs),
            sizes=np.concatenate(sizes),
            shades=np.concatenate(shades),
            normals=np.concatenate(normals),
            cloud=np.concatenate(owner),
            clouds=len(offs),
        )


@dataclass(frozen=True, slots=True)
class Scenario:
    """``layout``: the thesis's one cloud copied (a :class:`CloudLayout`), or, for a field of
    several designs, the same :class:`FieldLayout` as ``puffs``; ``puffs``: every puff."""

    params: MotionParams
    layout: CloudLayout | FieldLayout
    state: CloudState
    puffs: FieldLayout


def _params(
    field: WindField | None,
    seed: int,
    lag: float,
    world: World | None,
    spawn_z: tuple[float, float] | None,
) -> MotionParams:
    world = world or World()
    field = field or CellField(world=world)
    if spawn_z is None:
        return MotionParams(field=field, world=world, lag=lag, seed=seed)
    return MotionParams(field=field, world=world, lag=lag, seed=seed, spawn_z=spawn_z)


def _populate(
    params: MotionParams, clouds: int, at: Sequence[tuple[float, float, float]]
) -> CloudState:
    if len(at) > clouds:
        raise ValueError(f"{len(at)} placed clouds but the world holds {clouds}")
    state = initial_state(params, clouds)
    if at:
        pos = state.position.copy()
        pos[: len(at)] = np.asarray(at, dtype=np.float64).reshape(-1, 3)
        state = state_at(params, pos)
    return state


def make_scenario(
    centers: FloatArray,
    sizes: FloatArray,
    field: WindField | None = None,
    *,
    seed: int = 0,
    lag: float = 10.0,
    world: World | None = None,
    at: Sequence[tuple[float, float, float]] = (),
    shades: FloatArray | None = None,
    normals: FloatArray | None = None,
    spawn_z: tuple[float, float] | None = None,
) -> Scenario:
    """The world for a designed cloud (puff ``centers (p, 3)`` and ``sizes (p,)``), copied.

    ``at`` places the first clouds' middle puffs at given points (analysis and tests); the rest are
    placed at random from ``seed``. The number of clouds follows the 50-puff rule either way.
    ``shades`` and ``normals`` (per puff of the design) go to :attr:`Scenario.puffs`.
    """
    params = _params(field, seed, lag, world, spawn_z)
    layout = layout_for(centers, sizes)
    state = _populate(params, layout.clouds, at)
    return Scenario(params, layout, state, FieldLayout.copies(layout, shades, normals))


def make_field_scenario(
    clouds: Sequence[CloudPuffs],
    field: WindField | None = None,
    *,
    seed: int = 0,
    lag: float = 10.0,
    world: World | None = None,
    at: Sequence[tuple[float, float, float]] = (),
    spawn_z: tuple[float, float] | None = None,
) -> Scenario:
    """The world holding ``clouds`` (one each, of any designs and sizes; see :data:`CloudPuffs`).

    One cloud alone is the thesis's world: the 50-puff rule copies it (:func:`make_scenario`).
    ``spawn_z`` is the height range of the middle puffs of clouds entering the world (default:
    the wind world's own).
    """
    if len(clouds) == 1:
        c, s, sh, nm, _ = clouds[0]
        return make_scenario(
            c, s, field, seed=seed, lag=lag, world=world, at=at, shades=sh, normals=nm,
            spawn_z=spawn_z,
        )  # fmt: skip
    params = _params(field, seed, lag, world, spawn_z)
    layout = FieldLayout.of(clouds)
    state = _populate(params, layout.clouds, at)
    return Scenario(params, layout, state, layout)


def scenario_for(
    design: FieldSource,
    field: WindField | None = None,
    *,
    seed: int = 0,
    lag: float = 10.0,
    world: World | None = None,
    at: Sequence[tuple[float, float, float]] = (),
) -> Scenario:
    """The world a cloud design asks for: its ``field_clouds(seed)`` (the thesis's one cloud
    copied, or a natural sky of varied clouds), entering at its ``spawn_z()``."""
    return make_field_scenario(
        design.field_clouds(seed), field, seed=seed, lag=lag, world=world, at=at,
        spawn_z=design.spawn_z(),
    )  # fmt: skip


__all__ = [
    "CloudPuffs",
    "FieldLayout",
    "FieldSource",
    "Scenario",
    "make_field_scenario",
    "make_scenario",
    "scenario_for",
]
