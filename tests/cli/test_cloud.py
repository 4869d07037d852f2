"""``dynfx cloud puffs FILE`` (a designed cloud's puffs as JSON) and the hidden ``dynfx cloud
texture [PATH]`` (the generated puff texture as PNG)."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from dynfx.clouds import cloudfile as cf
from dynfx.clouds.distributions import Distribution
from dynfx.clouds.texture import puff_texture


def test_help_names_the_actions_and_hides_texture(help_of: Callable[..., str]) -> None:
    text = help_of("cloud")
    assert "puffs" in text and "texture" not in text
    assert "FILE" in help_of("cloud", "puffs")
    assert "PATH" in help_of("cloud", "texture")


def test_puffs_json_matches_the_design(tmp_path: Path, cli: Callable[..., Any]) -> None:
    d = cf.CloudDesign(puff_count=100, scale=20.0).with_distribution(Distribution.NORMAL, 10)
    p = cf.save(d, tmp_path / "c.json")
    r = cli("cloud", "puffs", str(p))
    assert r.returncode == 0 and r.stderr == ""
    doc = json.loads(r.stdout)
    assert doc["puff_count"] == 100 and doc["distribution"] == "normal"
    centres = np.array([q["center"] for q in doc["puffs"]])
    np.testing.assert_allclose(centres, d.puffs()[0], atol=1e-6)
    assert {q["size"] for q in doc["puffs"]} == {20.0}


def test_puffs_indent_pretty_prints(tmp_path: Path, cli: Callable[..., Any]) -> None:
    p = cf.save(cf.CloudDesign(puff_count=10), tmp_path / "c.json")
    r = cli("cloud", "puffs", str(p), "--indent", "2")
    assert r.returncode == 0 and r.stdout.startswith('{\n  "file"')
    assert json.loads(r.stdout)["puff_count"] == 10


def test_bad_file_exits_2_with_one_line(
    tmp_path: Path, cli: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    p = tmp_path / "c.json"
    p.write_text('{"format": "dynfx-cloud", "version": 1, "light": {"quadrant": 0}}')
    one_line_error(
        cli("cloud", "puffs", str(p)), "light.quadrant: expected a whole number 1..4, got 0"
    )
    one_line_error(cli("cloud", "puffs", str(tmp_path / "none.json")), "no such cloud file")


def test_cloud_needs_an_action(cli: Callable[..., Any], usage_error: Callable[..., str]) -> None:
    usage_error(cli("cloud"), "ACTION")
    usage_error(cli("cloud", "nonsense"), "invalid choice")


def test_texture_writes_a_png_that_decodes_to_the_puff_texture(
    tmp_path: Path, cli: Callable[..., Any]
) -> None:
    from PIL import Image

    out = tmp_path / "made" / "puff.png"  # a missing folder is made
    r = cli("cloud", "texture", str(out))
    assert r.returncode == 0 and r.stdout.strip() == str(out)
    img = np.asarray(Image.open(out))
    assert img.shape == (128, 128, 4)
    np.testing.assert_array_equal(img, puff_texture())


def test_texture_default_is_the_shipped_asset(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Without PATH it rewrites the asset the viewers load (the write is caught, not done), and the
    committed asset is exactly what it would write."""
    from PIL import Image

    import dynfx.clouds.texture
    from dynfx.cli import main
    from dynfx.viewer.puffs import ASSETS

    written: list[Path] = []
    monkeypatch.setattr(
        dynfx.clouds.texture, "write_png", lambda image, path: written.append(Path(path)) or path
    )
    assert main(["cloud", "texture"]) == 0
    assert written == [ASSETS / "puff.png"]
    assert capsys.readouterr().out.strip() == str(ASSETS / "puff.png")
    np.testing.assert_array_equal(np.asarray(Image.open(written[0])), puff_texture())


@pytest.mark.parametrize("where", ["folder", "under-a-file"])
def test_texture_to_a_path_it_cannot_write_is_one_line(
    where: str, tmp_path: Path, cli: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    (tmp_path / "f").write_text("x")
    path = tmp_path if where == "folder" else tmp_path / "f" / "puff.png"
    one_line_error(cli("cloud", "texture", str(path)), str(path))


def test_preset_writes_a_natural_cloud_that_puffs_reads(
    tmp_path: Path, cli: Callable[..., Any], help_of: Callable[..., str]
) -> None:
    text = help_of("cloud", "preset")
    assert "cumulus_humilis" in text and "fair_weather" in text
    out = tmp_path / "cu.json"
    r = cli("cloud", "preset", "cumulus_congestus", "-o", str(out), "--seed", "3")
    assert r.returncode == 0 and r.stdout.strip() == str(out)
    d = cf.load(out)
    assert d.distribution is Distribution.CUMULUS_CONGESTUS and d.seed == 3
    doc = json.loads(cli("cloud", "puffs", str(out)).stdout)
    assert doc["distribution"] == "cumulus_congestus" and doc["seed"] == 3
    assert len({q["size"] for q in doc["puffs"]}) > 10  # natural puffs vary in size


def test_preset_refusals(
    tmp_path: Path,
    cli: Callable[..., Any],
    one_line_error: Callable[..., str],
    usage_error: Callable[..., str],
) -> None:
    usage_error(cli("cloud", "preset", "cirrus", "-o", str(tmp_path / "c.json")), "invalid choice")
    one_line_error(cli("cloud", "preset", "stratocumulus", "-o", str(tmp_path)), "is a folder")
    one_line_error(
        cli("cloud", "preset", "stratocumulus", "-o", str(tmp_path / "no" / "c.json")),
        "does not exist",
    )
    one_line_error(
        cli("cloud", "preset", "stratocumulus", "-o", str(tmp_path / "c.json"), "--seed", "-2"),
        "--seed must be",
    )
