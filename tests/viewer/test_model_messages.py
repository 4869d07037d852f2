"""What loading a model tells the user: texture warnings name the texture as the model file does."""

from __future__ import annotations

from pathlib import Path

import pytest

from dynfx.viewer.model_messages import add_once, as_named, missing_texture


@pytest.mark.parametrize(
    "reported, named",
    [
        ("/work/models/C:/Work/Vehicles/tank.rgb", "C:/Work/Vehicles/tank.rgb"),
        ("/somewhere/d:\\textures\\skin.rgb", "d:\\textures\\skin.rgb"),
        ("/elsewhere/skin.png", "/elsewhere/skin.png"),
    ],
)
def test_a_missing_texture_is_named_as_the_file_names_it(reported: str, named: str) -> None:
    assert as_named(reported) == named


def test_the_working_directory_panda3d_adds_is_taken_off(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    assert as_named(f"{Path.cwd()}/maps/skin.png") == "maps/skin.png"


def test_each_warning_once() -> None:
    warnings: list[str] = []
    for _ in range(2):
        add_once(warnings, missing_texture("tank.FLT", "/x/C:/Work/tank.rgb"))
    assert warnings == ["tank.FLT: texture C:/Work/tank.rgb not found; drawing untextured"]
