"""dynfx.dis is a core package: numpy and the standard library only; dpkt and pymap3d load only
when a capture is read or geodesy is used."""

from __future__ import annotations

import subprocess
import sys


def test_core_imports_stay_light() -> None:
    code = (
        "import sys, dynfx.dis, dynfx.dis.batch, dynfx.dis.batch_state, dynfx.dis.deadreckon, "
        "dynfx.dis.geodesy, dynfx.dis.pcap, dynfx.dis.jsonio, dynfx.dis.paging, dynfx.dis.seq, "
        "dynfx.dis.timestamp, dynfx.cli.pdu\n"
        "bad = sorted(m for m in ('dpkt', 'pymap3d', 'panda3d', 'direct', 'xarray', 'matplotlib') if m in sys.modules)\n"
        "print(','.join(bad))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_plain_decode_does_not_even_import_numpy() -> None:
    code = "import sys, dynfx.dis; dynfx.dis.decode_datagram(b''); print('numpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
