"""``dynfx explodable MODEL --json``: what the explodable conversion found and made."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest

pytest.importorskip("panda3d")


def explodable(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "dynfx", "explodable", *args],
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_help(help_of: Callable[..., str]) -> None:
    text = help_of("explodable")
    assert "MODEL" in text and "--json" in text and "--triangles" in text


def test_teapot_report_from_panda3d_geometry() -> None:
    out = explodable("teapot", "--json", "--triangles")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)  # stdout is the JSON alone: loader chatter stays off it
    assert doc["source"] == "panda3d-geometry"
    assert doc["primitives_before"] == {"triangles": 288, "tristrips": 70}
    assert doc["triangles_after"] == doc["fragments"] > 358
    assert doc["quads_after"] == 0
    assert doc["color_bindings"] == {"overall": 4}
    assert doc["normal_binding_after"] == "per_primitive"
    assert doc["texcoords_kept"] is False


def test_teapot_report_keeps_its_quads() -> None:
    out = explodable("teapot", "--json")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["source"] == "source-polygons"
    assert doc["primitives_before"] == {"quads": 1104, "triangles": 48}
    assert doc["quads_after"] > 800
    # the same surface as Panda3D's triangles: quads count twice
    assert doc["triangles_after"] + 2 * doc["quads_after"] == 2256


def test_teapot_text_report() -> None:
    out = explodable("teapot")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == "teapot: 1104 quads, 48 triangles"
    assert lines[1].startswith("  -> ") and "quads" in lines[1] and "degenerate dropped" in lines[1]
    assert lines[2].startswith("  colours: ")


def test_tank_report_and_texture_warning(shared_data: Path) -> None:
    tank = str(shared_data / "models" / "tank.FLT")
    out = explodable(tank, "--json", "--triangles")
    assert out.returncode == 0
    doc = json.loads(out.stdout)
    assert doc["triangles_after"] == 2495 and doc["texcoords_kept"] is True
    assert doc["color_bindings"] == {"overall": 3}
    assert "warning" in out.stderr and "2s19_ru_desert.tga" in out.stderr
    out = explodable(tank, "--json")
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc["primitives_before"] == {"polygons": 108, "quads": 617, "triangles": 232}
    assert doc["quads_after"] > 500
    assert "2s19_ru_desert.tga not found" in out.stderr


def test_mesh_primitive_modes_report(shared_data: Path) -> None:
    out = explodable(str(shared_data / "models" / "MeshPrimitiveModes.gltf"), "--json")
    assert out.returncode == 0
    doc = json.loads(out.stdout)
    assert doc["primitives_before"]["tristrips"] == 1 and doc["primitives_before"]["trifans"] == 1
    assert doc["triangles_after"] == 16


def test_missing_and_broken_models_exit_2(
    tmp_path: Path, one_line_error: Callable[..., str]
) -> None:
    out = explodable(str(tmp_path / "none.flt"), "--json")
    one_line_error(out, "none.flt", "not found")
    assert out.stdout == ""
    bad = tmp_path / "bad.bam"
    bad.write_bytes(b"\x00garbage")
    one_line_error(explodable(str(bad), "--json"), "bad.bam", "could not load")


def test_model_is_required(cli: Callable[..., object], usage_error: Callable[..., str]) -> None:
    usage_error(cli("explodable", "--json"), "MODEL")
