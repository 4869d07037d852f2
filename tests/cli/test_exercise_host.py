"""``dynfx exercise-host PLAN --index I --summary PATH`` (hidden): one player of ``dynfx exercise``,
run as the orchestrator runs it, and the refusals a bad plan gets."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

from dynfx.dis import Decoded, decode_datagram
from dynfx.exercise.plan import ExercisePlan

pytest.importorskip("panda3d")  # the host loads its target models through the viewer


def test_help(help_of: Callable[..., str]) -> None:
    text = help_of("exercise-host")
    assert "plan" in text and "--index" in text and "--summary" in text


def test_runs_until_sigterm_then_writes_its_summary(
    tmp_path: Path, loopback: Callable[[int], str]
) -> None:
    plan = ExercisePlan(players=1, duration_s=5.0, address_base=loopback(1))
    path = plan.save(tmp_path / "plan.json")
    summary = tmp_path / "player-1.json"
    # stand in for the terrain manager: the player's first Request ID says its loop is running
    tm = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    tm.bind(plan.terrain_manager)
    tm.settimeout(60.0)
    proc = subprocess.Popen(
        [sys.executable, "-m", "dynfx", "exercise-host", str(path), "--index", "0",
         "--summary", str(summary)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        data, src = tm.recvfrom(65535)
        assert src == plan.player(0)
        kinds = [type(d.pdu).__name__ for d in decode_datagram(data) if isinstance(d, Decoded)]
        assert "RequestId" in kinds, kinds
        assert proc.poll() is None
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
        tm.close()
    assert proc.returncode == 0 and "Traceback" not in err, err[-2000:]
    doc = json.loads(summary.read_text())
    assert doc["name"] == "player-1" and doc["role"] == "player" and doc["late"] is True
    assert doc["address"] == "{}:{}".format(*plan.player(0))
    assert doc["host"] == [1, 2] and doc["explosions"] == 0
    assert doc["stats"]["pdus_out"]["request_id"] >= 1


def test_a_missing_plan_is_one_line(
    tmp_path: Path, cli: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    missing = tmp_path / "plan.json"
    r = cli("exercise-host", str(missing), "--index", "0", "--summary", str(tmp_path / "s.json"))
    one_line_error(r, str(missing), "not a dynfx exercise plan")


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("{", "not a dynfx exercise plan"),
        ('{"players": 0}', "--players must be 1..32"),
        ('{"colour": "red"}', "colour"),
        ('{"targets": [{"entity": [1]}]}', "not a dynfx exercise plan"),
    ],
)
def test_a_bad_plan_is_one_line_naming_the_file(
    text: str,
    needle: str,
    tmp_path: Path,
    cli: Callable[..., Any],
    one_line_error: Callable[..., str],
) -> None:
    plan = tmp_path / "plan.json"
    plan.write_text(text)
    r = cli("exercise-host", str(plan), "--index", "0", "--summary", str(tmp_path / "s.json"))
    one_line_error(r, str(plan), needle)


def test_index_and_summary_are_checked_before_it_starts(
    tmp_path: Path, cli: Callable[..., Any], one_line_error: Callable[..., str]
) -> None:
    plan = str(ExercisePlan(players=2).save(tmp_path / "plan.json"))
    summary = str(tmp_path / "s.json")
    one_line_error(
        cli("exercise-host", plan, "--index", "2", "--summary", summary), "--index", "0..1"
    )
    one_line_error(cli("exercise-host", plan, "--index", "-1", "--summary", summary), "--index")
    one_line_error(
        cli("exercise-host", plan, "--index", "0", "--summary", str(tmp_path / "no" / "s.json")),
        "--summary",
        "does not exist",
    )


def test_index_and_summary_are_required(
    tmp_path: Path, cli: Callable[..., Any], usage_error: Callable[..., str]
) -> None:
    usage_error(cli("exercise-host", str(tmp_path / "plan.json")), "--index")
    usage_error(cli("exercise-host"), "plan")
