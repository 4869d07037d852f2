"""Egg, OpenFlight and OBJ sources as polygons: quads kept, the rest triangulated, textures found."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("panda3d")

from dynfx.errors import UserError  # noqa: E402
from dynfx.explosions.form import Binding, Primitive  # noqa: E402
from dynfx.viewer.egg_polygons import (  # noqa: E402
    polygon_geosets,
    read_egg,
    source_suffix,
)
from dynfx.viewer.model_messages import NOT_A_MODEL  # noqa: E402


def filename(path: Path) -> object:
    from panda3d.core import Filename

    return Filename.fromOsSpecific(str(path))


@pytest.mark.parametrize(
    "name, suffix",
    [("tank.FLT", ".flt"), ("box.egg.pz", ".egg"), ("m/ship.obj.gz", ".obj"), ("x.bam", ".bam")],
)
def test_source_suffix_sees_through_compression(name: str, suffix: str) -> None:
    assert source_suffix(name) == suffix


def test_polygons_group_by_texture_and_corner_count(tmp_path: Path) -> None:
    from PIL import Image

    Image.new("RGB", (2, 2), (0, 255, 0)).save(tmp_path / "skin.png")
    egg = tmp_path / "shapes.egg"
    egg.write_text(
        "<CoordinateSystem> { Z-up }\n"
        "<Texture> skin { skin.png }\n<Texture> gone { nowhere.png }\n"
        "<VertexPool> vp {\n"
        "<Vertex> 0 { 0 0 0 <UV> { 0 0 } } <Vertex> 1 { 1 0 0 <UV> { 1 0 } }\n"
        "<Vertex> 2 { 1 1 0 <UV> { 1 1 } } <Vertex> 3 { 0 1 0 <UV> { 0 1 } }\n"
        "<Vertex> 4 { 0 0 1 } <Vertex> 5 { 1 0 1 } <Vertex> 6 { 0 1 1 }\n}\n"
        "<Polygon> { <TRef> { skin } <VertexRef> { 0 1 2 3 <Ref> { vp } } }\n"
        "<Polygon> { <TRef> { gone } <VertexRef> { 0 1 2 <Ref> { vp } } }\n"
        "<Polygon> { <RGBA> { 1 0 0 1 } <VertexRef> { 4 5 6 <Ref> { vp } } }\n"
    )
    data, warnings = read_egg(filename(egg), str(egg))
    assert warnings == []
    geosets, counts, missing = polygon_geosets(data, tmp_path)
    assert counts == {"quads": 1, "triangles": 2}
    assert missing == {"nowhere.png"}
    by_kind = {(g.primitive, g.texture is not None): g for g in geosets}
    quad = by_kind[(Primitive.QUADS, True)]
    assert Path(str(quad.texture)).name == "skin.png"
    assert np.allclose(quad.coords, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    assert quad.texcoords is not None and np.allclose(quad.texcoords[2], [1, 1])
    # the untextured triangles (one whose texture is missing, one red) share a set
    tris = by_kind[(Primitive.TRIANGLES, False)]
    assert len(tris.coords) == 6
    assert tris.color_binding is Binding.PER_PRIMITIVE


def test_a_file_that_is_no_egg_is_one_clear_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.egg"
    bad.write_text("<Polygon> { this is not egg")
    with pytest.raises(UserError, match="Panda3D could not load it") as info:
        read_egg(filename(bad), "bad.egg")
    assert str(info.value) == f"bad.egg: {NOT_A_MODEL}"
