"""The shared viewer options: argparse in, validated ViewerOptions out, bad values name their flag."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from dynfx.errors import UserError
from dynfx.viewer.options import ViewerOptions, add_viewer_arguments, options_from_args, parse_size


def parse(*argv: str) -> ViewerOptions:
    parser = argparse.ArgumentParser()
    add_viewer_arguments(parser)
    return options_from_args(parser.parse_args(list(argv)))


def test_defaults() -> None:
    assert parse() == ViewerOptions()
    assert not ViewerOptions().measures


def test_every_option_reaches_the_options(tmp_path: Path) -> None:
    o = parse(
        "--offscreen",
        "--frames",
        "7",
        "--screenshot",
        str(tmp_path / "s.png"),
        "--keys",
        "c f8  u",
        "--stats",
        str(tmp_path / "s.json"),
        "--frame-rate",
        "20",
        "--size",
        "320X240",
    )
    assert o == ViewerOptions(
        offscreen=True,
        frames=7,
        screenshot=tmp_path / "s.png",
        keys=("c", "f8", "u"),
        stats=tmp_path / "s.json",
        frame_rate=20.0,
        size=(320, 240),
    )
    assert o.measures, "--stats keeps timings: every frame is finished"


def test_finish_frames_measures_too() -> None:
    assert ViewerOptions(finish_frames=True).measures


@pytest.mark.parametrize("text", ["320", "axb", "1x2x3", ""])
def test_bad_size_is_an_argparse_error(text: str) -> None:
    with pytest.raises(argparse.ArgumentTypeError, match="WxH"):
        parse_size(text)


@pytest.mark.parametrize(
    "kwargs, flag",
    [
        ({"frames": 0}, "--frames"),
        ({"frame_rate": 0.0}, "--frame-rate"),
        ({"size": (4, 4)}, "--size"),
        ({"size": (16, 9000)}, "--size"),
    ],
)
def test_bad_options_name_the_flag(kwargs: dict[str, object], flag: str) -> None:
    with pytest.raises(UserError, match=flag):
        ViewerOptions(**kwargs)  # type: ignore[arg-type]
