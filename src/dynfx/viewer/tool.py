"""What a graphical tool is to the viewer shell: a :class:`Tool` subclass, called once per frame
phase by :class:`dynfx.viewer.shell.ViewerApp`.

Drawing never changes simulation state: tools copy their arrays to the scene in :meth:`Tool.sync`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:  # pragma: no cover - typing only
    from dynfx.viewer.shell import ViewerApp


class Tool:
    """A graphical tool. Override what you need; every method has a harmless default."""

    title: str = "dynfx"
    stats_key: str = "f1"

    def setup(self, app: ViewerApp) -> None:
        """Build the scene under ``app.render`` / ``app.aspect2d``."""

    def on_key(self, key: str) -> None:
        """A key press, by Panda3D's name (``a``, ``+``, ``f1``, ``escape``, ``mouse1``, ``mouse1-up``)."""

    def network(self, now: float) -> None:
        """Phase 1: move datagrams in and out."""

    def simulate(self, t: float, dt: float) -> None:
        """Phase 3: advance the simulation by ``dt`` to time ``t``."""

    def sync(self) -> None:
        """Phase 4: copy state arrays to scene nodes / GPU buffers."""

    def hud_lines(self) -> list[str]:
        """Parameter lines shown at all times (top left)."""
        return []

    def counts(self) -> dict[str, int]:
        """Object and triangle counts for the statistics overlay."""
        return {}

    def on_exit(self) -> None:
        """Called once when the run ends (after the screenshot)."""
