"""What loading a model tells the user: the one-line warnings (a texture that is not found draws
untextured) and the error a file that is no model gives."""

from __future__ import annotations

import re
from pathlib import Path

NOT_A_MODEL = (
    "Panda3D could not load it as a model (expected OpenFlight .flt, egg, bam, glTF or OBJ)"
)

_DRIVE = re.compile(r"[A-Za-z]:[/\\]")


def as_named(name: str) -> str:
    """A missing texture's name as the model file names it: Panda3D reports it joined to a search
    directory (the working directory, or a path relative to where the model was converted)."""
    drive = _DRIVE.search(name)
    if drive is not None:  # a Windows path such as C:/Work/...: everything before it was added
        return name[drive.start() :]
    cwd = str(Path.cwd()) + "/"
    return name[len(cwd) :] if name.startswith(cwd) else name


def missing_texture(model: str, name: str) -> str:
    """The warning for texture ``name`` (as Panda3D reported it) of ``model``."""
    return f"{model}: texture {as_named(name)} not found; drawing untextured"


def add_once(warnings: list[str], warning: str) -> None:
    """Append ``warning`` unless it is already there."""
    if warning not in warnings:
        warnings.append(warning)
