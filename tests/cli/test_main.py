import subprocess
import sys

from dynfx.cli import COMMANDS, main


def test_no_command_prints_help_and_exits_2(capsys):
    assert main([]) == 2
    assert "COMMAND" in capsys.readouterr().out


def test_every_contract_command_is_registered():
    for name in ["cloudmodeler", "winds", "terrain-manager", "player", "blowup", "exercise",
                 "pdu", "cloud", "terrain", "explodable"]:
        assert name in COMMANDS


def test_entry_point_runs_as_module():
    r = subprocess.run([sys.executable, "-m", "dynfx", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "dynfx" in r.stdout
