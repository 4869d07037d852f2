"""``dynfx blowup -p X Y Z -f MODEL ...``: its options, one shot that hits, and the refusals.

What the explosions look like and how fragments move is tests/viewer/test_blowup.py's subject."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("panda3d")


def test_help(help_of: Callable[..., str]) -> None:
    text = help_of("blowup")
    for flag in ("-p X Y Z", "-f MODEL", "--motion {physical,thesis}", "--triangles",
                 "--dump-fragments PATH.npz", "--offscreen", "--keys"):  # fmt: skip
        assert flag in text, flag


@pytest.mark.gl
def test_a_shot_at_the_model_in_front_hits_and_explodes_it(
    tmp_path: Path, dynfx: Callable[..., Any]
) -> None:
    dump = tmp_path / "frags" / "d.npz"  # its folder is made
    r = dynfx("blowup", "-p", "0", "12", "-1.5", "-f", "teapot", "--offscreen",
              "--size", "160x120", "--frames", "4", "--keys", "s",
              "--dump-fragments", str(dump))  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    assert [line for line in r.stdout.splitlines() if line.startswith("blowup: ")] == [
        "blowup: hit teapot at (0.00, 10.12, 0.00) range 10.1 m t=0.000s"
    ]
    d = np.load(dump)
    assert d["exploded"].tolist() == [True]


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["-p", "0", "10", "0", "-f", "{tmp}/none.flt"], ("none.flt", "model file not found")),
        (["-p", "0", "10", "0"], ("-f MODEL is required",)),
        (["-p", "0", "10", "0", "-p", "1", "1", "1", "-f", "teapot"],
         ("come in pairs", "2 positions and 1 models")),
        (["-f", "teapot"], ("come in pairs", "0 positions")),
    ],
)  # fmt: skip
def test_bad_input_is_one_line_and_exit_2(
    args: list[str],
    needles: tuple[str, ...],
    tmp_path: Path,
    cli: Callable[..., Any],
    one_line_error: Callable[..., str],
) -> None:
    argv = [a.format(tmp=tmp_path) for a in args]
    one_line_error(cli("blowup", *argv, "--offscreen", "--frames", "1"), *needles)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["-p", "0", "10", "-f", "teapot"], "-p"),
        (["-p", "0", "10", "0", "-f", "teapot", "--motion", "magic"], "--motion"),
        (["-p", "0", "10", "0", "-f", "teapot", "--size", "big"], "--size"),
    ],
)
def test_malformed_options_are_usage_errors(
    args: list[str], needle: str, cli: Callable[..., Any], usage_error: Callable[..., str]
) -> None:
    usage_error(cli("blowup", *args, "--offscreen", "--frames", "1"), needle)
