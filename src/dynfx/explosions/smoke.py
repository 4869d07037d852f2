"""Smoke and dust of a detonation, and a missile's smoke trail: grey puffs that rise, grow and
fade, drifting in the wind.

- :data:`SMOKE_COLUMN`: a burning wreck's smoke, born for 14 s over the wreck, hot (buoyant) at
  first, then carried by the wind; black-grey puffs that lighten and fade as they spread;
- :data:`SMOKE_BURST`: the fireball's own smoke, dark puffs rising with its heat as it cools;
- :data:`DUST_CLOUD`: the dust the blast raises from the ground about the target, thrown outwards
  along the ground, settling in a few seconds;
- :data:`DUST_PLUME`: a ground detonation's soil and dust thrown upwards in a cone, falling back
  as it spreads;
- :data:`TRAIL`: the smoke a missile's motor leaves behind it, white-grey.

The winds of :mod:`dynfx.winds` are the clouds' winds; near the ground a puff feels less of them
(:data:`dynfx.explosions.particles.WIND_HEIGHT_M`).
"""

from __future__ import annotations

from dynfx.explosions.particles import PuffKind, Ramp

#: 60 puffs over 14 s, each 7-10 s: about 40 alive at once at most (the pool), gone after 24 s
SMOKE_COLUMN = PuffKind(
    name="smoke",
    count=60,
    emit=(0.15, 14.0),
    life=(7.0, 10.0),
    source_radius=1.2,
    speed=(0.5, 2.0),
    direction="up",
    cone=0.3,
    drag=0.6,
    buoyancy=4.0,
    buoyancy_time=5.0,
    wind_share=1.0,
    radius0=(2.0, 2.8),
    radius1=(5.5, 9.0),
    growth_time=5.0,
    colour=Ramp(
        (0.0, 0.25, 1.0),
        ((0.28, 0.27, 0.26), (0.42, 0.415, 0.41), (0.62, 0.62, 0.62)),
    ),
    colour_jitter=0.15,
    alpha=0.85,
    fade_in=0.02,
    fade_out=0.45,
)

#: the fireball's smoke: 12 dark puffs born as it cools (0.3-0.9 s), rising with its heat
SMOKE_BURST = PuffKind(
    name="burst",
    count=12,
    emit=(0.3, 0.9),
    life=(5.0, 8.0),
    source_radius=2.0,
    speed=(2.0, 6.0),
    direction="up",
    cone=0.6,
    drag=0.8,
    buoyancy=7.0,
    buoyancy_time=1.5,
    wind_share=1.0,
    radius0=(1.8, 2.6),
    radius1=(5.0, 8.0),
    growth_time=2.0,
    colour=Ramp(
        (0.0, 0.3, 1.0),
        ((0.16, 0.14, 0.12), (0.32, 0.31, 0.3), (0.56, 0.56, 0.56)),
    ),
    colour_jitter=0.12,
    alpha=0.85,
    fade_in=0.03,
    fade_out=0.4,
)

#: 14 puffs in the first 0.15 s, thrown outwards along the ground, gone after 6 s
DUST_CLOUD = PuffKind(
    name="dust",
    count=14,
    emit=(0.0, 0.15),
    life=(3.5, 6.0),
    source_radius=1.5,
    flat_source=True,
    speed=(6.0, 12.0),
    direction="ring",
    drag=1.2,
    buoyancy=0.8,
    buoyancy_time=2.0,
    wind_share=1.0,
    radius0=(1.0, 1.6),
    radius1=(3.5, 5.5),
    growth_time=1.5,
    colour=Ramp((0.0, 1.0), ((0.52, 0.46, 0.37), (0.64, 0.59, 0.5))),
    colour_jitter=0.08,
    alpha=0.7,
    fade_in=0.05,
    fade_out=0.3,
)

#: a ground detonation's plume: 30 puffs thrown up in the first 0.1 s, gone after 6.5 s
DUST_PLUME = PuffKind(
    name="plume",
    count=30,
    emit=(0.0, 0.1),
    life=(3.5, 6.5),
    source_radius=0.8,
    speed=(8.0, 20.0),
    direction="up",
    cone=0.45,
    drag=0.9,
    gravity=6.0,
    wind_share=1.0,
    radius0=(1.0, 1.6),
    radius1=(3.5, 6.0),
    growth_time=1.2,
    colour=Ramp(
        (0.0, 0.5, 1.0),
        ((0.3, 0.25, 0.19), (0.45, 0.39, 0.31), (0.58, 0.53, 0.45)),
    ),
    colour_jitter=0.1,
    alpha=0.85,
    fade_in=0.03,
    fade_out=0.35,
)

#: metres of a missile's path between two puffs of its trail
TRAIL_SPACING_M = 1.6
#: a missile's trail: each puff lives 0.9-1.4 s, so at 300 m/s at most 264 per missile
TRAIL = PuffKind(
    name="trail",
    count=1,  # a trail's puffs are born along its missile's path while it flies
    emit=(0.0, 0.0),
    life=(0.9, 1.4),
    source_radius=0.3,
    speed=(0.0, 1.0),
    direction="ball",
    drag=0.8,
    buoyancy=0.3,
    wind_share=1.0,
    radius0=(1.2, 1.6),
    radius1=(4.0, 6.0),
    growth_time=0.6,
    colour=Ramp((0.0, 1.0), ((0.92, 0.91, 0.89), (0.8, 0.8, 0.8))),
    colour_jitter=0.05,
    alpha=0.55,
    fade_in=0.01,
    fade_out=0.25,
)

__all__ = ["DUST_CLOUD", "DUST_PLUME", "SMOKE_BURST", "SMOKE_COLUMN", "TRAIL", "TRAIL_SPACING_M"]
