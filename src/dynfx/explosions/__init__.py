"""Explosions (thesis chapter VI): any drawable model, converted once to the explodable form, blown
apart by one of two motion models.

- :mod:`dynfx.explosions.form` -- :func:`convert` geo-sets (the thesis's pfGeoSets as arrays) to an
  :class:`ExplodableForm`: independent polygons, one normal each, colours and texture coordinates kept;
- :mod:`dynfx.explosions.thesis` -- the thesis's motion (Eq. 6.1, 10 degrees per call, Cromer-Euler,
  150 calls);
- :mod:`dynfx.explosions.physical` -- the default: blast impulse by scaled distance, bonding,
  quadratic drag, gravity, ground contact and rest; fixed internal step; seeded from the detonation's
  DIS event ID, so every host shows the same fragments;
- :mod:`dynfx.explosions.flight` -- the physical motion's step, written into the fragments' arrays
  in place (the same bits as on fresh arrays);
- :mod:`dynfx.explosions.batch` -- :class:`~dynfx.explosions.batch.ExplosionBatch`: many physical
  explosions stepped as one set of arrays, each bit for bit as if alone;
- :mod:`dynfx.explosions.geometry` -- points through matrices, polygon centres and normals, ear
  clipping, each giving the same bits on every CPU;
- :mod:`dynfx.explosions.pose` -- fragment vertices from centres and orientations;
- :mod:`dynfx.explosions.gltf` -- a small glTF reader that keeps strips and fans.

numpy and the standard library only.
"""

from dynfx.explosions.form import (
    Binding,
    ConversionReport,
    ExplodableForm,
    GeoSet,
    PolygonSet,
    Primitive,
    convert,
    convert_geoset,
)
from dynfx.explosions.physical import (
    EventId,
    FragmentState,
    PhysicalParams,
    advance,
    advance_to,
    detonate,
    rubble,
    step,
)
from dynfx.explosions.pose import Pose, all_vertices, fragment_normals, fragment_vertices
from dynfx.explosions.thesis import ThesisParams, ThesisState, thesis_start, thesis_step

__all__ = [
    "Binding",
    "ConversionReport",
    "EventId",
    "ExplodableForm",
    "FragmentState",
    "GeoSet",
    "PhysicalParams",
    "PolygonSet",
    "Pose",
    "Primitive",
    "ThesisParams",
    "ThesisState",
    "advance",
    "advance_to",
    "all_vertices",
    "convert",
    "convert_geoset",
    "detonate",
    "fragment_normals",
    "fragment_vertices",
    "rubble",
    "step",
    "thesis_start",
    "thesis_step",
]
