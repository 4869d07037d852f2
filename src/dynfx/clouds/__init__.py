"""Clouds built from puffs (thesis IV.A-C): puff geometry, distributions, the cloud file, the stratus
layer and the layered atmosphere. numpy and the standard library only.

- :mod:`dynfx.clouds.puff`: the puff (classic three-octagon form and sprite form), material and light.
- :mod:`dynfx.clouds.distributions`: row, uniform, normal and symmetrical-normal puff placement.
- :mod:`dynfx.clouds.natural`: natural clouds built from those (cumulus, stratocumulus, a
  fair-weather field), their shading and normals, shape statistics.
- :mod:`dynfx.clouds.presets`: the natural-cloud presets (cumulus humilis, cumulus congestus,
  stratocumulus, fair weather) as cloud designs.
- :mod:`dynfx.clouds.cloudfile`: :class:`CloudDesign`, the versioned cloud file (``load`` / ``save``).
- :mod:`dynfx.clouds.atmosphere`: the layered atmosphere, ``visibility(altitude)`` and the stratus layer.
- :mod:`dynfx.clouds.modeler`: the Cloud Modeler's key sequences, state and undo (no renderer).
- :mod:`dynfx.clouds.texture`: the generated puff texture and a tiny PNG writer.
"""
