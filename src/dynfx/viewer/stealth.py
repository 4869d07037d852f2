"""The 3D view of ``dynfx view``: every entity of a :class:`~dynfx.terrain.entities.StealthTable`
over the exercise's terrain, each frame at its dead-reckoned, smoothed pose (docs/view.md).

- each entity is drawn with the simple lit shape its DIS entity type maps to
  (:mod:`dynfx.viewer.entity_models`): a land vehicle, an aircraft, a helicopter, a ship, a
  person, a munition or a box; never smaller on screen than it would look from
  :data:`APPARENT_M` metres, so that a tank is seen from the distances of an exercise;
- its marking as a label that always faces the eye; a destroyed entity darkened, a damaged one's
  label marked;
- the terrain of ``--terrain`` / ``--origin`` (:class:`~dynfx.viewer.terrain_node.TerrainNode`)
  under the sky (:class:`~dynfx.viewer.sky.SkyNode`), lit as the battlefield view lights it;
- a free eye (:class:`~dynfx.viewer.eye.MouseEye`) that frames the entities when the first are
  heard (``home`` or ``f`` frames them again).

A :class:`Feed` moves datagrams into the listener once per frame: :class:`LiveFeed` from a socket
on the wall clock, :class:`CaptureFeed` from a capture in process on the shell's clock. Drawing
never changes the table: poses are read, batched in numpy, and copied to the scene nodes.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from dynfx.dis.deadreckon import euler_to_matrix
from dynfx.dis.pcap import Capture
from dynfx.net.pump import Pump
from dynfx.terrain.entities import DAMAGE, EntityId, EntityListener, marking_text, shown_pose
from dynfx.terrain.world import World
from dynfx.viewer.entity_models import ModelMapping
from dynfx.viewer.eye import EyeState, MouseEye
from dynfx.viewer.shell import Tool, ViewerApp
from dynfx.viewer.terrain_node import view_ground

RGB = tuple[float, float, float]
#: a box of a shape: centre (x right, y forward, z up, metres) and size, and its colour
Part = tuple[tuple[float, float, float], tuple[float, float, float], RGB]

OLIVE, GREY, SAND, STEEL, SKIN = (
    (0.36, 0.40, 0.22),
    (0.55, 0.57, 0.60),
    (0.70, 0.62, 0.44),
    (0.45, 0.48, 0.52),
    (0.80, 0.65, 0.50),
)
#: dynfx's own simple shapes (the names of :data:`dynfx.viewer.entity_models.SHAPES`), in boxes
SHAPE_PARTS: dict[str, tuple[Part, ...]] = {
    "land-vehicle": (
        ((0.0, 0.0, 1.0), (3.6, 7.8, 1.4), OLIVE),
        ((0.0, -0.6, 2.1), (2.4, 3.0, 0.8), OLIVE),
        ((0.0, 2.8, 2.1), (0.3, 4.4, 0.3), OLIVE),
    ),
    "aircraft": (
        ((0.0, 0.0, 0.0), (1.8, 15.0, 1.8), GREY),
        ((0.0, -0.5, 0.0), (12.0, 3.0, 0.3), GREY),
        ((0.0, -6.5, 1.6), (0.3, 2.0, 3.0), GREY),
        ((0.0, -6.5, 0.3), (5.0, 1.6, 0.2), GREY),
    ),
    "helicopter": (
        ((0.0, 0.5, 0.0), (2.2, 6.0, 2.4), OLIVE),
        ((0.0, -5.0, 0.4), (0.6, 6.0, 0.6), OLIVE),
        ((0.0, -8.0, 1.2), (0.2, 1.2, 1.8), OLIVE),
        ((0.0, 0.5, 1.5), (14.0, 0.5, 0.12), STEEL),
        ((0.0, 0.5, 1.5), (0.5, 14.0, 0.12), STEEL),
    ),
    "ship": (
        ((0.0, 0.0, 1.5), (9.0, 60.0, 3.0), STEEL),
        ((0.0, -8.0, 5.0), (6.0, 14.0, 4.0), GREY),
        ((0.0, -8.0, 9.0), (1.0, 1.0, 4.0), GREY),
    ),
    "person": (
        ((0.0, 0.0, 0.85), (0.5, 0.3, 1.7), SAND),
        ((0.0, 0.0, 1.85), (0.3, 0.3, 0.3), SKIN),
    ),
    "munition": (((0.0, 0.0, 0.0), (0.4, 3.0, 0.4), STEEL),),
    "box": (((0.0, 0.0, 1.0), (2.0, 2.0, 2.0), SAND),),
}
#: an entity is never drawn smaller on screen than it would look from this far (metres)
APPARENT_M = 120.0
DESTROYED_SHADE = (0.22, 0.22, 0.22, 1.0)  # the colour scale of a destroyed entity
LABEL_COLOURS = {"none": (1.0, 1.0, 1.0, 1.0), "slight": (1.0, 0.8, 0.2, 1.0)}
LABEL_COLOURS |= {"moderate": (1.0, 0.5, 0.1, 1.0), "destroyed": (1.0, 0.25, 0.2, 1.0)}
LABEL_HEIGHT_M = 4.0  # a label's letters, before the entity's apparent-size scale
SUN_HPR = (35.0, -55.0, 0.0)  # the battlefield view's sun


def box_arrays(parts: Sequence[Part]) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.int32]]:
    """Vertices ``(n, 10)`` (position, normal, RGBA) and triangles ``(m, 3)`` of boxes: four
    vertices per face, so that each face is lit flat."""
    rows: list[list[float]] = []
    tris: list[tuple[int, int, int]] = []
    for (cx, cy, cz), (sx, sy, sz), colour in parts:
        half = np.array([sx, sy, sz]) / 2.0
        for axis in range(3):
            for sign in (-1.0, 1.0):
                normal = np.zeros(3)
                normal[axis] = sign
                u, v = np.roll(np.eye(3), -axis - 1, axis=0)[:2]
                v = v * sign  # u x v = normal: counter-clockwise seen from outside
                base = len(rows)
                for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                    corner = (normal + a * u + b * v) * half + (cx, cy, cz)
                    rows.append([*corner, *normal, *colour, 1.0])
                tris += [(base, base + 1, base + 2), (base, base + 2, base + 3)]
    return np.asarray(rows, np.float32), np.asarray(tris, np.int32)


def shape_node(name: str) -> Any:
    """A GeomNode of one of :data:`SHAPE_PARTS` (one Geom: drawn in one call per entity)."""
    from panda3d.core import Geom, GeomNode, GeomTriangles, GeomVertexData

    from dynfx.viewer.terrain_node import _vertex_format  # position, normal, float RGBA

    verts, tris = box_arrays(SHAPE_PARTS[name])
    vdata = GeomVertexData(name, _vertex_format(), Geom.UHStatic)
    vdata.uncleanSetNumRows(len(verts))
    memoryview(vdata.modifyArray(0)).cast("B")[:] = verts.tobytes()
    prim = GeomTriangles(Geom.UHStatic)
    prim.setIndexType(Geom.NT_uint32)
    prim.modifyVertices().uncleanSetNumRows(tris.size)
    memoryview(prim.modifyVertices()).cast("B")[:] = tris.astype(np.uint32).tobytes()
    geom = Geom(vdata)
    geom.addPrimitive(prim)
    node = GeomNode(name)
    node.addGeom(geom)
    return node


def panda_matrices(
    local: npt.NDArray[np.float64],
    orientation: npt.NDArray[np.float64],
    frame_rot: npt.NDArray[np.float64],
    scale: npt.NDArray[np.float64],
) -> npt.NDArray[np.float64]:
    """Panda3D transforms ``(n, 4, 4)`` (row vectors) of entities at ``local`` ENU positions
    ``(n, 3)`` with DIS orientations ``(n, 3)`` (psi, theta, phi about the ECEF axes).

    DIS bodies look along x with y right and z down; Panda3D's models along +Y with +X right and
    +Z up: the rows are the body's y, x and -z axes in the local frame, times ``scale`` ``(n,)``.
    """
    body = euler_to_matrix(orientation) @ frame_rot.T  # rows: body x, y, z in ENU
    out = np.zeros((len(local), 4, 4))
    s = scale[:, None]
    out[:, 0, :3] = body[:, 1] * s
    out[:, 1, :3] = body[:, 0] * s
    out[:, 2, :3] = -body[:, 2] * s
    out[:, 3, :3] = local
    out[:, 3, 3] = 1.0
    return out


def framing(points: npt.NDArray[np.float64], fov_deg: float, pitch: float = -30.0) -> EyeState:
    """An eye south of ``points`` ``(n, 3)``, looking north and ``-pitch`` degrees down at the
    middle of their box, far enough that a lens of field of view ``fov_deg`` (its narrower
    side) sees the whole box's bounding sphere."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    mid = (lo + hi) / 2.0
    radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 60.0)
    dist = 1.15 * radius / math.sin(math.radians(fov_deg) / 2.0)
    down = math.radians(-pitch)
    pos = (
        float(mid[0]),
        float(mid[1]) - dist * math.cos(down),
        float(mid[2]) + dist * math.sin(down),
    )
    return EyeState(pos=pos, heading=0.0, pitch=pitch)


