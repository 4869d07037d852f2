"""The battlefield view's director: where the eye is, what it looks at, and when to photograph it.

A pure class on the caller's clock (no Panda3D): every frame the battlefield view tells
:meth:`Director.update` the time, how many frames have been drawn, and what its host holds (craters,
exploding targets, the stratus layer); the director answers with a :class:`Cue`. It shows an overview
of the battlefield, a close look at each of the first three craters and at each explosion (the
newest explosion first), and once, at ``stratus_climb_at``, a climb into the stratus layer (turned on
for it and off after it). Each kind of moment is photographed once, :data:`SHOT_DELAY_S` after the
eye arrives; the overview is photographed as "clouds" once the exercise has run
:data:`CLOUDS_AFTER_S` seconds with nothing else to show.

A screenshot reads back the last frame drawn, which is the previous frame, so a picture is only due
once a frame has been drawn with the eye where it is now (:data:`DRAWN_FRAMES`): without that, a
view whose first frame comes late (a loaded machine) photographed the "clouds" before anything had
been drawn, and got an all-black picture.

Over real ground the director is given the world's box and the ground's height (a function of x
and y): the shots scale with the box and keep the eye above the ground, high enough to see what it
looks at over the hills between (:func:`clear_height`). Without them it frames the thesis's flat
10 km world as it always did.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Mapping
from dataclasses import dataclass, field, replace

from dynfx.clouds.atmosphere import BATTLEFIELD_LIMITS, StratusLayer, constrain

Vec3 = tuple[float, float, float]
Box = tuple[float, float, float, float]  # x0, y0, x1, y1 (local metres)
GroundHeight = Callable[[float, float], float]  # the ground's height at (x, y)

SHOT_DELAY_S = 0.8  # an event is photographed this long after the eye arrives
GRACE_S = 6.0  # the longest the view stays up after the exercise to photograph queued events
CLOUDS_AFTER_S = 2.0  # the overview is photographed as "clouds" after this many seconds
DRAWN_FRAMES = 1  # frames drawn with the eye in place before a screenshot may read one back
CRATER_SHOTS = 3  # the first craters each get a close look
CLOUDS = "clouds"
CRATER = "crater"
EXPLOSION = "explosion"
BELOW_STRATUS = "below the stratus layer"
ENTERING_STRATUS = "entering the stratus layer"
REFERENCE_SIZE_M = 10_000.0  # the thesis's world, for which the shots' distances were chosen
# the overview's axis passes this far (degrees) above the centre it frames (as over flat ground)
_OVERVIEW_TILT = math.degrees(
    math.atan2(890.0, math.hypot(2100.0, 4700.0)) + math.atan2(260.0, math.hypot(1800.0, 3200.0))
)


@dataclass(frozen=True)
class Shot:
    """The eye's placement: position, and the point it looks at."""

    pos: Vec3
    look: Vec3


def box_scale(box: Box | None) -> float:
    """The box's larger side in units of the thesis's 10 km world (1 without a box)."""
    if box is None:
        return 1.0
    return max(box[2] - box[0], box[3] - box[1]) / REFERENCE_SIZE_M


def clear_height(
    eye: tuple[float, float], target: Vec3, ground: GroundHeight, margin: float, samples: int = 48
) -> float:
    """The lowest eye height at ``eye`` from which the line to ``target`` clears the ground: by
    ``margin`` at the eye, less and less towards the target (which may sit on the ground)."""
    ex, ey = eye
    tx, ty, tz = target
    need = ground(ex, ey) + margin
    for k in range(1, samples):
        t = k / samples
        g = ground(ex + (tx - ex) * t, ey + (ty - ey) * t) + margin * (1.0 - t)
        need = max(need, (g - tz * t) / (1.0 - t))  # eye + (target - eye) t >= g
    return need


