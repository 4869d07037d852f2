"""dynfx.winds: wind fields and clouds drifting through them (thesis IV.D).

- :mod:`dynfx.winds.field`: the :class:`WindField` interface (``wind_at(xyz, t)``, ``cell_at(xyz)``)
  and the :class:`World` bounds.
- :mod:`dynfx.winds.cells`: the thesis's ten cells (the default field).
- :mod:`dynfx.winds.gridded`: gridded components, linear in t, z, y, x (numpy only).
- :mod:`dynfx.winds.weather`: NetCDF/GRIB files through xarray (imported only when used).
- :mod:`dynfx.winds.convergence`: vertical motion from horizontal convergence.
- :mod:`dynfx.winds.population`: cloud population state and the pure ``step(params, state, dt)``.
- :mod:`dynfx.winds.instances`: the clouds ordered far to near frame after frame, and their puffs
  written into an instance buffer.
- :mod:`dynfx.winds.scratch`: work arrays kept between frames (the step's temporaries).
- :mod:`dynfx.winds.trace`: headless runs and the trace CSV.
"""

from dynfx.winds.cells import CellField
from dynfx.winds.convergence import Convergence
from dynfx.winds.field import WindField, World
from dynfx.winds.population import (
    CloudLayout,
    CloudState,
    MotionParams,
    initial_state,
    layout_for,
    step,
)

__all__ = [
    "CellField",
    "CloudLayout",
    "CloudState",
    "Convergence",
    "MotionParams",
    "WindField",
    "World",
    "initial_state",
    "layout_for",
    "step",
]
