"""Target explosions on the ground: fragments fall on the height field in the target's level
frame, a tilted target's fragments start tilted, and every host gets the same bits."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from dynfx.dis import Detonation
from dynfx.dis.enums import DetonationResult
from dynfx.exercise.blasts import TargetExplosions, fragments_digest
from dynfx.exercise.targets import _BOXES, Target, _box_faces, _face_grid, stand_on
from dynfx.explosions.form import ExplodableForm, GeoSet, Primitive, convert
from dynfx.explosions.physical import advance_to
from dynfx.explosions.pose import all_vertices
from dynfx.terrain.frame import Frame
from dynfx.terrain.heightfield import HeightField

FRAME = Frame()


def tank() -> ExplodableForm:
    """The default target's plated boxes as one quad geo-set."""
    quads = [q for _, c, h, _ in _BOXES for face in _box_faces(c, h) for q in _face_grid(*face)]
    return convert([GeoSet(Primitive.QUADS, np.array(quads, dtype=np.float64).reshape(-1, 3))])


def hill() -> HeightField:
    """A 25 % slope rising north-east around (5000, 5000), 60 m up there."""
    xs = np.arange(4000.0, 6001.0, 20.0)
    z = 60.0 + 0.2 * (xs[None, :] - 5000.0) + 0.15 * (xs[:, None] - 5000.0)
    return HeightField(z, 4000.0, 4000.0, 20.0)


def detonation(target: Target, above: float = 1.0) -> Detonation:
    x, y, z = target.position
    return Detonation(
        firing_entity_id=(1, 2, 1),
        target_entity_id=target.entity,
        munition_id=(1, 2, 5),
        event_id=(1, 2, 9),
        location=FRAME.point_to_ecef((x + 0.3, y - 0.2, z + above)),
        detonation_result=DetonationResult.ENTITY_IMPACT,
    )


def to_world(target: Target, p: np.ndarray) -> np.ndarray:
    h = math.radians(target.heading_deg)
    c, s = math.cos(h), math.sin(h)
    x, y, z = target.position
    return np.stack([x + c * p[:, 0] - s * p[:, 1], y + s * p[:, 0] + c * p[:, 1], z + p[:, 2]], 1)


@pytest.fixture(scope="module")
def form() -> ExplodableForm:
    return tank()


def test_without_a_ground_nothing_changes(form: ExplodableForm) -> None:
    t = Target((1, 100, 1), (5000.0, 5000.0, 0.0), 30.0, "tank")
    plain = TargetExplosions((t,), {"tank": form}, frame=FRAME)
    flat = TargetExplosions(
        (t,), {"tank": form}, frame=FRAME, ground=HeightField.flat(0.0, 0.0, 1e4, 1e4)
    )
    a, b = plain.observe(detonation(t), 0.0), flat.observe(detonation(t), 0.0)
    assert a is not None and b is not None and a.digest == b.digest
    a.state, b.state = (
        advance_to(plain.params, a.state, 15.0),
        advance_to(flat.params, b.state, 15.0),
    )
    assert fragments_digest(a.state) == fragments_digest(b.state)


def test_fragments_come_to_rest_on_the_hill(form: ExplodableForm) -> None:
    ground = hill()
    t = stand_on(Target((1, 100, 1), (5000.0, 5000.0, 0.0), 30.0, "tank"), ground)
    assert t.tilted and t.position[2] == pytest.approx(60.0)
    host = TargetExplosions((t,), {"tank": form}, frame=FRAME, ground=ground)
    ex = host.observe(detonation(t), now=10.0)
    assert ex is not None
    # the intact model stands on the slope: its lowest corners (the tracks) on the ground
    corners = to_world(t, all_vertices(form, ex.state))
    gap = corners[:, 2] - ground.height(corners[:, 0], corners[:, 1])
    assert abs(gap.min()) < 0.01  # standing on it, neither sunk in nor floating
    host.advance(10.0 + 20.0)  # the lifetime: everything is rubble
    s = ex.state
    assert s.settled and s.free.sum() > 20
    w = to_world(t, s.centres[s.free])
    p = host.params
    assert np.allclose(w[:, 2], ground.height(w[:, 0], w[:, 1]) + p.rest_height, atol=1e-6)
    assert (np.abs(w[:, 2] - 60.0) > 1.0).any()  # scattered up and down the hill


def test_same_detonation_same_ground_same_fragments_on_two_hosts(form: ExplodableForm) -> None:
    ground = hill()
    t = stand_on(Target((1, 100, 1), (5000.0, 5000.0, 0.0), 30.0, "tank"), ground)
    a = TargetExplosions((t,), {"tank": form}, frame=FRAME, ground=ground)
    b = TargetExplosions((t,), {"tank": form}, frame=Frame(), ground=hill())
    ea, eb = a.observe(detonation(t), 3.0), b.observe(detonation(t), 99.0)
    assert ea is not None and eb is not None and ea.digest == eb.digest
    level = TargetExplosions(
        (replace(t, pitch_deg=0.0, roll_deg=0.0),), {"tank": form}, frame=FRAME, ground=ground
    )
    el = level.observe(detonation(t), 0.0)
    assert el is not None and el.digest != ea.digest  # the tilt is part of it


def test_the_digest_is_taken_on_the_way_with_the_same_bits(form: ExplodableForm) -> None:
    # a Detonation costs no steps when it arrives (a view would stall a frame on 2 s of them):
    # a host stepping its explosion frame by frame takes the digest as it passes CHECK_S, and
    # it is the digest of stepping there at once; a host that draws nothing stops there
    ground = hill()
    t = stand_on(Target((1, 100, 1), (5000.0, 5000.0, 0.0), 30.0, "tank"), ground)
    at_once = TargetExplosions((t,), {"tank": form}, frame=FRAME, ground=ground)
    view = TargetExplosions((t,), {"tank": form}, frame=FRAME, ground=hill())
    player = TargetExplosions((t,), {"tank": form}, frame=FRAME, ground=hill())
    e0, ev, ep = (h.observe(detonation(t), 5.0) for h in (at_once, view, player))
    assert e0 is not None and ev is not None and ep is not None
    assert ev.state.step == 0 and ev.checked is None
    for k in range(1, 100):  # 30 frames a second (not a whole number of steps a frame)
        view.advance(5.0 + k / 30.0)
        player.advance(5.0 + k / 30.0, past_check=False)
    assert ev.checked is not None and ev.state.step > ev.check_step
    assert ep.checked is not None and ep.state.step == ep.check_step
    assert ev.digest == ep.digest == e0.digest  # e0: read first, stepped from the detonation
