"""Targets of the exercise: where they stand, which entity each is, and the default target model.

The default model is generated here (numpy-free, stdlib only) as a small Panda3D egg file — a tracked
vehicle of boxes: hull, tracks, turret and gun, about 100 triangles — so the exercise runs without any
third-party model. ``--models`` replaces it with any model the viewer can load (OpenFlight, glTF …).
"""

from __future__ import annotations

import random
from dataclasses import dataclass
from pathlib import Path

#: (name, centre xyz, half extents xyz, RGBA) in metres; +y is the gun's direction.
_BOXES: tuple[
    tuple[str, tuple[float, float, float], tuple[float, float, float], tuple[float, ...]], ...
] = (
    ("hull", (0.0, 0.0, 1.1), (1.7, 3.4, 0.55), (0.36, 0.40, 0.22, 1.0)),
    ("track_left", (-1.85, 0.0, 0.5), (0.45, 3.6, 0.5), (0.15, 0.15, 0.13, 1.0)),
    ("track_right", (1.85, 0.0, 0.5), (0.45, 3.6, 0.5), (0.15, 0.15, 0.13, 1.0)),
    ("turret", (0.0, -0.4, 2.05), (1.2, 1.5, 0.4), (0.42, 0.45, 0.26, 1.0)),
    ("gun", (0.0, 2.6, 2.1), (0.12, 1.9, 0.12), (0.20, 0.21, 0.16, 1.0)),
)

_FACES = (  # corner indices of a box's 8 corners, counter-clockwise seen from outside
    (0, 1, 3, 2),  # -x
    (4, 6, 7, 5),  # +x
    (0, 4, 5, 1),  # -y
    (2, 3, 7, 6),  # +y
    (0, 2, 6, 4),  # -z
    (1, 5, 7, 3),  # +z
)


def target_egg() -> str:
    """The default target model as egg text (Z-up, metres)."""
    lines = ["<CoordinateSystem> { Z-up }", "<Group> target {"]
    for name, (cx, cy, cz), (hx, hy, hz), rgba in _BOXES:
        corners = [
            (cx + sx * hx, cy + sy * hy, cz + sz * hz)
            for sx in (-1, 1)
            for sy in (-1, 1)
            for sz in (-1, 1)
        ]
        lines.append(f"  <VertexPool> {name}_v {{")
        for i, (x, y, z) in enumerate(corners):
            lines.append(f"    <Vertex> {i} {{ {x:.3f} {y:.3f} {z:.3f} }}")
        lines.append("  }")
        lines.append(f"  <Group> {name} {{")
        r, g, b, a = rgba
        for face in _FACES:
            refs = " ".join(str(i) for i in face)
            lines.append(
                f"    <Polygon> {{ <RGBA> {{ {r} {g} {b} {a} }} "
                f"<VertexRef> {{ {refs} <Ref> {{ {name}_v }} }} }}"
            )
        lines.append("  }")
    lines.append("}")
    return "\n".join(lines) + "\n"


def write_target_model(path: Path) -> Path:
    """Write the default target model to ``path`` (an ``.egg`` file)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(target_egg())
    return path


@dataclass(frozen=True)
class Target:
    """A target vehicle: a DIS entity at a fixed place on the terrain, and the model that explodes."""

    entity: tuple[int, int, int]  # site, application, entity
    position: tuple[float, float, float]  # local terrain metres (east, north, up)
    heading_deg: float
    model: str

    def to_json(self) -> dict[str, object]:
        return {
            "entity": list(self.entity),
            "position": list(self.position),
            "heading_deg": self.heading_deg,
            "model": self.model,
        }

    @classmethod
    def from_json(cls, d: dict[str, object]) -> Target:
        e = d["entity"]
        p = d["position"]
        assert isinstance(e, list) and isinstance(p, list)
        return cls(
            entity=(int(e[0]), int(e[1]), int(e[2])),
            position=(float(p[0]), float(p[1]), float(p[2])),
            heading_deg=float(str(d["heading_deg"])),
            model=str(d["model"]),
        )


def place_targets(
    count: int, models: list[str], seed: int, site: int, centre: tuple[float, float], spread: float
) -> list[Target]:
    """``count`` targets around ``centre`` (seeded), cycling through ``models``."""
    rng = random.Random(seed * 7919 + 17)
    out = []
    for i in range(count):
        x = centre[0] + rng.uniform(-spread, spread)
        y = centre[1] + rng.uniform(-spread, spread)
        out.append(
            Target(
                entity=(site, 100, i + 1),
                position=(round(x, 2), round(y, 2), 0.0),
                heading_deg=round(rng.uniform(0.0, 360.0), 1),
                model=models[i % len(models)],
            )
        )
    return out
