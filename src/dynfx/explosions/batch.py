"""Many explosions in one set of arrays: :class:`ExplosionBatch` steps any number of physical
explosions (:mod:`dynfx.explosions.physical`) together on the global step grid.

Each explosion's fragments come out bit for bit as if it had been stepped alone with
:func:`dynfx.explosions.physical.step`: both run :func:`dynfx.explosions.flight.step_fragments`,
whose arithmetic is element-wise. The batch's arrays are stepped in place: a run of moving
fragments as views, scattered ones gathered into reused work arrays (while every fragment
flies, no array of their size is allocated per step). Explosions on a :class:`~dynfx.explosions.physical.Terrain`
keep it: each fragment carries its explosion's level frame, and fragments over different ground
(a plane, or another height field) are stepped in separate calls of the same kernel.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from dynfx.explosions.flight import FlightWork, TerrainView, contiguous, step_fragments
from dynfx.explosions.physical import (
    FragmentState,
    PhysicalParams,
    advance,
    step,
    step_index,
)
from dynfx.terrain.heightfield import HeightField

F64 = NDArray[np.float64]


@dataclass(frozen=True)
class BatchPose:
    """Centres (n, 3) and orientations (n, 4) of one explosion in a batch."""

    centres: F64
    orientations: F64


class ExplosionBatch:
    """Many explosions' fragments in one set of arrays, stepped together on the global step grid.

    The exercise and the harness run any number of explosions at once; stepping them as one set
    of arrays costs one pass of numpy calls per internal step instead of one per explosion. Each
    explosion's fragments come out bit for bit as if it had been stepped alone (the step is
    element-wise), and an explosion added before its detonation time waits for it.
    """

    def __init__(self, params: PhysicalParams | None = None) -> None:
        self.params = params or PhysicalParams()
        self.global_step: int | None = None
        self._slices: list[slice] = []
        self._meta: list[FragmentState] = []
        n0 = np.zeros((0, 3))
        self.centres, self.velocities, self.spins, self.normals = n0, n0, n0, n0
        self.spin_steps, self.orientations = np.zeros((0, 4)), np.zeros((0, 4))
        self.resting = np.zeros(0, dtype=bool)
        self.free = np.zeros(0, dtype=bool)
        self.ground = np.zeros(0)
        self.start = np.zeros(0, dtype=np.int64)
        # the height fields fragments fall on, and per fragment: which (-1: the plane ``ground``)
        # and its explosion's level frame (origin, heading's cosine and sine)
        self.fields: list[HeightField] = []
        self.field_of = np.zeros(0, dtype=np.int64)
        self.frames = np.zeros((5, 0))
        self._work = FlightWork()

    def __len__(self) -> int:
        return len(self._meta)

    @property
    def num_fragments(self) -> int:
        return len(self.centres)

    @property
    def num_moving(self) -> int:
        return int((~self.resting).sum())

    def add(self, state: FragmentState) -> int:
        """Add one explosion; returns its handle for :meth:`state`."""
        if state.step_hz != self.params.step_hz:
            raise ValueError(
                f"state made at {state.step_hz} steps/s, batch runs {self.params.step_hz}"
            )
        at = state.start_step + state.step
        if self.global_step is None:
            self.global_step = at
        while state.step > 0 and at < self.global_step:  # catch up alone
            state = step(self.params, state)
            at += 1
        if state.step > 0 and at > self.global_step:
            self.advance_steps(at - self.global_step)
        if state.step == 0 and state.start_step < self.global_step:
            state = advance(self.params, state, self.global_step - state.start_step)
        n0 = len(self.centres)
        self._slices.append(slice(n0, n0 + len(state.centres)))
        self._meta.append(state)
        cat = np.concatenate

        def columns(a: F64, b: F64) -> F64:  # each column contiguous: the step's order
            return np.asfortranarray(cat([a, b]))

        self.centres = columns(self.centres, state.centres)
        self.velocities = columns(self.velocities, state.velocities)
        self.spins = columns(self.spins, state.spins)
        self.spin_steps = columns(self.spin_steps, state.spin_steps)
        self.orientations = columns(self.orientations, state.orientations)
        self.normals = columns(self.normals, state.normals)
        self.resting = cat([self.resting, state.resting])
        self.free = cat([self.free, state.free])
        m = len(state.centres)
        self.ground = cat([self.ground, np.full(m, state.ground_z)])
        self.start = cat([self.start, np.full(m, state.start_step, np.int64)])
        which, frame = -1, [0.0, 0.0, 0.0, 1.0, 0.0]
        if state.terrain is not None:
            view = state.terrain.view()
            f = view.field
            which = next((i for i, g in enumerate(self.fields) if g is f), len(self.fields))
            if which == len(self.fields):
                self.fields.append(f)
            frame = [float(a) for a in (view.ox, view.oy, view.oz, view.c, view.s)]
        self.field_of = cat([self.field_of, np.full(m, which, np.int64)])
        self.frames = cat([self.frames, np.repeat(np.array(frame)[:, None], m, axis=1)], axis=1)
        return len(self._meta) - 1

    def advance_to(self, t: float) -> None:
        """Take every internal step due by simulation time ``t``."""
        if self.global_step is None:
            return
        self.advance_steps(step_index(t, self.params.step_hz) - self.global_step)

    def advance_steps(self, steps: int) -> None:
        """Take ``steps`` internal steps, every fragment's arrays written in place."""
        for _ in range(max(0, steps)):
            assert self.global_step is not None
            g = self.global_step + 1
            sel = self._moving(g)
            if isinstance(sel, slice) or sel.size:
                if not self.fields:
                    self._step(sel, g, self.ground[sel])
                else:
                    self._step_on_fields(sel, g)
            self.global_step = g

    def _moving(self, g: int) -> slice | NDArray[np.intp]:
        """The fragments that move in the step to global step ``g``: started and not at rest
        (a slice when they are one run, as when every fragment flies)."""
        if len(self.start) and int(self.start.max()) < g and not self.resting.any():
            return slice(0, len(self.start))
        return contiguous(np.flatnonzero(~self.resting & (self.start < g)))

    def _step_on_fields(self, sel: slice | NDArray[np.intp], g: int) -> None:
        """The moving fragments ``sel``, grouped by their ground (the plane, or a height field)."""
        idx = np.arange(len(self.start))[sel] if isinstance(sel, slice) else sel
        which = self.field_of[idx]
        for k in np.unique(which):
            sub = idx[which == k]
            if k < 0:
                self._step(contiguous(sub), g, self.ground[sub])
            else:
                ox, oy, oz, c, s = self.frames[:, sub]
                view = TerrainView(self.fields[int(k)], ox, oy, oz, c, s)
                self._step(contiguous(sub), g, view)

    def _step(self, sel: slice | NDArray[np.intp], g: int, ground: F64 | TerrainView) -> None:
        """One internal step (to global step ``g``) of the moving fragments ``sel``."""
        p = self.params
        lifetime = p.lifetime * p.step_hz
        start = self.start[sel]
        expired: NDArray[np.bool_] | bool = False
        if g - int(start.min()) >= lifetime:  # someone's lifetime ends: who
            expired = (g - start) >= lifetime
        step_fragments(p, self, sel, ground, expired, self._work)

    def state(self, handle: int) -> FragmentState:
        """One explosion's state now (copies)."""
        sl, meta = self._slices[handle], self._meta[handle]
        assert self.global_step is not None
        return replace(
            meta,
            step=max(0, self.global_step - meta.start_step),
            centres=self.centres[sl].copy(),
            velocities=self.velocities[sl].copy(),
            spins=self.spins[sl].copy(),
            spin_steps=self.spin_steps[sl].copy(),
            orientations=self.orientations[sl].copy(),
            resting=self.resting[sl].copy(),
        )

    def pose(self, handle: int) -> BatchPose:
        """One explosion's centres and orientations as views (no copies; valid until the next
        step or add): what a renderer needs every frame."""
        sl = self._slices[handle]
        return BatchPose(self.centres[sl], self.orientations[sl])

    def settled(self, handle: int) -> bool:
        return bool(self.resting[self._slices[handle]].all())


__all__ = ["BatchPose", "ExplosionBatch"]
