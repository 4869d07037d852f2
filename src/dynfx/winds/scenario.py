"""A ready-to-run wind world: the 50-puff rule applied to a designed cloud, motion parameters and
the initial population, in one call (used by ``dynfx winds`` and reusable by the exercise)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dynfx.winds.cells import CellField
from dynfx.winds.field import FloatArray, WindField, World
from dynfx.winds.population import (
    CloudLayout,
    CloudState,
    MotionParams,
    initial_state,
    layout_for,
    state_at,
)


@dataclass(frozen=True, slots=True)
class Scenario:
    params: MotionParams
    layout: CloudLayout
    state: CloudState


def make_scenario(
    centers: FloatArray,
    sizes: FloatArray,
    field: WindField | None = None,
    *,
    seed: int = 0,
    lag: float = 10.0,
    world: World | None = None,
    at: Sequence[tuple[float, float, float]] = (),
) -> Scenario:
    """The world for a designed cloud (puff ``centers (p, 3)`` and ``sizes (p,)``).

    ``at`` places the first clouds' middle puffs at given points (analysis and tests); the rest are
    placed at random from ``seed``. The number of clouds follows the 50-puff rule either way.
    """
    world = world or World()
    params = MotionParams(field=field or CellField(world=world), world=world, lag=lag, seed=seed)
    layout = layout_for(centers, sizes)
    if len(at) > layout.clouds:
        raise ValueError(f"{len(at)} placed clouds but the world holds {layout.clouds}")
    state = initial_state(params, layout.clouds)
    if at:
        pos = state.position.copy()
        pos[: len(at)] = np.asarray(at, dtype=np.float64).reshape(-1, 3)
        state = state_at(params, pos)
    return Scenario(params, layout, state)
