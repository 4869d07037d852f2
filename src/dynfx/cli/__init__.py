"""The `dynfx` command: one entry point, one module per subcommand.

Each subcommand module defines ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``.
Only this layer prints for users and exits; a :class:`dynfx.errors.UserError` becomes one line on
stderr and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence
from types import ModuleType

from dynfx.errors import UserError

# subcommand -> module under dynfx.cli (modules are imported lazily so `dynfx pdu` never loads Panda3D)
COMMANDS: dict[str, str] = {
    "cloudmodeler": "cloudmodeler",
    "winds": "winds",
    "terrain-manager": "terrain_manager",
    "player": "player",
    "blowup": "blowup",
    "exercise": "exercise",
    "pdu": "pdu",
    "cloud": "cloud",
    "terrain": "terrain",
    "explodable": "explodable",
    "exercise-host": "exercise_host",
    "relay": "relay",
    "view": "view",
}
#: internal processes: they run, but neither the help listing nor an error message names them
HIDDEN = frozenset({"exercise-host", "relay"})


def _load(name: str) -> ModuleType | None:
    try:
        return importlib.import_module(f"dynfx.cli.{COMMANDS[name]}")
    except ModuleNotFoundError as exc:
        if exc.name == f"dynfx.cli.{COMMANDS[name]}":
            return None
        raise


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="dynfx",
        description="Real-time dynamic effects for networked DIS training simulators.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        if only is not None and name != only:
            sub.add_parser(name, add_help=False)
            continue
        module = _load(name)
        if module is None:
            sub.add_parser(name, help="(not built yet)")
            continue
        text = getattr(module, "HELP", None)
        if name in HIDDEN:  # argparse lists only the choices given a help text
            p = sub.add_parser(name, description=text)
        else:
            p = sub.add_parser(name, help=text, description=text)
        module.add_arguments(p)
        p.set_defaults(_module=module)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args_list = list(sys.argv[1:] if argv is None else argv)
    # Build only the requested subcommand's parser: its import cost stays its own.
    first = next((a for a in args_list if not a.startswith("-")), None)
    only = first if first in COMMANDS else None
    parser = build_parser(only)
    if first is not None and only is None:  # argparse's own message would list the hidden ones
        visible = ", ".join(c for c in COMMANDS if c not in HIDDEN)
        parser.error(f"unknown command {first!r} (choose from {visible})")
    args = parser.parse_args(args_list)
    module = getattr(args, "_module", None)
    if module is None:
        if args.command in COMMANDS:
            print(f"dynfx: '{args.command}' is not built yet", file=sys.stderr)
            return 2
        parser.print_help()
        return 2
    try:
        return int(module.run(args) or 0)
    except UserError as exc:
        print(f"dynfx {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":
    sys.exit(main())
