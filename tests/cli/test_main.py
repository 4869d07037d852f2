"""``dynfx`` itself: the subcommand table, the help listing, hidden commands, exit statuses."""

from __future__ import annotations

import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from dynfx.cli import COMMANDS, HIDDEN, main

VISIBLE = [c for c in COMMANDS if c not in HIDDEN]


def test_no_command_prints_help_and_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().out


def test_every_contract_command_is_registered() -> None:
    for name in ["cloudmodeler", "winds", "terrain-manager", "player", "blowup", "exercise",
                 "pdu", "cloud", "terrain", "explodable", *HIDDEN]:  # fmt: skip
        assert name in COMMANDS


def test_entry_point_runs_as_module() -> None:
    r = subprocess.run([sys.executable, "-m", "dynfx", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "dynfx" in r.stdout


def test_help_lists_every_command_but_the_hidden_ones(cli: Callable[..., Any]) -> None:
    r = cli("--help")
    assert r.returncode == 0
    listed = set(re.findall(r"^ {4}(\S+)", r.stdout, flags=re.M))
    assert listed == set(VISIBLE)
    for name in HIDDEN:
        assert name not in r.stdout


@pytest.mark.parametrize("name", sorted(HIDDEN))
def test_hidden_commands_still_run(name: str, help_of: Callable[..., str]) -> None:
    assert "--" in help_of(name)


def test_an_unknown_command_is_a_usage_error(
    cli: Callable[..., Any], usage_error: Callable[..., str]
) -> None:
    err = usage_error(cli("nonsense"), "unknown command 'nonsense'", "cloudmodeler")
    for name in HIDDEN:
        assert name not in err


def test_the_hidden_commands_are_exactly_the_internal_processes() -> None:
    assert sorted(HIDDEN) == ["exercise-host", "relay"]
    assert all(name in COMMANDS for name in HIDDEN)


def test_every_command_has_its_own_test_file() -> None:
    here = Path(__file__).resolve().parent
    for name in COMMANDS:
        assert (here / f"test_{name.replace('-', '_')}.py").is_file(), name