def overview(
    centre: tuple[float, float], box: Box | None = None, ground: GroundHeight | None = None
) -> Shot:
    """The home view: from the south-west, low, over the targets towards the clouds (distances
    scaled to the box; over real ground, high enough to see the centre, which it keeps where the
    flat world's overview has it in the picture)."""
    cx, cy = centre
    s = box_scale(box)
    ex, ey = cx - 1800.0 * s, cy - 3200.0 * s
    if box is not None:
        ex, ey = min(max(ex, box[0]), box[2]), min(max(ey, box[1]), box[3])
    lx, ly = cx + 300.0 * s, cy + 1500.0 * s
    if ground is None:
        return Shot((ex, ey, 260.0 * s), (lx, ly, 1150.0 * s))
    zc = ground(cx, cy)
    ze = max(
        ground(ex, ey) + 260.0 * s,  # as high above its ground as over the flat world,
        zc + 400.0 * s,  # above the centre, to see the relief about it,
        clear_height((ex, ey), (cx, cy, zc + 20.0), ground, 60.0),  # and the centre over the hills
    )
    pitch = math.atan2(zc - ze, math.hypot(cx - ex, cy - ey)) + math.radians(_OVERVIEW_TILT)
    reach = math.hypot(lx - ex, ly - ey)
    return Shot((ex, ey, ze), (lx, ly, ze + reach * math.tan(pitch)))


def close_look(
    p: Vec3, distance: float, height: float, bearing: float, ground: GroundHeight | None = None
) -> Shot:
    """An eye ``distance`` metres from ``p`` on ``bearing`` (degrees), ``height`` above it (and,
    over real ground, high enough above the ground to see ``p``)."""
    b = math.radians(bearing)
    ex, ey = p[0] - distance * math.sin(b), p[1] - distance * math.cos(b)
    if ground is None:
        return Shot((ex, ey, p[2] + height), (p[0], p[1], p[2] + 0.3 * height))
    pz = max(p[2], ground(p[0], p[1]))
    look = (p[0], p[1], pz + 0.3 * height)
    ze = max(pz + height, clear_height((ex, ey), look, ground, 0.4 * height))
    return Shot((ex, ey, ze), look)


def toggle_stratus(layer: StratusLayer) -> StratusLayer:
    """The stratus layer on or off (``c``), kept within the battlefield limits."""
    return constrain(replace(layer, shown=not layer.shown), BATTLEFIELD_LIMITS)


@dataclass(frozen=True)
class Scene:
    """What the host holds this frame, as far as the director cares."""

    craters: Mapping[Hashable, Vec3] = field(default_factory=dict)  # by (owner, object ID)
    explosions: Mapping[Hashable, Vec3] = field(default_factory=dict)  # target positions, by ID
    stratus: StratusLayer = field(default_factory=StratusLayer)


@dataclass(frozen=True)
class Cue:
    """What the view does this frame; None: nothing."""

    eye: Shot | None = None  # put the eye here
    message: tuple[str, float] | None = None  # show this caption for so many seconds
    screenshot: str | None = None  # photograph the last drawn frame under this caption
    stratus: StratusLayer | None = None  # set the stratus layer to this


@dataclass(frozen=True)
class _Planned:
    caption: str
    shot: Shot
    seconds: float


@dataclass
class _Current:
    caption: str
    shot: Shot
    until: float
    shoot_at: float  # math.inf once photographed


