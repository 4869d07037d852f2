"""``dynfx exercise``: its options and the refusals that come before any process starts.

The exercise itself (processes over loopback UDP, the view, the report) is run end to end by
tests/exercise/test_exercise.py; every test here stops at a bad flag, in well under a second.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("panda3d")  # the options include the viewer's


def test_help(help_of: Callable[..., str]) -> None:
    text = help_of("exercise")
    for flag in ("--players", "--duration S", "--settle S", "--late-join S", "--cloud-file FILE",
                 "--wind PATH", "--models MODEL", "--targets", "--fire-interval S", "--loss",
                 "--duplication", "--reorder", "--partition HOST:START:SECONDS",
                 "--kill-manager-at S", "--restart-player-at S", "--address-base", "--out",
                 "--no-view", "--offscreen"):  # fmt: skip
        assert flag in text, flag


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--targets", "-1"], ("--targets must be 0 or more", "-1")),
        (["--models", "{tmp}/missing.egg"], ("--models", "missing.egg", "does not exist")),
        (["--cloud-file", "{tmp}/missing.json"], ("--cloud-file", "missing.json")),
        (["--wind", "{tmp}/missing.nc"], ("--wind", "missing.nc", "does not exist")),
        (["--settle", "-1"], ("--settle must be >= 0",)),
        (["--late-join", "-1"], ("--late-join must be 0..38",)),
        (["--late-join", "38"], ("--late-join", "before the exercise ends")),
        (
            ["--duration", "10", "--settle", "2", "--late-join", "12"],
            ("--late-join must be 0..12",),
        ),
        (["--players", "0"], ("--players must be 1..32",)),
        (["--players", "33"], ("--players must be 1..32",)),
        (["--duration", "0"], ("--duration must be positive",)),
        (["--fire-interval", "0"], ("--fire-interval must be > 0",)),
        (["--address-base", "10.1.2.3"], ("127.0.0.0/8",)),
        (["--address-base", "nonsense"], ("--address-base must be an IPv4 address",)),
        (["--address-base", "127.0.0.250"], ("--address-base", "no room for 3 players")),
        (["--partition", "nobody:5:3"], ("--partition", "no host 'nobody'", "player-1")),
        (["--partition", "player-4:5:3"], ("--partition", "no host 'player-4'")),
        (["--partition", "view:5:0"], ("--partition", "SECONDS > 0")),
        (["--partition", "view:40:3"], ("--partition must be 0..38",)),
        (["--kill-manager-at", "0"], ("--kill-manager-at must be 0..38",)),
        (["--kill-manager-at", "38"], ("--kill-manager-at", "before the exercise settles")),
        (["--restart-player-at", "-2"], ("--restart-player-at must be 0..38",)),
        (["--out", "{tmp}/a-file"], ("--out", "is a file")),
        (["--out", "{tmp}/a-file/below"], ("--out", "cannot write there")),
    ],
)
def test_bad_flags_are_one_line_and_nothing_is_written(
    args: list[str],
    needles: tuple[str, ...],
    tmp_path: Path,
    cli: Callable[..., Any],
    one_line_error: Callable[..., str],
) -> None:
    (tmp_path / "a-file").write_text("x")
    out = tmp_path / "ex"
    argv = ["exercise", "--no-view", "--out", str(out), *(a.format(tmp=tmp_path) for a in args)]
    one_line_error(cli(*argv), *needles)
    assert not out.exists(), "a refused exercise writes nothing"


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--loss", "1"], "expected a fraction in [0, 1)"),
        (["--reorder", "lots"], "expected a fraction such as 0.3"),
        (["--transport", "carrier-pigeon"], "--transport"),
        (["--players", "three"], "--players"),
        (["--models"], "--models"),
        (["--partition", "view"], "expected HOST:START:SECONDS"),
        (["--partition", "view:soon:3"], "expected HOST:START:SECONDS"),
        (["--kill-manager-at", "soon"], "--kill-manager-at"),
    ],
)
def test_malformed_flags_are_usage_errors(
    args: list[str],
    needle: str,
    tmp_path: Path,
    cli: Callable[..., Any],
    usage_error: Callable[..., str],
) -> None:
    usage_error(cli("exercise", "--no-view", "--out", str(tmp_path / "ex"), *args), needle)


def test_a_bad_cloud_file_is_one_line(
    tmp_path: Path,
    cli: Callable[..., Any],
    one_line_error: Callable[..., str],
    loopback: Callable[[int], str],
) -> None:
    bad = tmp_path / "cloud.json"
    bad.write_text("{")
    # the view's clouds are loaded before any process starts (--offscreen: no window either)
    r = cli("exercise", "--offscreen", "--out", str(tmp_path / "ex"), "--cloud-file", str(bad),
            "--address-base", loopback(3))  # fmt: skip
    one_line_error(r, str(bad))


def test_as_a_process_bad_flags_are_one_line_and_exit_2(
    tmp_path: Path, one_line_error: Callable[..., str]
) -> None:
    r = subprocess.run(
        [sys.executable, "-m", "dynfx", "exercise", "--no-view", "--out", str(tmp_path / "x"),
         "--cloud-file", str(tmp_path / "missing.json")],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    one_line_error(r, "--cloud-file")
