"""``dynfx cloudmodeler -w FILE``: its options, a short offscreen run that writes FILE, and the
refusals that come before any window opens."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from dynfx.clouds import cloudfile as cf

pytest.importorskip("panda3d")


def test_help(help_of: Callable[..., str]) -> None:
    text = help_of("cloudmodeler")
    for flag in ("-w FILE", "--new", "--eye", "--panel", "--cloud-resolution", "--offscreen"):
        assert flag in text, flag


@pytest.mark.gl
def test_offscreen_run_writes_the_cloud_file(tmp_path: Path, dynfx: Callable[..., Any]) -> None:
    path = tmp_path / "c.json"
    r = dynfx("cloudmodeler", "-w", str(path), "--offscreen", "--size", "160x120",
              "--frames", "3", "--keys", "c f8 w")  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert cf.load(path).puff_count == 100


def test_refuses_a_missing_folder_without_a_window(
    tmp_path: Path, cli: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    one_line_error(
        cli("cloudmodeler", "-w", str(tmp_path / "no" / "c.json"), "--offscreen"), "folder"
    )
    one_line_error(cli("cloudmodeler", "-w", str(tmp_path), "--offscreen"), "is a folder")


def test_refuses_a_corrupt_file_unless_new(
    tmp_path: Path, cli: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    p = tmp_path / "c.json"
    p.write_text("{")
    one_line_error(cli("cloudmodeler", "-w", str(p), "--offscreen"), "--new")
    assert p.read_text() == "{"


def test_refuses_a_resolution_out_of_range(
    tmp_path: Path, cli: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    argv = ("cloudmodeler", "-w", str(tmp_path / "c.json"), "--offscreen")
    one_line_error(cli(*argv, "--cloud-resolution", "2"), "--cloud-resolution must be 0.05..1")


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--eye", "1,2"], "X,Y,Z[,HEADING,PITCH]"),
        (["--eye", "a,b,c"], "X,Y,Z,HEADING,PITCH numbers"),
        (["--panel", "maybe"], "--panel"),
    ],
)
def test_bad_options_are_usage_errors(
    args: list[str],
    needle: str,
    tmp_path: Path,
    cli: Callable[..., Any],
    usage_error: Callable[..., str],
) -> None:
    usage_error(cli("cloudmodeler", "-w", str(tmp_path / "c.json"), *args), needle)


def test_write_is_required(cli: Callable[..., Any], usage_error: Callable[..., str]) -> None:
    usage_error(cli("cloudmodeler", "--offscreen"), "-w")


@pytest.mark.gl
def test_preset_starts_from_a_natural_cloud_that_w_writes(
    tmp_path: Path, dynfx: Callable[..., Any], help_of: Callable[..., str]
) -> None:
    assert "--preset" in help_of("cloudmodeler")
    path = cf.save(cf.CloudDesign(puff_count=3), tmp_path / "c.json")
    r = dynfx("cloudmodeler", "-w", str(path), "--preset", "stratocumulus", "--seed", "2",
              "--offscreen", "--size", "160x120", "--frames", "3", "--keys", "w")  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    d = cf.load(path)
    assert d.distribution.value == "stratocumulus" and d.seed == 2 and d.puff_count == 200


def test_a_bad_preset_or_seed_is_refused_before_a_window(
    tmp_path: Path,
    cli: Callable[..., Any],
    one_line_error: Callable[..., str],
    usage_error: Callable[..., str],
) -> None:
    w = str(tmp_path / "c.json")
    usage_error(cli("cloudmodeler", "-w", w, "--preset", "cirrus", "--offscreen"), "invalid choice")
    one_line_error(
        cli("cloudmodeler", "-w", w, "--preset", "fair_weather", "--seed", "-1", "--offscreen"),
        "--seed must be",
    )