class Director:
    """Queues a shot for each new event and plays them one after another, returning home between."""

    def __init__(
        self,
        centre: tuple[float, float],
        stratus_climb_at: float | None = None,
        *,
        box: Box | None = None,
        ground: GroundHeight | None = None,
    ) -> None:
        self.centre = centre
        self.box = box
        self.ground = ground
        self.home = overview(centre, box, ground)
        self.stratus_climb_at = stratus_climb_at
        self.eye = self.home  # where the director put the eye last (the view starts at home)
        self.photographed: set[str] = set()
        self.climbed_at: float | None = None
        self._placed_frame = 0  # the view's first frame is drawn from home
        self._queue: list[_Planned] = []
        self._current: _Current | None = None
        self._craters: set[Hashable] = set()
        self._explosions: set[Hashable] = set()
        self._grace_until: float | None = None

    @property
    def craters_seen(self) -> int:
        return len(self._craters)

    @property
    def caption(self) -> str | None:
        """The caption of the shot on screen now, or None (home)."""
        return self._current.caption if self._current is not None else None

    # ----- the frame ------------------------------------------------------------------------
    def update(self, now: float, frame: int, scene: Scene, directing: bool = True) -> Cue:
        """The director's cue at time ``now``, after ``frame`` frames have been drawn.

        New events are queued whatever the view's mode; the eye is moved and photographed only
        while ``directing`` (the view's director mode).
        """
        stratus = self._see(now, scene)
        if not directing:
            return Cue(stratus=stratus)
        eye: Shot | None = None
        message: tuple[str, float] | None = None
        shot: str | None = None
        cur = self._current
        if cur is not None and now >= cur.shoot_at and self._drawn(frame):
            if cur.caption not in self.photographed:
                shot = cur.caption
            cur.shoot_at = math.inf
        if cur is not None and now >= cur.until:
            layer = stratus or scene.stratus
            if cur.caption == ENTERING_STRATUS and layer.shown:
                stratus = toggle_stratus(layer)
            self._current = None
            eye = self._place(self.home, frame)
        if self._current is None and self._queue:
            planned = self._queue.pop(0)
            self._current = _Current(
                planned.caption,
                planned.shot,
                now + planned.seconds,
                now + min(SHOT_DELAY_S, planned.seconds / 2),
            )
            eye = self._place(planned.shot, frame)
            message = (planned.caption, planned.seconds)
        if (
            shot is None
            and CLOUDS not in self.photographed
            and now > CLOUDS_AFTER_S
            and self._current is None
            and self._drawn(frame)
        ):
            shot = CLOUDS
        if shot is not None:
            self.photographed.add(shot)
        return Cue(eye=eye, message=message, screenshot=shot, stratus=stratus)

    def _see(self, now: float, scene: Scene) -> StratusLayer | None:
        """Queue shots of what is new; returns the stratus layer if the climb turned it on."""
        for key, location in scene.craters.items():
            if key not in self._craters:
                self._craters.add(key)
                if len(self._craters) <= CRATER_SHOTS:
                    self._queue.append(
                        _Planned(CRATER, close_look(location, 60.0, 25.0, 30.0, self.ground), 2.5)
                    )
        for key, position in scene.explosions.items():
            if key not in self._explosions:
                self._explosions.add(key)
                self._queue.insert(
                    0,
                    _Planned(EXPLOSION, close_look(position, 38.0, 14.0, 200.0, self.ground), 3.0),
                )
        climb_at = self.stratus_climb_at
        if climb_at is None or now < climb_at or self.climbed_at is not None:
            return None
        self.climbed_at = now
        s = scene.stratus
        turned_on = None if s.shown else toggle_stratus(s)
        bottom = (turned_on or s).bottom
        cx, cy = self.centre
        sc = box_scale(self.box)
        below_y, enter_y = cy - 2500.0 * sc, cy - 900.0 * sc
        below_z, enter_z = 250.0, bottom - 120.0
        if self.ground is not None:  # the layer's heights are above sea level, the eye above ground
            below_z += self.ground(cx, below_y)
            enter_z = max(enter_z, self.ground(cx, enter_y) + 50.0)
        self._queue[0:0] = [
            _Planned(
                BELOW_STRATUS,
                Shot((cx, below_y, below_z), (cx, cy + 1500.0 * sc, max(bottom, below_z))),
                2.0,
            ),
            _Planned(
                ENTERING_STRATUS,
                Shot((cx, enter_y, enter_z), (cx, cy + 2000.0 * sc, enter_z + 20.0)),
                2.0,
            ),
        ]
        return turned_on

    def _place(self, shot: Shot, frame: int) -> Shot:
        self.eye = shot
        self._placed_frame = frame
        return shot

    def _drawn(self, frame: int) -> bool:
        """Whether the last drawn frame (``frame - 1``) shows the eye where it is now."""
        return frame - self._placed_frame >= DRAWN_FRAMES

    # ----- the end --------------------------------------------------------------------------
    def pending(self) -> list[str]:
        """Captions queued or on screen that have not been photographed yet."""
        out = [p.caption for p in self._queue if p.caption not in self.photographed]
        if self._current is not None and self._current.caption not in self.photographed:
            out.append(self._current.caption)
        return out

    def finished(self, now: float) -> bool:
        """Called every frame once the exercise is over: whether the view may close now (nothing
        left to photograph, or :data:`GRACE_S` seconds have passed since the first call)."""
        if self._grace_until is None:
            self._grace_until = now + GRACE_S
        return not self.pending() or now >= self._grace_until
