"""Targets of the exercise: where they stand, which entity each is, and the default target model.

On a height field a target stands on the ground, tilted to the slope under it: its pose is its
position, its heading and Panda3D's pitch and roll (``setHpr(heading, pitch, roll)``, pitch about
the model's +x after its roll about +y) that turn the model's up onto the ground's normal
(:func:`stand_on`).

The default model is generated here (numpy-free, stdlib only) as a small Panda3D egg file — a tracked
vehicle of boxes: hull, tracks, turret and gun, about 100 triangles — so the exercise runs without any
third-party model. ``--models`` replaces it with any model the viewer can load (OpenFlight, glTF …).
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the module itself stays stdlib-only
    from dynfx.terrain.heightfield import HeightField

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

PLATE_M = 1.0  # edge of the plates each face is cut into


def _face_grid(
    corner: tuple[float, float, float], u: tuple[float, float, float], v: tuple[float, float, float]
) -> list[list[tuple[float, float, float]]]:
    """A box face from ``corner`` spanned by edge vectors ``u`` and ``v``, cut into about 1 m
    quads: an explosion tears a vehicle into plates, not into whole sides."""
    lu = math.sqrt(sum(c * c for c in u))
    lv = math.sqrt(sum(c * c for c in v))
    nu, nv = max(1, math.ceil(lu / PLATE_M)), max(1, math.ceil(lv / PLATE_M))

    def at(i: int, j: int) -> tuple[float, float, float]:
        a, b = i / nu, j / nv
        return (
            corner[0] + a * u[0] + b * v[0],
            corner[1] + a * u[1] + b * v[1],
            corner[2] + a * u[2] + b * v[2],
        )

    return [
        [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]
        for i in range(nu)
        for j in range(nv)
    ]


def _box_faces(
    c: tuple[float, float, float], h: tuple[float, float, float]
) -> list[
    tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]
]:
    """(corner, u, v) of a box's six faces, u x v pointing outwards (counter-clockwise outside)."""
    x0, y0, z0 = c[0] - h[0], c[1] - h[1], c[2] - h[2]
    dx, dy, dz = 2 * h[0], 2 * h[1], 2 * h[2]
    return [
        ((x0, y0, z0), (0, 0, dz), (0, dy, 0)),  # -x
        ((x0 + dx, y0, z0), (0, dy, 0), (0, 0, dz)),  # +x
        ((x0, y0, z0), (dx, 0, 0), (0, 0, dz)),  # -y
        ((x0, y0 + dy, z0), (0, 0, dz), (dx, 0, 0)),  # +y
        ((x0, y0, z0), (0, dy, 0), (dx, 0, 0)),  # -z
        ((x0, y0, z0 + dz), (dx, 0, 0), (0, dy, 0)),  # +z
    ]


def target_egg() -> str:
    """The default target model as egg text (Z-up, metres), every face cut into plates."""
    lines = ["<CoordinateSystem> { Z-up }", "<Group> target {"]
    for name, centre, half, rgba in _BOXES:
        quads = [q for face in _box_faces(centre, half) for q in _face_grid(*face)]
        lines.append(f"  <VertexPool> {name}_v {{")
        for i, (x, y, z) in enumerate(p for q in quads for p in q):
            lines.append(f"    <Vertex> {i} {{ {x:.3f} {y:.3f} {z:.3f} }}")
        lines.append("  }")
        lines.append(f"  <Group> {name} {{")
        r, g, b, a = rgba
        for k in range(len(quads)):
            refs = " ".join(str(4 * k + i) for i in range(4))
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


Pose = tuple[float, float, float, float, float, float]


@dataclass(frozen=True)
class Target:
    """A target vehicle: a DIS entity at a fixed place on the terrain, and the model that explodes.

    ``pitch_deg`` and ``roll_deg`` tilt it in its level frame (the frame of its position and
    heading) as Panda3D's ``setHpr(heading_deg, pitch_deg, roll_deg)`` does: 0 on level ground.
    """

    entity: tuple[int, int, int]  # site, application, entity
    position: tuple[float, float, float]  # local terrain metres (east, north, up)
    heading_deg: float
    model: str
    pitch_deg: float = 0.0
    roll_deg: float = 0.0

    @property
    def pose(self) -> Pose:
        """(x, y, z, heading, pitch, roll): metres and degrees."""
        x, y, z = self.position
        return (x, y, z, self.heading_deg, self.pitch_deg, self.roll_deg)

    @property
    def tilted(self) -> bool:
        return self.pitch_deg != 0.0 or self.roll_deg != 0.0

    def to_json(self) -> dict[str, object]:
        return {
            "entity": list(self.entity),
            "position": list(self.position),
            "heading_deg": self.heading_deg,
            "pitch_deg": self.pitch_deg,
            "roll_deg": self.roll_deg,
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
            pitch_deg=float(str(d.get("pitch_deg", 0.0))),
            roll_deg=float(str(d.get("roll_deg", 0.0))),
        )


def slope_angles(normal: tuple[float, float, float], heading_deg: float) -> tuple[float, float]:
    """(pitch, roll) in degrees that turn a model of heading ``heading_deg`` so that its up
    (+z) is the unit ``normal`` (terrain ENU): with ``(a, b, c)`` the normal in the level frame,
    ``R_x(pitch) R_y(roll) (0, 0, 1) = (sin roll, -cos roll sin pitch, cos roll cos pitch)``."""
    h = math.radians(heading_deg)
    c, s = math.cos(h), math.sin(h)
    nx, ny, nz = normal
    a = c * nx + s * ny
    b = c * ny - s * nx
    roll = math.degrees(math.asin(max(-1.0, min(1.0, a))))
    pitch = math.degrees(math.atan2(-b, nz))
    return pitch, roll


def stand_on(target: Target, ground: HeightField) -> Target:
    """``target`` on ``ground``: at its height under the target (millimetres), tilted to the
    slope there (pitch and roll to a hundredth of a degree), its heading kept."""
    x, y, _ = target.position
    z = float(ground.height([x], [y])[0])
    n = ground.normal([x], [y])[0]
    pitch, roll = slope_angles((float(n[0]), float(n[1]), float(n[2])), target.heading_deg)
    return replace(
        target,
        position=(x, y, round(z, 3)),
        pitch_deg=round(pitch, 2) + 0.0,  # no -0.0
        roll_deg=round(roll, 2) + 0.0,
    )


def place_targets(
    count: int,
    models: list[str],
    seed: int,
    site: int,
    centre: tuple[float, float],
    spread: float,
    *,
    ground: HeightField | None = None,
) -> list[Target]:
    """``count`` targets around ``centre`` (seeded), cycling through ``models``; on ``ground``
    (:func:`stand_on`) when one is given, else level at z = 0. On a ground a vehicle stands on
    land: a place in the water (elevation below 0 m) is drawn again, up to 50 times."""
    rng = random.Random(seed * 7919 + 17)
    out = []
    for i in range(count):
        for _ in range(50):
            x = centre[0] + rng.uniform(-spread, spread)
            y = centre[1] + rng.uniform(-spread, spread)
            if ground is None or float(ground.elevation(x, y)) >= 0.0:
                break
        t = Target(
            entity=(site, 100, i + 1),
            position=(round(x, 2), round(y, 2), 0.0),
            heading_deg=round(rng.uniform(0.0, 360.0), 1),
            model=models[i % len(models)],
        )
        out.append(t if ground is None else stand_on(t, ground))
    return out