class Feed(Protocol):
    """What brings datagrams to the view's listener, once a frame."""

    def pump(self, t: float) -> None:
        """Move what has arrived by the shell's time ``t`` into the listener."""

    def now(self, t: float) -> float:
        """The listener's clock at the shell's time ``t``."""


class LiveFeed:
    """A socket's datagrams (a :class:`~dynfx.net.pump.Pump` round a frame, never waiting), on
    the wall clock (``time.monotonic``, the pump's)."""

    def __init__(self, pump: Pump) -> None:
        self.pump_ = pump

    def pump(self, t: float) -> None:
        self.pump_.poll(0.0)

    def now(self, t: float) -> float:
        return time.monotonic()


class CaptureFeed:
    """A capture's datagrams in process, on the shell's clock: those recorded by ``start +
    t`` seconds after the capture's first are heard at frame time ``t``."""

    def __init__(self, listener: EntityListener, capture: Capture, start: float = 0.0) -> None:
        self.listener = listener
        self.datagrams = capture.datagrams
        self.t0 = self.datagrams[0].time if self.datagrams else 0.0
        self.start = start
        self.next = 0

    def pump(self, t: float) -> None:
        now = self.now(t)
        while self.next < len(self.datagrams):
            d = self.datagrams[self.next]
            if d.time - self.t0 > now:
                break
            self.listener.receive_datagram(d.payload, d.src or ("0.0.0.0", 0), d.time - self.t0)
            self.next += 1
        self.listener.table.expire(now)

    def now(self, t: float) -> float:
        return self.start + t


