"""The fire of a detonation: a flash and a short fireball of emissive puffs.

A fireball is hot gas that grows, rises and cools: its puffs are thrown outwards from the point of
impact, stopped by the air within a few metres (drag 6/s), lifted by their heat, and their colour
follows the gas's temperature down the black-body colours, white-yellow (about 2500 K) through
orange to dark red (under 1000 K) in about a second, while they turn from emissive to dark and
transparent. The flash is the first tenth of a second: three large white puffs.

Sizes are for the exercise's default charge (:class:`~dynfx.explosions.physical.PhysicalParams`,
5 kg TNT): a fireball's radius grows as the charge's cube root (:func:`scaled`).
"""

from __future__ import annotations

from dataclasses import replace

from dynfx.explosions.particles import PuffKind, Ramp

#: white-yellow -> yellow -> orange -> red -> dark red, over the fraction of a puff's life
FIRE_COLOURS = Ramp(
    (0.0, 0.12, 0.35, 0.65, 1.0),
    (
        (1.0, 0.97, 0.82),
        (1.0, 0.84, 0.42),
        (1.0, 0.52, 0.13),
        (0.72, 0.2, 0.05),
        (0.28, 0.06, 0.03),
    ),
)
#: emissive while hot, lit (dark) as it cools
FIRE_GLOW = Ramp((0.0, 0.55, 1.0), ((1.0,), (0.9,), (0.3,)))

#: the first tenth of a second
FLASH = PuffKind(
    name="flash",
    count=3,
    emit=(0.0, 0.02),
    life=(0.12, 0.2),
    source_radius=0.8,
    radius0=(2.2, 3.0),
    radius1=(3.2, 4.0),
    growth_time=0.05,
    colour=Ramp((0.0, 1.0), ((1.0, 1.0, 0.95), (1.0, 0.9, 0.6))),
    alpha=0.9,
    fade_in=0.02,
    fade_out=0.3,
    glow=Ramp((0.0,), ((1.0,),)),
    additive=0.8,
    wind_share=0.0,
    drag=0.0,
)

#: the fireball: 28 puffs, all born in the first 0.1 s, each gone within 1.25 s
FIREBALL = PuffKind(
    name="fireball",
    count=28,
    emit=(0.0, 0.1),
    life=(0.8, 1.25),
    source_radius=0.7,
    speed=(10.0, 24.0),
    direction="ball",
    drag=6.0,
    buoyancy=9.0,
    buoyancy_time=0.6,
    wind_share=0.3,
    radius0=(0.5, 0.9),
    radius1=(2.0, 3.0),
    growth_time=0.25,
    colour=FIRE_COLOURS,
    colour_jitter=0.06,
    colour_spread=0.12,
    alpha=0.95,
    fade_in=0.02,
    fade_out=0.55,
    glow=FIRE_GLOW,
    additive=0.35,
)


def scaled(kind: PuffKind, s: float) -> PuffKind:
    """``kind`` with every length and speed times ``s`` (times kept): a fireball for a charge
    ``s**3`` times the default's."""
    return replace(
        kind,
        source_radius=kind.source_radius * s,
        speed=(kind.speed[0] * s, kind.speed[1] * s),
        buoyancy=kind.buoyancy * s,
        gravity=kind.gravity * s,
        radius0=(kind.radius0[0] * s, kind.radius0[1] * s),
        radius1=(kind.radius1[0] * s, kind.radius1[1] * s),
    )


__all__ = ["FIREBALL", "FIRE_COLOURS", "FIRE_GLOW", "FLASH", "scaled"]
