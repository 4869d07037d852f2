"""The 3D view of ``dynfx view``: every entity of a :class:`~dynfx.terrain.entities.StealthTable`
over the exercise's terrain, each frame at its dead-reckoned, smoothed pose (docs/view.md).

- each entity is drawn with the simple lit shape its DIS entity type maps to
  (:mod:`dynfx.viewer.entity_models`): a land vehicle, an aircraft, a helicopter, a ship, a
  person, a munition or a box; never smaller on screen than it would look from
  :data:`APPARENT_M` metres, so that a tank is seen from the distances of an exercise;
- the marking of the :data:`LABELLED` nearest the eye as a label that always faces the eye; a
  destroyed entity darkened, a damaged one's label marked;
- the terrain of ``--terrain`` / ``--origin`` (:class:`~dynfx.viewer.terrain_node.TerrainNode`)
  under the sky (:class:`~dynfx.viewer.sky.SkyNode`), lit as the battlefield view lights it;
- a free eye (:class:`~dynfx.viewer.eye.MouseEye`) that frames the entities when the first are
  heard (``home`` or ``f`` frames them again).

A :class:`Feed` moves datagrams into the listener once per frame: :class:`LiveFeed` from a socket
on the wall clock, :class:`CaptureFeed` from a capture in process on the shell's clock. Drawing
never changes the table: its entries are copied into numpy rows (only those updated since the
last frame), every pose is computed in one batch (:func:`batch_shown_poses`), and each shape's
entities are drawn in one instanced draw (:class:`InstancedShape`); the nearest
:data:`LABELLED` are labelled (:class:`Labels`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from dynfx.dis.deadreckon import euler_to_matrix, extrapolate_each
from dynfx.dis.pcap import Capture
from dynfx.net.pump import Pump
from dynfx.terrain.entities import (
    BLEND_S,
    DAMAGE,
    EntityId,
    EntityListener,
    Tracked,
    marking_text,
)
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
    """A GeomNode of one of :data:`SHAPE_PARTS` (one Geom: :class:`InstancedShape` draws it once
    per entity of the shape, in one call)."""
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


# ----- poses, batched ---------------------------------------------------------------------
#: an entity row of :class:`EntityRows`: reported location, orientation, velocity, acceleration
#: and angular velocity, the smoothing's offset and turn (each 3), then when it was heard, its
#: algorithm, its shape's number in :data:`SHAPE_NAMES` and its damage's in ``DAMAGE``
LOC, ORI, VEL, ACC, ANG, OFFSET, TURN = (slice(3 * k, 3 * k + 3) for k in range(7))
HEARD, ALGORITHM, SHAPE, DAMAGE_COL = 21, 22, 23, 24
ROW = 25
SHAPE_NAMES = tuple(SHAPE_PARTS)
F64 = npt.NDArray[np.float64]


def batch_dead_reckoning(rows: F64, dt: F64) -> tuple[F64, F64]:
    """(ECEF locations, psi, theta, phi) ``(n, 3)`` of :class:`EntityRows` rows ``(n, ROW)``
    ``dt`` ``(n,)`` seconds after their reports (:func:`dynfx.dis.deadreckon.extrapolate_each`,
    as :func:`~dynfx.terrain.entities.dead_reckoned_pose` does one at a time)."""
    return extrapolate_each(
        rows[:, ALGORITHM], rows[:, LOC], rows[:, ORI], rows[:, VEL], rows[:, ACC], rows[:, ANG], dt
    )


def batch_shown_poses(rows: F64, now: float) -> tuple[F64, F64]:
    """(ECEF locations, psi, theta, phi) ``(n, 3)`` of :class:`EntityRows` rows as the view
    shows them at ``now``: dead-reckoned, plus what is left of each update's correction (the
    smoothstep of :func:`~dynfx.terrain.entities.shown_pose`, over ``BLEND_S``)."""
    dt = now - rows[:, HEARD]
    loc, ori = batch_dead_reckoning(rows, dt)
    s = np.clip(dt / BLEND_S, 0.0, 1.0)
    k = (1.0 - s * s * (3.0 - 2.0 * s))[:, None]
    return loc + k * rows[:, OFFSET], ori + k * rows[:, TURN]


def entity_row(t: Tracked, shape: int) -> list[float]:
    """One :class:`EntityRows` row of a table entry whose shape is number ``shape``."""
    pdu, dr = t.pdu, t.pdu.dead_reckoning
    return [
        *pdu.location,
        *pdu.orientation,
        *pdu.linear_velocity,
        *dr.linear_acceleration,
        *dr.angular_velocity,
        *t.offset,
        *t.turn,
        t.received,
        int(dr.algorithm),
        shape,
        (pdu.appearance >> 3) & 3,
    ]


class EntityRows:
    """The table's entries as numpy rows, for one batched pose computation a frame. Each entity
    keeps its row while it is in the table; a row is written again only when its entry changes
    (a new Entity State), so a frame copies only the updates heard since the last one."""

    def __init__(self, models: ModelMapping, capacity: int = 256) -> None:
        self.models = models
        self.rows = np.zeros((capacity, ROW))
        self.live = np.zeros(capacity, bool)
        self.slots: dict[EntityId, int] = {}
        self.held: list[Tracked | None] = [None] * capacity
        self.ids: list[EntityId | None] = [None] * capacity
        self.free = list(range(capacity - 1, -1, -1))

    def sync(self, entities: Mapping[EntityId, Tracked]) -> npt.NDArray[np.intp]:
        """Follow ``entities`` (the table's): drop the rows of those gone, write the new and
        changed entries; returns the live rows' numbers."""
        for eid in [e for e in self.slots if e not in entities]:
            gone = self.slots.pop(eid)
            self.live[gone], self.held[gone], self.ids[gone] = False, None, None
            self.free.append(gone)
        changed: list[int] = []
        values: list[list[float]] = []
        for eid, t in entities.items():
            slot = self.slots.get(eid)
            if slot is None:
                slot = self._new_slot(eid)
            elif self.held[slot] is t:
                continue
            shape = SHAPE_NAMES.index(self.models.model_for(t.pdu.entity_type))
            self.held[slot] = t
            changed.append(slot)
            values.append(entity_row(t, shape))
        if changed:
            self.rows[changed] = values
        return np.flatnonzero(self.live)

    def _new_slot(self, eid: EntityId) -> int:
        if not self.free:
            self._grow()
        slot = self.free.pop()
        self.slots[eid], self.ids[slot], self.live[slot] = slot, eid, True
        return slot

    def _grow(self) -> None:
        n = len(self.rows)
        self.rows = np.concatenate([self.rows, np.zeros((n, ROW))])
        self.live = np.concatenate([self.live, np.zeros(n, bool)])
        self.held += [None] * n
        self.ids += [None] * n
        self.free = list(range(2 * n - 1, n - 1, -1))


# ----- drawing, instanced -----------------------------------------------------------------
#: the lights the entities' shader adds up besides the ambient (the rig has three)
MAX_LIGHTS = 4
TEXELS = 4  # per instance: the three scaled axes with the position's x, y, z; the colour scale

_ENTITY_VERT = """
#version 330
uniform mat4 p3d_ModelViewProjectionMatrix;
uniform mat4 p3d_ModelViewMatrix;
uniform mat3 p3d_NormalMatrix;
uniform samplerBuffer entity_poses;  // per instance: x, y, z axes (xyz) and position (w); shade
uniform struct p3d_LightSourceParameters {
    vec4 color;
    vec4 position;
} p3d_LightSource[%(lights)d];
uniform struct p3d_LightModelParameters {
    vec4 ambient;
} p3d_LightModel;
in vec4 p3d_Vertex;
in vec3 p3d_Normal;
in vec4 p3d_Color;
out vec4 v_colour;
void main() {
    int i = %(texels)d * gl_InstanceID;
    vec4 x = texelFetch(entity_poses, i), y = texelFetch(entity_poses, i + 1);
    vec4 z = texelFetch(entity_poses, i + 2), shade = texelFetch(entity_poses, i + 3);
    mat3 axes = mat3(x.xyz, y.xyz, z.xyz);
    vec4 p = vec4(axes * p3d_Vertex.xyz + vec3(x.w, y.w, z.w), 1.0);
    gl_Position = p3d_ModelViewProjectionMatrix * p;
    vec3 n = normalize(p3d_NormalMatrix * (axes * p3d_Normal));
    vec3 lit = p3d_LightModel.ambient.rgb;
    for (int k = 0; k < %(lights)d; ++k) {
        vec4 l = p3d_LightSource[k].position;
        vec3 view = (p3d_ModelViewMatrix * p).xyz;
        lit += p3d_LightSource[k].color.rgb
            * max(dot(n, normalize(l.w == 0.0 ? l.xyz : l.xyz - view * l.w)), 0.0);
    }
    v_colour = vec4(clamp(p3d_Color.rgb * shade.rgb * lit, 0.0, 1.0), p3d_Color.a * shade.a);
}
"""

_ENTITY_FRAG = """
#version 330
in vec4 v_colour;
out vec4 frag;
void main() {
    frag = v_colour;
}
"""


def entity_shader() -> Any:
    """The Shader that places each instance of a shape at its entity's pose (from the
    ``entity_poses`` buffer texture) and lights it per vertex, as the fixed-function pipeline
    lit the shapes: the vertex colour times the entity's shade times the ambient light plus each
    light's colour times the cosine of its direction."""
    from panda3d.core import Shader

    values = {"lights": MAX_LIGHTS, "texels": TEXELS}
    return Shader.make(Shader.SL_GLSL, _ENTITY_VERT % values, _ENTITY_FRAG)


class InstancedShape:
    """Every entity of one shape, in one instanced draw: ``place(mats, shades)`` writes their
    transforms and colour scales into the buffer texture the shader reads by instance."""

    def __init__(self, parent: Any, name: str, shader: Any, capacity: int = 64) -> None:
        from panda3d.core import OmniBoundingVolume

        self.path = parent.attachNewNode(shape_node(name))
        self.path.setShader(shader)
        self.path.node().setBounds(OmniBoundingVolume())  # placed by the shader: never culled
        self.path.node().setFinal(True)
        self.path.setInstanceCount(0)
        self.count = 0
        self._make_buffer(capacity)

    def _make_buffer(self, capacity: int) -> None:
        from panda3d.core import GeomEnums, Texture

        self.capacity = capacity
        self.buffer = Texture("entity-poses")
        self.buffer.setupBufferTexture(
            TEXELS * capacity, Texture.T_float, Texture.F_rgba32, GeomEnums.UH_dynamic
        )
        self.path.setShaderInput("entity_poses", self.buffer)

    def place(self, mats: F64, shades: npt.NDArray[np.float32]) -> None:
        """Draw ``len(mats)`` instances: Panda3D transforms ``(n, 4, 4)`` (row vectors) and
        colour scales ``(n, 4)``."""
        n = len(mats)
        if n > self.capacity:
            self._make_buffer(max(n, 2 * self.capacity))
        if n:
            ram = memoryview(self.buffer.modifyRamImage())
            texels = np.frombuffer(ram, np.float32)[: 4 * TEXELS * n].reshape(n, TEXELS, 4)
            texels[:, :3, :3] = mats[:, :3, :3]  # the model's x, y, z axes in the scene
            texels[:, :3, 3] = mats[:, 3, :3]
            texels[:, 3] = shades
        self.path.setInstanceCount(n)
        self.count = n


# ----- labels, for the nearest --------------------------------------------------------------
LABELLED = 40  # labels drawn: those of the entities nearest the eye


class Labels:
    """The markings of the :data:`LABELLED` entities nearest the eye, each facing the eye and
    drawn over everything; a label is made when its entity comes near (or its damage changes)
    and dropped when it goes out of the nearest."""

    def __init__(self, parent: Any, make: Any) -> None:
        self.root = parent.attachNewNode("labels")
        self.root.setLightOff(1)
        self.make = make  # (marking, damage) -> the label's geometry
        self.shown: dict[EntityId, tuple[str, Any]] = {}

    def show(self, wanted: dict[EntityId, tuple[str, str, Any, float]]) -> None:
        """Label exactly ``wanted``: entity ID -> (marking, damage, position, scale)."""
        for eid in [e for e in self.shown if e not in wanted]:
            self.shown.pop(eid)[1].removeNode()
        for eid, (text, damage, pos, scale) in wanted.items():
            key = f"{text}|{damage}"
            held = self.shown.get(eid)
            if held is None or held[0] != key:
                if held is not None:
                    held[1].removeNode()
                held = self.shown[eid] = (key, self._attach(self.make(text, damage)))
            held[1].setPos(*pos)
            held[1].setScale(scale)

    def _attach(self, label: Any) -> Any:
        np_ = self.root.attachNewNode(label)
        np_.setBillboardPointEye()
        np_.setBin("fixed", 0)
        np_.setDepthTest(False)
        np_.setDepthWrite(False)
        return np_

    def clear(self) -> None:
        self.show({})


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
        self.rows = EntityRows(models)
        self.ids: list[EntityId] = []  # the entities drawn this frame, in the order of:
        self.matrices: F64 = np.empty((0, 4, 4))  # their Panda3D transforms
        self.damage: npt.NDArray[np.intp] = np.empty(0, np.intp)  # their damage (DAMAGE's)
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
        shader = entity_shader()
        self.shapes = [InstancedShape(self.entities_np, name, shader) for name in SHAPE_NAMES]
        self.heights = np.array(
            [max(c[2] + s[2] / 2 for c, s, _ in SHAPE_PARTS[n]) for n in SHAPE_NAMES]
        )
        self.label_layer = Labels(app.render, self._label)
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
        live = self.rows.sync(self.table.entities)
        if not live.size:
            self._clear()
            return
        local = self._sync_poses(live)
        if not self.framed:
            self.eye.start = self.eye.state = framing(local, min(self.app.base.camLens.getFov()))
            self.framed = True
        self.eye.apply(self.app.camera)

    def _clear(self) -> None:
        """No entity: no instance drawn, no label (once, when the last goes)."""
        if self.ids:
            for instanced in self.shapes:
                instanced.place(np.empty((0, 4, 4)), np.empty((0, 4), np.float32))
            self.label_layer.clear()
            self.ids, self.matrices, self.damage = [], np.empty((0, 4, 4)), np.empty(0, np.intp)
        self.eye.apply(self.app.camera)

    def _sync_poses(self, live: npt.NDArray[np.intp]) -> F64:
        """Every entity of the rows ``live`` drawn at its shown pose, in its shape's instanced
        draw; the nearest labelled. Returns the local positions ``(n, 3)``."""
        frame, rows = self.world.frame, self.rows.rows[live]
        ecef, ori = batch_shown_poses(rows, self.now)
        local = frame.from_ecef(ecef)
        dist = np.linalg.norm(local - np.asarray(self.eye.state.pos), axis=1)
        scale = np.maximum(1.0, dist / APPARENT_M)
        mats = panda_matrices(local, ori, frame.rot, scale)
        shape = rows[:, SHAPE].astype(np.intp)
        damage = rows[:, DAMAGE_COL].astype(np.intp)
        shades = np.ones((len(live), 4), np.float32)
        shades[damage == DAMAGE.index("destroyed")] = DESTROYED_SHADE
        order = np.argsort(dist)  # near first: the depth test drops what they hide unshaded
        for k, instanced in enumerate(self.shapes):
            chosen = order[shape[order] == k]
            instanced.place(mats[chosen], shades[chosen])
        self.ids = [eid for eid in map(self.rows.ids.__getitem__, live.tolist()) if eid]
        self.matrices, self.damage = mats, damage
        self._label_nearest(live, order[:LABELLED], scale, shape)
        return local

    def _label_nearest(
        self,
        live: npt.NDArray[np.intp],
        near: npt.NDArray[np.intp],
        scale: F64,
        shape: npt.NDArray[np.intp],
    ) -> None:
        """Labels over the entities ``near`` (the :data:`LABELLED` nearest the eye; none with
        labels off)."""
        if not self.labels:
            self.label_layer.clear()
            return
        wanted: dict[EntityId, tuple[str, str, Any, float]] = {}
        for i in near.tolist():
            t = self.rows.held[live[i]]
            assert t is not None
            m = self.matrices[i]
            pos = m[3, :3] + m[2, :3] * (self.heights[shape[i]] + 1.5)  # over its top
            text, damage = marking_text(t.pdu), DAMAGE[self.damage[i]]
            wanted[self.ids[i]] = (text, damage, tuple(pos.tolist()), float(scale[i]))
        self.label_layer.show(wanted)

    # ----- text -----------------------------------------------------------------------------
    def hud_lines(self) -> list[str]:
        table = self.table
        counts = np.bincount(self.damage, minlength=len(DAMAGE))
        damaged = ", ".join(
            f"{k} {v}" for k, v in zip(DAMAGE, counts.tolist(), strict=True) if v and k != "none"
        )
        labelled = len(self.label_layer.shown)
        return [
            f"entities {len(table)}"
            + (f" ({damaged})" if damaged else "")
            + f" | labelled {labelled} nearest (of {LABELLED} at most)",
            f"heard {self.listener.datagrams} datagrams | expired {table.expired} | "
            f"evicted {table.evicted} | unknown types {len(self.models.unknown)}",
            f"fps {self.app.stats.fps():.1f} | " + self.eye.line().replace("\u00b7", "|"),
            "l labels | f frame the entities | f1 statistics | arrows/page/mouse move the eye",
        ]

    def counts(self) -> dict[str, int]:
        return {"entities": len(self.table)}
