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


def test_only_cli_prints_and_exits() -> None:
    """Lower layers report through return values, events and exceptions; cli talks to people."""
    found = []
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC)
        if rel.parts[0] in ("cli", "__main__.py"):
            continue
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Call):
                f = node.func
                if (isinstance(f, ast.Name) and f.id in ("print", "exit", "quit")) or (
                    isinstance(f, ast.Attribute)
                    and f.attr == "exit"
                    and isinstance(f.value, ast.Name)
                    and f.value.id in ("sys", "os")
                ):
                    found.append(f"{rel}:{node.lineno}")
            elif isinstance(node, ast.Raise) and "SystemExit" in ast.unparse(node):
                found.append(f"{rel}:{node.lineno}")
    assert not found, found
