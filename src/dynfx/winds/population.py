"""The cloud population: structure-of-arrays state and a pure, exact step.

State (:class:`CloudState`) holds one row per cloud: the position and velocity of the cloud's
*middle puff* (thesis IV.D: "the program determines which cell the cloud is in by comparing the
position of the middle puff"), its cell, and counters. Every puff of a cloud moves with it, so
puff positions are the middle puff plus fixed offsets (:func:`puff_positions`).

Motion model (spec winds.md). Each cloud's velocity ``v`` lags the wind ``w`` at its middle puff
with a first-order lag of time constant ``lag`` seconds, ``dv/dt = (w - v) / lag``. Holding ``w``
over a step (it is sampled once, at the start), the lag has the exact solution

    v(dt) = w + (v0 - w) a,        x(dt) = x0 + w dt + (v0 - w) lag (1 - a),    a = exp(-dt / lag)

so a step of any size gives the same motion inside a cell; where the wind changes (at a cell
boundary) the only dependence on dt is *when* the change is noticed, at most one step late.

World bounds: a cloud whose middle puff leaves the world (:class:`dynfx.winds.field.World`) is
switched off and at once switched back on at one of the two X boundaries, at a random Y and Z,
with the local wind's velocity. Randomness comes from a generator keyed by ``(seed, step)``, so
:func:`step` stays a pure function of ``(params, state, dt)`` and runs repeat exactly.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from dynfx.winds.cells import CellField
from dynfx.winds.field import BoolArray, FloatArray, IntArray, WindField, World
from dynfx.winds.instances import PuffInstances, far_to_near
from dynfx.winds.scratch import work_array

DEFAULT_CLOUDS = 200
"""Clouds in the world when the file's cloud has more than :data:`PUFF_LIMIT` puffs (thesis IV.D)."""
FILE_CLOUDS = 50
"""Clouds in the world when the file's cloud has at most :data:`PUFF_LIMIT` puffs."""
PUFF_LIMIT = 50
"""The wind simulator's puff-per-cloud limit (thesis IV.D)."""


@dataclass(frozen=True, slots=True)
class MotionParams:
    """Everything the step needs that does not change while it runs.

    field : WindField
        The wind (default: the thesis's ten cells).
    world : World
        Bounds and ceiling.
    lag : float
        Time constant in seconds of the smooth change towards a new cell's wind.
    spawn_z : (float, float)
        Height range in metres for clouds (re)entering the world.
    seed : int
        Seed of the respawn generator.
    """

    field: WindField = dataclasses.field(default_factory=CellField)
    world: World = dataclasses.field(default_factory=World)
    lag: float = 10.0
    spawn_z: tuple[float, float] = (1000.0, 3000.0)
    seed: int = 0

    def __post_init__(self) -> None:
        if self.lag <= 0.0:
            raise ValueError(f"lag must be positive, got {self.lag}")
        lo, hi = self.spawn_z
        if not (0.0 <= lo <= hi <= self.world.ceiling):
            raise ValueError(f"spawn_z {self.spawn_z} must lie within 0..{self.world.ceiling}")


@dataclass(frozen=True, slots=True)
class CloudState:
    """The population after ``step`` steps.

    position, velocity : (m, 3) float64
        Middle puff of each cloud, metres and m/s.
    cell : (m,) int32
        Cell of each middle puff (``WindField.cell_at``).
    respawned : (m,) bool
        Clouds that left the world during the last step and re-entered at an X boundary.
    time : float
        Simulated seconds.
    step : int
        Steps taken.
    respawns : int
        Respawns since the start.
    """

    position: FloatArray
    velocity: FloatArray
    cell: IntArray
    respawned: BoolArray
    time: float = 0.0
    step: int = 0
    respawns: int = 0

    @property
    def count(self) -> int:
        return int(self.position.shape[0])


def initial_state(params: MotionParams, clouds: int) -> CloudState:
    """``clouds`` clouds at random places inside the world, each already moving with its wind."""
    if clouds < 0:
        raise ValueError(f"clouds must be >= 0, got {clouds}")
    rng = np.random.default_rng([params.seed, 0x57494E44])  # distinct stream from respawns
    w = params.world
    pos = np.empty((clouds, 3), dtype=np.float64)
    pos[:, 0] = rng.uniform(w.x_min, w.x_max, clouds)
    pos[:, 1] = rng.uniform(w.y_min, w.y_max, clouds)
    pos[:, 2] = rng.uniform(params.spawn_z[0], params.spawn_z[1], clouds)
    return state_at(params, pos)


def state_at(params: MotionParams, position: FloatArray, time: float = 0.0) -> CloudState:
    """A state with clouds at ``position (m, 3)``, each moving with the wind there."""
    pos = np.array(position, dtype=np.float64).reshape(-1, 3)
    vel = params.field.wind_at(pos, time)
    return CloudState(
        position=pos,
        velocity=vel,
        cell=params.field.cell_at(pos),
        respawned=np.zeros(pos.shape[0], dtype=np.bool_),
        time=time,
    )


