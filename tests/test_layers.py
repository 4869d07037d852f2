"""The layers of docs/architecture.md, checked on the real imports of every module.

core (dis, clouds, winds, terrain, explosions, netsim, and any package not named below)
  < net < exercise < viewer < cli, with the base modules (errors, sansio) under everything.
A package imports only from its own layer or below, and no two packages import each other.
Imports inside functions and under ``TYPE_CHECKING`` count: a lazy import is still a dependency.
"""

from __future__ import annotations

import ast
from collections import defaultdict
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "dynfx"
BASE = {"errors", "sansio"}
UPPER = {"net": 1, "exercise": 2, "viewer": 3, "cli": 4, "__main__": 4}


def layer(package: str) -> int:
    """0 for the base modules, 1 for core, then net, exercise, viewer, cli."""
    if package in BASE:
        return 0
    return 1 + UPPER.get(package, 0)


def package_imports(root: Path) -> dict[tuple[str, str], set[str]]:
    """(importing package, imported package) -> the modules (paths under ``root``) that do it."""
    edges: dict[tuple[str, str], set[str]] = defaultdict(set)
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root)
        if rel.parts == ("__init__.py",):
            continue
        pkg = rel.parts[0] if len(rel.parts) > 1 else rel.stem
        here = ("dynfx", *rel.parts[:-1])  # the package a relative import starts from
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = here[: len(here) - (node.level - 1)] if node.level else ()
                module = ".".join(base + ((node.module,) if node.module else ()))
                # ``from dynfx import viewer`` imports the package it names
                names = (
                    [f"{module}.{a.name}" for a in node.names] if module == "dynfx" else [module]
                )
            for name in names:
                parts = name.split(".")
                if parts[0] == "dynfx" and len(parts) > 1 and parts[1] != pkg:
                    edges[(pkg, parts[1])].add(str(rel))
    return edges


def violations(root: Path) -> list[str]:
    """Every upward import and every pair of packages that import each other, as sentences."""
    edges = package_imports(root)
    out = []
    for (a, b), files in sorted(edges.items()):
        if layer(b) > layer(a):
            out.append(f"{a} (layer {layer(a)}) imports {b} (layer {layer(b)}): {sorted(files)}")
        elif (b, a) in edges and a < b:
            out.append(f"{a} and {b} import each other: {sorted(files)} / {sorted(edges[(b, a)])}")
    return out


def test_the_source_keeps_its_layers() -> None:
    problems = violations(SRC)
    assert not problems, "\n".join(problems)


def test_the_check_sees_every_package() -> None:
    edges = package_imports(SRC)
    packages = {a for a, _ in edges} | {b for _, b in edges}
    assert {"dis", "terrain", "net", "exercise", "viewer", "cli", "sansio"} <= packages
    assert ("terrain", "dis") in edges and ("cli", "viewer") in edges


def _tree(tmp: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        p = tmp / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
    return tmp


@pytest.mark.parametrize(
    ("files", "expected"),
    [
        # the three breaks this project once had, in miniature
        (
            {"net/options.py": "def f():\n    from dynfx.viewer.shell import run_tool\n"},
            "net (layer 2) imports viewer",
        ),
        (
            {"terrain/simnet.py": "from dynfx.net.faults import FaultSpec\n"},
            "terrain (layer 1) imports net",
        ),
        (
            {
                "exercise/host.py": "from dynfx.viewer import models\n",
                "viewer/battlefield.py": "from dynfx.exercise.host import ExerciseHost\n",
            },
            "exercise (layer 3) imports viewer",
        ),
        # two core packages that import each other, relatively
        (
            {"dis/a.py": "from ..terrain import matrix\n", "terrain/b.py": "import dynfx.dis.a\n"},
            "dis and terrain import each other",
        ),
        ({"errors.py": "from dynfx.dis import header\n"}, "errors (layer 0) imports dis"),
        ({"net/udp.py": "from dynfx import viewer\n"}, "net (layer 2) imports viewer"),
    ],
)
def test_a_bad_import_is_caught(tmp_path: Path, files: dict[str, str], expected: str) -> None:
    problems = violations(_tree(tmp_path, files))
    assert any(expected in p for p in problems), problems


def test_allowed_imports_pass(tmp_path: Path) -> None:
    root = _tree(
        tmp_path,
        {
            "cli/run.py": "from dynfx.viewer import shell\nfrom dynfx.dis import header\n",
            "viewer/shell.py": "from dynfx.exercise import host\nfrom dynfx.errors import UserError\n",
            "exercise/host.py": "from dynfx.net import pump\nfrom dynfx.netsim import faults\n",
            "terrain/matrix.py": "from dynfx.dis import header\nfrom dynfx.sansio import Addr\n",
        },
    )
    assert violations(root) == []


def talks_or_exits(tree: ast.AST) -> list[int]:
    """Lines that print, write to the standard streams, exit the process or raise SystemExit."""
    lines = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            call = ast.unparse(node.func)
            if call in ("print", "exit", "quit", "sys.exit", "os._exit", "os.abort") or (
                call.startswith(("sys.stdout.", "sys.stderr.")) and call.endswith("write")
            ):
                lines.append(node.lineno)
        elif isinstance(node, ast.Raise) and "SystemExit" in ast.unparse(node):
            lines.append(node.lineno)
    return lines


def test_only_cli_prints_and_exits() -> None:
    """Lower layers report through return values, events and exceptions; cli talks to people."""
    found = []
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC)
        if rel.parts[0] in ("cli", "__main__.py"):
            continue
        found += [f"{rel}:{n}" for n in talks_or_exits(ast.parse(path.read_text(), str(path)))]
    assert not found, found


@pytest.mark.parametrize(
    "line",
    [
        "print('done')",
        "sys.exit(2)",
        "os._exit(1)",
        "sys.stderr.write('error')",
        "sys.stdout.buffer.write(b'x')",
        "raise SystemExit(1)",
    ],
)
def test_the_talk_check_sees_each_way_out(line: str) -> None:
    assert talks_or_exits(ast.parse(f"def f():\n    {line}\n")) == [2]


def test_the_talk_check_lets_files_and_loggers_be() -> None:
    code = "def f(fh, log):\n    fh.write('x')\n    log.info('y')\n    return sys.exit\n"
    assert talks_or_exits(ast.parse(code)) == []