class EntityNode:
    """One entity on screen: a root at its pose holding its shape and its label."""

    def __init__(self, parent: Any, shape: Any, label: Any, height: float) -> None:
        self.root = parent.attachNewNode("entity")
        shape.instanceTo(self.root)
        self.label = self._attach(label, (0.0, 0.0, height + 1.5))
        self.damage = "none"

    def _attach(self, label: Any, pos: Any) -> Any:
        """The label under the root, facing the eye, drawn over everything (always readable)."""
        np_ = self.root.attachNewNode(label)
        np_.setPos(pos)
        np_.setBillboardPointEye()
        np_.setLightOff(1)
        np_.setBin("fixed", 0)
        np_.setDepthTest(False)
        np_.setDepthWrite(False)
        return np_

    def set_damage(self, damage: str, label: Any) -> None:
        """Darken a destroyed entity; a new label says how damaged it is."""
        self.damage = damage
        if damage == "destroyed":
            self.root.setColorScale(*DESTROYED_SHADE)
        else:
            self.root.clearColorScale()
        pos = self.label.getPos()
        self.label.removeNode()
        self.label = self._attach(label, pos)


class StealthTool(Tool):
    """The stealth view: ``listener``'s entity table drawn over ``world``'s terrain."""

    title = "dynfx view"
    stats_key = "f1"

    def __init__(
        self,
        listener: EntityListener,
        feed: Feed,
        world: World,
        models: ModelMapping,
        duration: float | None = None,
    ) -> None:
        """``duration``: the shell's seconds after which the view ends (None: until escape or
        ``--frames``)."""
        self.listener = listener
        self.duration = duration
        self.table = listener.table
        self.feed = feed
        self.world = world
        self.models = models
        self.ground = view_ground(None, world)
        self.nodes: dict[EntityId, EntityNode] = {}
        self.labels = True
        self.framed = False
        self.now = 0.0
        self.eye = MouseEye(EyeState(pos=self._centre(300.0), heading=0.0, pitch=-10.0))

    def _centre(self, up: float) -> tuple[float, float, float]:
        x0, y0, x1, y1 = self.ground.box
        x, y = (x0 + x1) / 2.0, (y0 + y1) / 2.0
        return (x, y, self.ground.height(x, y) + up)

    # ----- set-up ---------------------------------------------------------------------------
    def setup(self, app: ViewerApp) -> None:
        from panda3d.core import AmbientLight, DirectionalLight

        from dynfx.viewer.lighting import Lighting, LightRig
        from dynfx.viewer.sky import SkyNode
        from dynfx.viewer.terrain_node import TerrainNode

        self.app = app
        app.base.camLens.setNearFar(1.0, 60_000.0)
        app.base.camLens.setFov(60.0)
        sun = DirectionalLight("sun")
        sun.setColor((0.9, 0.88, 0.8, 1))
        sun_np = app.render.attachNewNode(sun)
        sun_np.setHpr(*SUN_HPR)
        amb = AmbientLight("ambient")
        amb.setColor((0.45, 0.45, 0.5, 1))
        lit = app.render.attachNewNode("lit")
        lit.setLight(sun_np)
        lit.setLight(app.render.attachNewNode(amb))
        g = self.ground
        self.terrain = TerrainNode(lit, g.field, flat_colour=(0.42, 0.46, 0.30) if g.flat else None)
        lighting = Lighting(sun_hpr=SUN_HPR)
        self.entities_np = app.render.attachNewNode("entities")
        LightRig(app.render, lighting, name="entities").light(self.entities_np)
        self.shapes = {name: app.render.attachNewNode(shape_node(name)) for name in SHAPE_PARTS}
        self.heights = {n: max(c[2] + s[2] / 2 for c, s, _ in p) for n, p in SHAPE_PARTS.items()}
        for shape in self.shapes.values():
            shape.detachNode()
        self.sky = SkyNode(app.base, lighting.sun_direction())
        self.eye.apply(app.camera)

    def _label(self, text: str, damage: str) -> Any:
        """A label's geometry: the marking, and how damaged the entity is, in its colour."""
        from panda3d.core import NodePath, TextNode

        tn = TextNode("label")
        tn.setText(text if damage == "none" else f"{text} ({damage})")
        tn.setAlign(TextNode.ACenter)
        tn.setTextColor(*LABEL_COLOURS[damage])
        tn.setShadow(0.06, 0.06)
        tn.setShadowColor(0.0, 0.0, 0.0, 1.0)
        np_ = NodePath(tn.generate())
        np_.setScale(LABEL_HEIGHT_M)
        np_.flattenLight()
        return np_.node()

    # ----- input ----------------------------------------------------------------------------
    def on_key(self, key: str) -> None:
        if key == "l":
            self.labels = not self.labels
            self.app.message(f"labels {'on' if self.labels else 'off'}")
        elif key in ("f", "home"):
            self.framed = False
        else:
            self.eye.on_key(key)

    # ----- the frame ------------------------------------------------------------------------
    def network(self, now: float) -> None:
        self.feed.pump(now)

    def simulate(self, t: float, dt: float) -> None:
        self.now = self.feed.now(t)
        if self.duration is not None and t >= self.duration:
            self.app.quit()
        self.eye.step(dt, self.app.mouse_xy())

    def sync(self) -> None:
        entities = self.table.entities
        for eid in [e for e in self.nodes if e not in entities]:
            self.nodes.pop(eid).root.removeNode()
        if not entities:
            self.eye.apply(self.app.camera)
            return
        local = self._sync_poses()
        if not self.framed:
            self.eye.start = self.eye.state = framing(local, min(self.app.base.camLens.getFov()))
            self.framed = True
        self.eye.apply(self.app.camera)

    def _sync_poses(self) -> npt.NDArray[np.float64]:
        """Every entity's node at its shown pose; returns the local positions ``(n, 3)``."""
        from panda3d.core import LMatrix4f

        now, frame = self.now, self.world.frame
        ids = list(self.table.entities)
        ecef = np.empty((len(ids), 3))
        ori = np.empty((len(ids), 3))
        for i, t in enumerate(self.table.entities.values()):
            ecef[i], ori[i] = shown_pose(t, now)
            self._node_for(ids[i], t.pdu)
        local = frame.from_ecef(ecef)
        eye = np.asarray(self.eye.state.pos)
        scale = np.maximum(1.0, np.linalg.norm(local - eye, axis=1) / APPARENT_M)
        mats = panda_matrices(local, ori, frame.rot, scale)
        for eid, m in zip(ids, mats.reshape(len(ids), 16).tolist(), strict=True):
            node = self.nodes[eid]
            node.root.setMat(LMatrix4f(*m))
            if self.labels:
                node.label.show()
            else:
                node.label.hide()
        return local

    def _node_for(self, eid: EntityId, pdu: Any) -> EntityNode:
        damage = DAMAGE[(pdu.appearance >> 3) & 3]
        node = self.nodes.get(eid)
        if node is None:
            model = self.models.model_for(pdu.entity_type)
            label = self._label(marking_text(pdu), damage)
            node = EntityNode(self.entities_np, self.shapes[model], label, self.heights[model])
            if damage != "none":
                node.set_damage(damage, label)
            self.nodes[eid] = node
        elif node.damage != damage:
            node.set_damage(damage, self._label(marking_text(pdu), damage))
        return node

    # ----- text -----------------------------------------------------------------------------
    def hud_lines(self) -> list[str]:
        table = self.table
        kinds: dict[str, int] = {}
        for node in self.nodes.values():
            kinds[node.damage] = kinds.get(node.damage, 0) + 1
        damaged = ", ".join(f"{k} {v}" for k, v in sorted(kinds.items()) if k != "none")
        return [
            f"entities {len(table)}" + (f" ({damaged})" if damaged else ""),
            f"heard {self.listener.datagrams} datagrams | expired {table.expired} | "
            f"evicted {table.evicted} | unknown types {len(self.models.unknown)}",
            f"fps {self.app.stats.fps():.1f} | " + self.eye.line().replace("\u00b7", "|"),
            "l labels | f frame the entities | f1 statistics | arrows/page/mouse move the eye",
        ]

    def counts(self) -> dict[str, int]:
        return {"entities": len(self.table)}