def step(
    params: MotionParams, state: CloudState, dt: float, out: CloudState | None = None
) -> CloudState:
    """The population ``dt`` seconds later. Pure: ``state`` is not modified.

    ``out``, a spare state of the same size (not ``state``, nor one sharing its arrays), takes the
    result in its arrays, so that a frame loop that swaps two states allocates nothing
    (``state, spare = step(params, state, dt, out=spare), state``); ``out`` is not to be read
    afterwards. Without it, the result has new arrays.
    """
    if dt <= 0.0:
        raise ValueError(f"dt must be positive, got {dt}")
    m = state.count
    if out is None:
        position = np.empty_like(state.position)
        velocity = np.empty_like(state.velocity)
        cell_into: IntArray | None = None
    else:
        if out.count != m or _shares_memory(out, state):
            raise ValueError("out must be a spare state of the same size, apart from state")
        position, velocity, cell_into = out.position, out.velocity, out.cell
    _lag_into(params, state, dt, position, velocity)
    time = state.time + dt
    respawned = params.world.outside(position)
    n_out = int(np.count_nonzero(respawned))
    if n_out:
        _respawn(params, position, velocity, respawned, time, state.step + 1)
    cell = params.field.cell_at(position)
    if cell_into is not None:
        np.copyto(cell_into, cell)
        cell = cell_into
    return CloudState(
        position=position,
        velocity=velocity,
        cell=cell,
        respawned=respawned,
        time=time,
        step=state.step + 1,
        respawns=state.respawns + n_out,
    )


def _lag_into(
    params: MotionParams, state: CloudState, dt: float, position: FloatArray, velocity: FloatArray
) -> None:
    """The lag's exact solution over ``dt`` (see the module's doc) into ``position`` and
    ``velocity``, in the order of operations of ``x + w dt + (v - w) lag (1 - a)`` and
    ``w + (v - w) a``, with one work array besides the wind."""
    target = params.field.wind_at(state.position, state.time)
    a = np.exp(-dt / params.lag)
    excess = np.subtract(state.velocity, target, out=velocity)
    np.multiply(target, dt, out=position)
    position += state.position
    drift = work_array("population.drift", excess.shape, np.float64)
    np.multiply(excess, params.lag * (1.0 - a), out=drift)
    position += drift
    excess *= a
    excess += target  # now the velocity: w + (v - w) a


def _shares_memory(a: CloudState, b: CloudState) -> bool:
    return any(
        np.may_share_memory(x, y)
        for x in (a.position, a.velocity, a.cell)
        for y in (b.position, b.velocity, b.cell)
    )


def copy_state(state: CloudState) -> CloudState:
    """An independent copy of ``state`` (new arrays): a frame loop's second state for
    ``step(..., out=)``, or its own first one, apart from the caller's."""
    return CloudState(
        position=state.position.copy(),
        velocity=state.velocity.copy(),
        cell=state.cell.copy(),
        respawned=state.respawned.copy(),
        time=state.time,
        step=state.step,
        respawns=state.respawns,
    )


def _respawn(
    params: MotionParams,
    position: FloatArray,
    velocity: FloatArray,
    out: BoolArray,
    time: float,
    step_index: int,
) -> None:
    """Switch the clouds ``out`` back on at an X boundary (in place on this step's new arrays).

    Each cloud gets a random Y and Z; of the two X boundaries it takes one where the wind blows
    into the world (both, in the thesis's world, so the choice is random), or either when neither
    does.
    """
    rng = np.random.default_rng([params.seed, step_index])
    idx = np.flatnonzero(out)
    k = idx.size
    w = params.world
    y = rng.uniform(w.y_min, w.y_max, k)
    z = rng.uniform(params.spawn_z[0], params.spawn_z[1], k)
    pick = rng.random(k)
    west = np.column_stack([np.full(k, w.x_min), y, z])
    east = np.column_stack([np.full(k, w.x_max), y, z])
    inflow_west = params.field.wind_at(west, time)[:, 0] > 0.0
    inflow_east = params.field.wind_at(east, time)[:, 0] < 0.0
    both_or_neither = inflow_west == inflow_east
    take_west = np.where(both_or_neither, pick < 0.5, inflow_west)
    start = np.where(take_west[:, None], west, east)
    position[idx] = start
    velocity[idx] = params.field.wind_at(start, time)


def run(params: MotionParams, state: CloudState, dt: float, steps: int) -> CloudState:
    """``steps`` steps of ``dt``."""
    for _ in range(steps):
        state = step(params, state, dt)
    return state


def speed(state: CloudState) -> FloatArray:
    """``(m,)`` horizontal speed of each cloud in m/s."""
    out: FloatArray = np.hypot(state.velocity[:, 0], state.velocity[:, 1])
    return out


# --- puffs -------------------------------------------------------------------------------------


