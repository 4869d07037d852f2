"""`dynfx winds` on the command line: headless runs, the trace file, and one-line errors (exit 2)."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from dynfx.cli import main
from dynfx.clouds import cloudfile
from dynfx.clouds.cloudfile import CloudDesign
from dynfx.winds.trace import TRACE_COLUMNS, read_trace

FIXTURES = Path(__file__).resolve().parents[1] / "data" / "winds"


@pytest.fixture
def big_cloud(tmp_path: Path) -> Path:
    return cloudfile.save(CloudDesign(puff_count=100, scale=30.0), tmp_path / "c100.json")


@pytest.fixture
def small_cloud(tmp_path: Path) -> Path:
    return cloudfile.save(CloudDesign(puff_count=30, scale=30.0), tmp_path / "c30.json")


def headless(cloud: Path, *extra: str) -> list[str]:
    return ["winds", "-r", str(cloud), "--headless", "--duration", "2", *extra]


def test_help(help_of: Callable[..., str]) -> None:
    text = help_of("winds")
    for flag in ("-r FILE", "--wind PATH", "--headless", "--duration", "--trace", "--at X Y Z"):
        assert flag in text, flag


def test_cloud_file_is_required(
    cli: Callable[..., object], usage_error: Callable[..., str]
) -> None:
    usage_error(cli("winds", "--headless"), "-r")


def test_headless_trace_has_the_contract_columns(
    big_cloud: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "t.csv"
    assert main(headless(big_cloud, "--dt", "0.5", "--trace", str(out))) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["clouds"] == 200 and summary["puffs_per_cloud"] == 5 and summary["default_cloud"]
    assert out.read_text().splitlines()[0] == ",".join(TRACE_COLUMNS)
    tr = read_trace(out)
    assert tr["step"].max() == 4 and len(tr["step"]) == 5 * 200
    assert np.allclose(np.unique(tr["time"]), [0.0, 0.5, 1.0, 1.5, 2.0])
    assert set(np.unique(tr["cell"]).tolist()) <= set(range(10))


def test_fifty_clouds_of_a_small_cloud(
    small_cloud: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(headless(small_cloud)) == 0
    s = json.loads(capsys.readouterr().out)
    assert (s["clouds"], s["puffs_per_cloud"], s["default_cloud"]) == (50, 30, False)


def test_seed_repeats_and_changes_the_run(small_cloud: Path, tmp_path: Path) -> None:
    runs = []
    for i, seed in enumerate((1, 1, 2)):
        p = tmp_path / f"s{i}.csv"
        assert main(headless(small_cloud, "--seed", str(seed), "--trace", str(p))) == 0
        runs.append(p.read_bytes())
    assert runs[0] == runs[1] and runs[0] != runs[2]


def test_gridded_wind_trace_reports_grid_cells(small_cloud: Path, tmp_path: Path) -> None:
    p = tmp_path / "g.csv"
    assert (
        main(headless(small_cloud, "--wind", str(FIXTURES / "small.grib2"), "--trace", str(p))) == 0
    )
    tr = read_trace(p)
    assert np.all(tr["cell"] >= 0)  # every cloud lies on the data's grid
    assert np.all(np.hypot(tr["vx"], tr["vy"]) > 0.5)


def run_cli(*argv: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "dynfx", *argv], capture_output=True, text=True, timeout=120
    )


@pytest.mark.parametrize(
    ("wind", "message"),
    [
        ("missing.nc", "does not exist"),
        ("text.nc", "is not NetCDF or GRIB"),
        ("nowind", "has no wind components"),
        ("small-scaled", "does not cover the world"),
    ],
)
def test_bad_weather_files_give_one_line_and_exit_2(
    small_cloud: Path, tmp_path: Path, wind: str, message: str
) -> None:
    extra: list[str] = []
    if wind == "text.nc":
        path = tmp_path / "text.nc"
        path.write_text("not a weather file\n")
    elif wind == "nowind":
        path = FIXTURES / "nowind.nc"
    elif wind == "small-scaled":
        path = FIXTURES / "small.nc"
        extra = ["--wind-scale", "3"]
    else:
        path = tmp_path / wind
    r = run_cli(*headless(small_cloud, "--wind", str(path), *extra))
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and str(path.name) in lines[0]
    assert "Traceback" not in r.stderr


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--headless"], "--duration"),
        (["--headless", "--duration", "1", "--trace", "out.txt"], "expected a .csv"),
        (["--headless", "--duration", "1", "--trace", "/no/such/dir/t.csv"], "does not exist"),
    ],
)
def test_bad_flags(
    small_cloud: Path, args: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["winds", "-r", str(small_cloud), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_bad_cloud_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "c.json"
    bad.write_text("{")
    assert main(["winds", "-r", str(bad), "--headless", "--duration", "1"]) == 2
    assert str(bad) in capsys.readouterr().err


def test_negative_dt_is_refused_by_the_parser(small_cloud: Path) -> None:
    r = run_cli("winds", "-r", str(small_cloud), "--headless", "--duration", "1", "--dt", "-1")
    assert r.returncode == 2 and "--dt" in r.stderr and "Traceback" not in r.stderr


def test_at_places_the_first_clouds(small_cloud: Path, tmp_path: Path) -> None:
    p = tmp_path / "at.csv"
    argv = headless(
        small_cloud, "--at", "100", "200", "1500", "--at", "9000", "9000", "2500", "--trace", str(p)
    )
    assert main(argv) == 0
    tr = read_trace(p)
    first = tr["step"] == 0
    xyz = np.column_stack([tr["x"], tr["y"], tr["z"]])[first]
    assert xyz[0].tolist() == [100.0, 200.0, 1500.0] and xyz[1].tolist() == [9000.0, 9000.0, 2500.0]
    assert tr["cell"][first][:2].tolist() == [0, 9]


def test_more_placed_clouds_than_the_world_holds(
    small_cloud: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = headless(small_cloud)
    for _ in range(51):
        argv += ["--at", "1", "1", "1000"]
    assert main(argv) == 2
    assert "--at" in capsys.readouterr().err
