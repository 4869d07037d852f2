"""Cloud presets: natural clouds ready to load (``dynfx cloud preset NAME``, the modeler's ``p`` keys).

Each preset is a :class:`~dynfx.clouds.cloudfile.CloudDesign` of one of the natural kinds of
:mod:`dynfx.clouds.natural` with a material and light that suit it (bright sunlit tops, a grey
base): a cloud file like any other, which the modeler changes and writes and the wind world and
the exercise read. ``seed`` picks another cloud of the same kind.

============================ ===== ====== =======================================================
preset                       puffs scale  built from
============================ ===== ====== =======================================================
``cumulus_humilis``          55    50 m   the normal distribution in X and Y, 1.75 columns a
                                          standard deviation: wide, flat-based, a low dome
``cumulus_congestus``        150   75 m   the same at 1.5 columns a standard deviation, rows
                                          less squashed: as tall as it is wide
``stratocumulus``            200   60 m   a uniform sheet (1 row, depth 5) under 4 rolls of the
                                          normal distribution (rows = rolls, depth 5)
``fair_weather``             300   55 m   ten cumulus (humilis, mediocris, a congestus now and
                                          then) of varied size, bases on one level
============================ ===== ====== =======================================================
"""

from __future__ import annotations

from dataclasses import replace

from dynfx.clouds.cloudfile import CloudDesign
from dynfx.clouds.distributions import Distribution
from dynfx.clouds.puff import Light, Material
from dynfx.errors import UserError

# a cumulus's material: the sun side near white, the shadowed base a bluish grey
NATURAL_MATERIAL = Material(
    ambient=(0.75, 0.77, 0.82), diffuse=(0.9, 0.88, 0.82), alpha=0.7, bottom_shade=0.72
)
# the sky's light is strong and bluish: a light-model ambient above the thesis's 0.3
NATURAL_LIGHT = Light(
    sun_ambient=(0.2, 0.2, 0.2),
    sun_color=(1.0, 0.98, 0.9),
    quadrant=3,
    model_ambient=(0.45, 0.47, 0.52),
)

PRESETS: dict[str, CloudDesign] = {
    "cumulus_humilis": CloudDesign(
        puff_count=55,
        scale=50.0,
        distribution=Distribution.CUMULUS_HUMILIS,
        material=NATURAL_MATERIAL,
        light=NATURAL_LIGHT,
    ),
    "cumulus_congestus": CloudDesign(
        puff_count=150,
        scale=75.0,
        distribution=Distribution.CUMULUS_CONGESTUS,
        material=replace(NATURAL_MATERIAL, alpha=0.85, bottom_shade=0.62),
        light=NATURAL_LIGHT,
    ),
    "stratocumulus": CloudDesign(
        puff_count=200,
        scale=60.0,
        distribution=Distribution.STRATOCUMULUS,
        rows=4,
        depth=5,
        material=replace(NATURAL_MATERIAL, ambient=(0.7, 0.72, 0.77), bottom_shade=0.75),
        light=NATURAL_LIGHT,
    ),
    "fair_weather": CloudDesign(
        puff_count=300,
        scale=55.0,
        distribution=Distribution.FAIR_WEATHER,
        material=NATURAL_MATERIAL,
        light=NATURAL_LIGHT,
    ),
}
NAMES: tuple[str, ...] = tuple(PRESETS)
#: one line on each, for help texts
SUMMARY: dict[str, str] = {
    "cumulus_humilis": "fair-weather cumulus: wide, flat base, low dome",
    "cumulus_congestus": "towering cumulus: as tall as it is wide",
    "stratocumulus": "a wavy sheet of rolls with an even base",
    "fair_weather": "a patch of sky: ten cumulus of varied size, bases on one level",
}


def preset(name: str, seed: int = 0) -> CloudDesign:
    """The preset ``name`` (one of :data:`NAMES`; ``-`` may stand for ``_``), cloud ``seed``."""
    key = name.strip().lower().replace("-", "_").replace(" ", "_")
    if key not in PRESETS:
        raise UserError(f"no cloud preset {name!r} (choose one of {', '.join(NAMES)})")
    return replace(PRESETS[key], seed=int(seed))


def fair_weather_field(seed: int = 0) -> CloudDesign:
    """The exercise's sky when no cloud file is given: the fair-weather field, seeded (its
    :meth:`~dynfx.clouds.cloudfile.CloudDesign.field_clouds` are 50 varied cumulus)."""
    return preset("fair_weather", seed)


__all__ = ["NAMES", "PRESETS", "SUMMARY", "fair_weather_field", "preset"]
