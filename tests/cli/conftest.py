"""What the command-line tests share: running ``dynfx`` in-process or as a process, and the checks
on what a person sees (exit status, one clear line on stderr, no traceback)."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import pytest

from dynfx.cli import main


@dataclass(frozen=True)
class Result:
    returncode: int
    stdout: str
    stderr: str


class Ran(Protocol):
    returncode: int
    stdout: str
    stderr: str


@pytest.fixture
def cli(capsys: pytest.CaptureFixture[str]) -> Callable[..., Result]:
    """``cli("cloud", "puffs", PATH)``: ``dynfx.cli.main`` in this process; argparse's exits too."""

    def run(*argv: str) -> Result:
        capsys.readouterr()
        try:
            rc = main(list(argv))
        except SystemExit as exc:
            rc = exc.code if isinstance(exc.code, int) else 1
        out = capsys.readouterr()
        return Result(rc, out.out, out.err)

    return run


@pytest.fixture
def dynfx() -> Callable[..., subprocess.CompletedProcess[str]]:
    """``dynfx(*args, timeout=60)``: ``python -m dynfx ARGS`` as its own process."""

    def run(*args: str, timeout: float = 60) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-m", "dynfx", *args], capture_output=True, text=True, timeout=timeout
        )

    return run


@pytest.fixture
def help_of(cli: Callable[..., Result]) -> Callable[..., str]:
    """``help_of("winds")``: the subcommand's --help text (exit status 0, nothing on stderr)."""

    def get(*command: str) -> str:
        r = cli(*command, "--help")
        assert r.returncode == 0 and r.stderr == "", r
        assert r.stdout.startswith(f"usage: dynfx {' '.join(command)}"), r.stdout[:200]
        return r.stdout

    return get


def _check_error(r: Ran, needles: tuple[str, ...], usage: bool) -> str:
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert "Traceback" not in r.stderr, r.stderr
    lines = r.stderr.strip().splitlines()
    if usage:  # argparse: the usage, then one line "dynfx CMD: error: ..."
        assert lines[0].startswith("usage: dynfx"), r.stderr
    else:  # a UserError: exactly one line
        assert len(lines) == 1, r.stderr
    line = lines[-1]
    assert line.startswith("dynfx") and ": error: " in line, line
    for n in needles:
        assert n in line, (n, line)
    return line


@pytest.fixture
def one_line_error() -> Callable[..., str]:
    """``one_line_error(result, *needles)``: exit 2 and one line on stderr naming every needle."""

    def check(r: Ran, *needles: str) -> str:
        return _check_error(r, needles, usage=False)

    return check


@pytest.fixture
def usage_error() -> Callable[..., str]:
    """``usage_error(result, *needles)``: argparse's refusal, exit 2, the needles in its error line."""

    def check(r: Ran, *needles: str) -> str:
        return _check_error(r, needles, usage=True)

    return check


def loopback_base(k: int) -> str:
    """A 127.x.y.10 address distinct per test (``k``) and per process (parallel runs); the third
    byte stays clear of tests/exercise's addresses."""
    return f"127.{100 + (os.getpid() % 100)}.{200 + k}.10"


@pytest.fixture
def loopback() -> Callable[[int], str]:
    return loopback_base
