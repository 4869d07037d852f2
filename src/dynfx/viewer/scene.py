"""Small scene-graph helpers more than one tool uses."""

from __future__ import annotations

from typing import Any


def flat_background(node: Any, sort: int) -> None:
    """Ground cards and grid lines: drawn first (bin ``background``, ``sort``), unlit, unfogged,
    never in the depth buffer, so nothing z-fights with them from kilometres up and everything
    above the ground draws over them. Fixed-function fog is computed per vertex: on cards
    kilometres wide it would grey the whole ground out, so the ground stays clear."""
    node.setLightOff(1)
    node.setShaderOff(1)
    node.setFogOff(2)
    node.setTwoSided(True)
    node.setBin("background", sort)
    node.setDepthWrite(False)
    node.setDepthTest(False)
