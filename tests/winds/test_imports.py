"""The winds core needs only numpy and the standard library; xarray and Panda3D load only when used."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from dynfx.clouds import cloudfile
from dynfx.clouds.cloudfile import CloudDesign

PROBE = """
import sys
import dynfx.winds, dynfx.winds.cells, dynfx.winds.population, dynfx.winds.gridded
import dynfx.winds.convergence, dynfx.winds.trace, dynfx.winds.scenario, dynfx.winds.weather
heavy = sorted(m for m in ("xarray", "netCDF4", "cfgrib", "eccodes", "panda3d", "direct") if m in sys.modules)
print(",".join(heavy))
"""


def test_core_imports_no_renderer_and_no_xarray() -> None:
    r = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == ""


def test_a_headless_run_never_loads_panda3d(tmp_path: Path) -> None:
    cloud = cloudfile.save(CloudDesign(puff_count=3), tmp_path / "c.json")
    code = (
        "import sys\nfrom dynfx.cli import main\n"
        f"rc = main(['winds', '-r', {str(cloud)!r}, '--headless', '--duration', '1'])\n"
        "print('LOADED' if 'panda3d' in sys.modules else 'CLEAN', rc)\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "CLEAN 0"
