"""``dynfx player``: a short headless run and its summary, and bad input as one line."""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import pytest

PLAYER = ["player", "--site", "1", "--host", "2", "--terrain-manager", "1:1", "--bind", "127.0.0.1:0",
          "--peer", "127.0.0.1:9", "--headless"]  # fmt: skip


def test_help(help_of: Callable[..., str]) -> None:
    text = help_of("player")
    for flag in ("--terrain-manager S:H", "--terrain-manager-addr", "--fire-interval",
                 "--auto-fire", "--max-missiles N", "--missile-speed", "--reconcile-interval",
                 "--headless", "--dump-matrix"):  # fmt: skip
        assert flag in text, flag


def test_headless_run_prints_its_summary(dynfx: Callable[..., Any]) -> None:
    r = dynfx(*PLAYER, "--duration", "0.3", "--auto-fire", "--max-missiles", "0")
    assert r.returncode == 0, r.stderr[-2000:]
    summary = json.loads(r.stdout.strip().splitlines()[-1])
    assert summary["role"] == "player" and summary["host"] == [1, 2]
    assert summary["missiles_fired"] == 0 and summary["records"] == 0
    assert summary["terrain_manager_addr"] is None  # no Reply ID heard: nobody to learn it from
    assert summary["stats"]["pdus_out"].get("request_id", 0) >= 1  # it asked to catch up


@pytest.mark.parametrize(
    ("args", "needles"),
    [
        (["--terrain-manager", "one"], ("--terrain-manager 'one'", "SITE:HOST")),
        (["--terrain-manager", "1:70000"], ("--terrain-manager", "0..65535")),
        (["--terrain-manager-addr", "x"], ("--terrain-manager-addr",)),
        (["--fire-interval", "0"], ("--fire-interval must be > 0",)),
        (["--reconcile-interval", "-1"], ("--reconcile-interval must be > 0",)),
        (["--missile-speed", "0"], ("--missile-speed must be > 0",)),
        (["--max-missiles", "-1"], ("--max-missiles must be >= 0",)),
        (["--host", "70000"], ("--host must be 0..65535",)),
        (["--duration", "-1"], ("--duration must be >= 0",)),
    ],
)
def test_bad_flags_are_one_line(
    args: list[str],
    needles: tuple[str, ...],
    cli: Callable[..., Any],
    one_line_error: Callable[..., str],
) -> None:
    one_line_error(cli(*PLAYER, *args), *needles)


def test_terrain_manager_is_required(
    cli: Callable[..., Any], usage_error: Callable[..., str]
) -> None:
    usage_error(cli("player", "--site", "1", "--host", "2", "--headless"), "--terrain-manager")
