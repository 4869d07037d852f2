"""``dynfx cloud puffs FILE``."""

from __future__ import annotations

import json

import numpy as np

from dynfx.cli import main
from dynfx.clouds import cloudfile as cf
from dynfx.clouds.distributions import Distribution


def test_puffs_json_matches_the_design(tmp_path, capsys):
    d = cf.CloudDesign(puff_count=100, scale=20.0).with_distribution(Distribution.NORMAL, 10)
    p = cf.save(d, tmp_path / "c.json")
    assert main(["cloud", "puffs", str(p)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["puff_count"] == 100 and doc["distribution"] == "normal"
    centres = np.array([q["center"] for q in doc["puffs"]])
    np.testing.assert_allclose(centres, d.puffs()[0], atol=1e-6)
    assert {q["size"] for q in doc["puffs"]} == {20.0}


def test_bad_file_exits_2_with_one_line(tmp_path, capsys):
    p = tmp_path / "c.json"
    p.write_text('{"format": "dynfx-cloud", "version": 1, "light": {"quadrant": 0}}')
    assert main(["cloud", "puffs", str(p)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "light.quadrant: expected a whole number 1..4, got 0" in err
    assert main(["cloud", "puffs", str(tmp_path / "none.json")]) == 2
    assert "no such cloud file" in capsys.readouterr().err


def test_cloudmodeler_refuses_a_missing_folder_without_a_window(tmp_path, capsys):
    assert main(["cloudmodeler", "-w", str(tmp_path / "no" / "c.json"), "--offscreen"]) == 2
    assert "folder" in capsys.readouterr().err
    assert main(["cloudmodeler", "-w", str(tmp_path), "--offscreen"]) == 2
    assert "is a folder" in capsys.readouterr().err


def test_cloud_needs_an_action(capsys):
    import pytest

    with pytest.raises(SystemExit) as exc:
        main(["cloud"])
    assert exc.value.code == 2