def default_cloud(radius: float) -> FloatArray:
    """The default 5-puff cloud (thesis Figure 13) for puffs of ``radius``: offsets ``(5, 3)``.

    A flat cloud, as the thesis says ("almost no depth"): three puffs in a row along X, one radius
    apart so that neighbours overlap by half, with two puffs above them in the gaps. Offsets are
    from the middle puff (index 2).
    """
    r = float(radius)
    return np.array(
        [
            [-r, 0.0, 0.0],
            [-0.5 * r, 0.0, 0.8 * r],
            [0.0, 0.0, 0.0],
            [0.5 * r, 0.0, 0.8 * r],
            [r, 0.0, 0.0],
        ]
    )


@dataclass(frozen=True, slots=True)
class CloudLayout:
    """What the world is filled with: ``clouds`` copies of one cloud of puffs.

    offsets : (p, 3) float64
        Puff centres relative to the middle puff.
    sizes : (p,) float64
        Puff sizes (radius, metres, as :meth:`dynfx.clouds.cloudfile.CloudDesign.puffs` gives them).
    clouds : int
        Number of clouds.
    default_used : bool
        True when the file's cloud had more than 50 puffs and the default 5-puff cloud stands in.
    """

    offsets: FloatArray
    sizes: FloatArray
    clouds: int
    default_used: bool

    @property
    def puffs_per_cloud(self) -> int:
        return int(self.offsets.shape[0])

    @property
    def total_puffs(self) -> int:
        return self.clouds * self.puffs_per_cloud


def middle_index(count: int) -> int:
    """Index of a cloud's middle puff."""
    return count // 2


def layout_for(centers: FloatArray, sizes: FloatArray) -> CloudLayout:
    """The thesis's 50-puff rule applied to a designed cloud (``centers (p, 3)``, ``sizes (p,)``).

    More than 50 puffs: 200 clouds of the default 5-puff cloud, its puffs the file's mean radius (the
    file's other parameters, material and light, stay with the caller). Otherwise: 50 clouds of the
    file's own puffs, offset from its middle puff.
    """
    c = np.asarray(centers, dtype=np.float64).reshape(-1, 3)
    s = np.asarray(sizes, dtype=np.float64).reshape(-1)
    if c.shape[0] != s.shape[0] or c.shape[0] == 0:
        raise ValueError(
            f"need one size per puff and at least one puff, got {c.shape[0]}/{s.shape[0]}"
        )
    if c.shape[0] > PUFF_LIMIT:
        size = float(s.mean())
        return CloudLayout(default_cloud(size), np.full(5, size), DEFAULT_CLOUDS, True)
    offsets = c - c[middle_index(c.shape[0])]
    return CloudLayout(offsets, s.copy(), FILE_CLOUDS, False)


def puff_positions(
    position: FloatArray, offsets: FloatArray, out: np.ndarray | None = None
) -> np.ndarray:
    """``(m * p, 3)`` float32 world centres of every puff, cloud by cloud.

    position : (m, 3) middle puffs; offsets : (p, 3) puff offsets from the middle puff.
    ``out`` (``(m * p, 3)`` float32) is filled in place when given.
    """
    m, p = position.shape[0], offsets.shape[0]
    if out is None:
        out = np.empty((m * p, 3), dtype=np.float32)
    flat = out.reshape(m, p * 3)
    # (m, 3p) + (1, 3p): a wide inner axis is several times faster than broadcasting (m,1,3)+(1,p,3)
    np.add(
        np.tile(position.astype(np.float32), (1, p)),
        offsets.astype(np.float32).reshape(1, -1),
        out=flat,
    )
    return out


def blend_order(position: FloatArray, eye: FloatArray) -> IntArray:
    """``(m,)`` clouds ordered far to near from ``eye (3,)``, for back-to-front alpha blending
    (a full sort, ties by cloud index; :class:`dynfx.winds.instances.CloudOrder` keeps the same
    order from frame to frame for less)."""
    out: IntArray = far_to_near(position, eye).astype(np.int32)
    return out


def pack_puffs(
    position: FloatArray,
    offsets: FloatArray,
    sizes: FloatArray,
    eye: FloatArray,
    out: np.ndarray | None = None,
) -> np.ndarray:
    """Every puff as ``(x, y, z, size)`` float32 rows, clouds far to near, ready for an instance buffer.

    position : (m, 3) middle puffs; offsets : (p, 3) and sizes : (p,) one cloud's puffs; eye : (3,).
    Clouds are ordered back to front (:func:`blend_order`); a cloud's puffs keep the design's
    order, which blends correctly between clouds that do not interpenetrate and costs one sort of
    ``m`` keys instead of ``m * p``. ``out`` ``(m * p, 4)`` float32 is filled in place when given.
    One call; a frame loop keeps a :class:`~dynfx.winds.instances.CloudOrder` and a
    :class:`~dynfx.winds.instances.PuffInstances` instead (an incremental sort, nothing laid out
    twice).
    """
    puffs = PuffInstances.copies(offsets, sizes, position.shape[0])
    if out is None:
        out = np.empty((puffs.total, 4), dtype=np.float32)
    puffs.write(position, far_to_near(position, eye), out)
    return out
