"""Fragments on a height field: they bounce about the ground's normal and come to rest on the
(deformed) terrain; level terrain gives the plane's very bits; the same terrain, the same bits."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pytest

from dynfx.explosions.batch import ExplosionBatch
from dynfx.explosions.form import ExplodableForm
from dynfx.explosions.physical import (
    EventId,
    FragmentState,
    PhysicalParams,
    Terrain,
    TerrainView,
    advance,
    advance_to,
    detonate,
    flight_step,
    step,
    tilt_quaternion,
)
from dynfx.explosions.pose import all_vertices, fragment_normals, identity, rotate
from dynfx.terrain.craters import CraterShape
from dynfx.terrain.heightfield import HeightField

EVENT = EventId(site=1, application=3001, event_number=42)
ORIGIN = (5000.0, 5000.0, 0.0)
Digest = Callable[[FragmentState], str]
Form = Callable[..., ExplodableForm]


def incline(gx: float = 0.25, gy: float = -0.1, cell: float = 20.0) -> HeightField:
    """A plane ``z = gx (x - 5000) + gy (y - 5000)`` over 4 km around (5000, 5000)."""
    xs = np.arange(3000.0, 7000.0 + cell, cell)
    ys = np.arange(3000.0, 7000.0 + cell, cell)
    z = gx * (xs[None, :] - 5000.0) + gy * (ys[:, None] - 5000.0)
    return HeightField(z, 3000.0, 3000.0, cell)


def world(state: FragmentState, terrain: Terrain) -> np.ndarray:
    """The fragments' centres in terrain ENU metres."""
    v = terrain.view()
    x, y, z = state.centres.T
    return np.stack([v.ox + v.c * x - v.s * y, v.oy + v.s * x + v.c * y, z + v.oz], axis=1)


def test_level_terrain_gives_the_planes_very_bits(grid_form: Form, digest: Digest) -> None:
    form = grid_form(8)
    p = PhysicalParams()
    flat = HeightField.flat(0.0, 0.0, 10_000.0, 10_000.0)
    plane = detonate(form, (0, -1, 1), EVENT, p, ground_z=0.0)
    on_field = detonate(form, (0, -1, 1), EVENT, p, terrain=Terrain(flat, ORIGIN, 30.0))
    assert on_field.ground_z == 0.0
    for t in (0.5, 1.5, 4.0, 12.0):  # in flight, bouncing, resting
        plane, on_field = advance_to(p, plane, t), advance_to(p, on_field, t)
        assert digest(plane) == digest(on_field)
    assert plane.settled


def test_fragments_come_to_rest_on_a_slope_lying_flat_on_it(grid_form: Form) -> None:
    form = grid_form(8)
    p = PhysicalParams()
    ground = incline()
    terrain = Terrain(ground, ORIGIN, 40.0)
    s = detonate(form, (0, -1, 1), EVENT, p, terrain=terrain)
    view = terrain.view()
    lowest = []
    for _ in range(round(12.0 * p.step_hz)):
        s = step(p, s)
        under = view.height(s.centres[:, 0], s.centres[:, 1])
        lowest.append(float((s.centres[:, 2] - under).min()))
    assert min(lowest) >= -1e-9  # never below the ground
    assert s.settled
    moved = s.free
    assert moved.sum() > 10
    under = view.height(s.centres[moved, 0], s.centres[moved, 1])
    assert np.allclose(s.centres[moved, 2], under + p.rest_height)
    w = world(s, terrain)[moved]
    assert np.allclose(w[:, 2], ground.height(w[:, 0], w[:, 1]) + p.rest_height)
    up = view.normal(s.centres[moved, 0], s.centres[moved, 1])
    n = np.concatenate(fragment_normals(form, s))[moved]
    assert np.allclose(np.abs((n * up).sum(axis=1)), 1.0)  # faces along the slope's normal
    corners = all_vertices(form, s).reshape(-1, 3, 3)[moved]
    cz = view.height(corners[..., 0].ravel(), corners[..., 1].ravel()).reshape(-1, 3)
    assert np.allclose(corners[..., 2], cz + p.rest_height, atol=1e-6)  # the plate is on it
    # stepping a settled explosion changes nothing
    assert np.array_equal(advance_to(p, s, 13.0).centres, s.centres)


def test_a_fragment_bounces_about_the_grounds_normal() -> None:
    p = PhysicalParams(air_density=0.0)  # no drag: the numbers are the bounce's alone
    ground = incline(gx=1.0, gy=0.0)  # 45 degrees, rising east
    view = Terrain(ground, ORIGIN).view()
    x = np.array([[0.0, 0.0, 0.001]])
    v = np.array([[0.0, 0.0, -10.0]])
    zero = np.zeros((1, 3))
    args = (x, v, zero, identity(1), identity(1), np.array([[0.0, 0.0, 1.0]]))
    _, v1, *_ = flight_step(p, *args, view, False)
    vin = v[0] - [0.0, 0.0, p.gravity / p.step_hz]
    n = np.array([-1.0, 0.0, 1.0]) / np.sqrt(2.0)
    vn = vin @ n
    want = (vin - vn * n) * (1.0 - p.ground_friction) - p.restitution * vn * n
    assert np.allclose(v1[0], want)
    assert v1[0, 0] < -1.0  # thrown down the slope (west), not straight up
    _, v2, *_ = flight_step(p, *args, 0.0, False)  # the plane: straight up
    assert v2[0, 0] == 0.0 and v2[0, 2] > 0.0


def test_same_detonation_same_terrain_same_bits(grid_form: Form, digest: Digest) -> None:
    form = grid_form(8)
    p = PhysicalParams()

    def run(craters: bool) -> list[str]:
        ground = incline()
        if craters:
            ground.set_crater((1, 2, 3), CraterShape(5002.0, 4999.0, 3.0, 2.5, 1.2))
        s = detonate(form, (0, -1, 1), EVENT, p, terrain=Terrain(ground, ORIGIN, 40.0))
        out = []
        for t in (0.7, 2.0, 12.0):
            s = advance_to(p, s, t)
            out.append(digest(s))
        return out

    assert run(False) == run(False)
    assert run(True) == run(True)
    assert run(True)[-1] != run(False)[-1]  # the crater is under them


def test_fragments_rest_in_a_crater(grid_form: Form) -> None:
    form = grid_form(8)
    p = PhysicalParams()
    ground = HeightField.flat(0.0, 0.0, 10_000.0, 10_000.0, cell=50.0)
    ground.set_crater((1, 2, 3), CraterShape(5000.0, 5000.0, 6.0, 6.0, 2.0))
    terrain = Terrain(ground, ORIGIN, 0.0)
    s = advance_to(p, detonate(form, (0, -1, 1), EVENT, p, terrain=terrain), 15.0)
    w = world(s, terrain)[s.free]
    assert np.allclose(w[:, 2], ground.height(w[:, 0], w[:, 1]) + p.rest_height)
    assert (w[:, 2] < -0.5).any()  # some lie on the crater's floor


def test_a_tilted_model_starts_tilted(grid_form: Form) -> None:
    form = grid_form(4)
    q = tilt_quaternion(20.0, 10.0)
    up = rotate(q[None, :], np.array([[0.0, 0.0, 1.0]]))[0]
    r, pt = np.radians(10.0), np.radians(20.0)  # Panda3D: pitch about +x after roll about +y
    assert np.allclose(up, [np.sin(r), -np.cos(r) * np.sin(pt), np.cos(r) * np.cos(pt)])
    p = PhysicalParams()
    level = detonate(form, (0, -1, 1), EVENT, p, ground_z=0.0)
    tilted = detonate(form, (0, -1, 1), EVENT, p, ground_z=0.0, tilt_deg=(20.0, 10.0))
    assert np.allclose(
        tilted.centres, rotate(np.broadcast_to(q, (len(level.centres), 4)), level.centres)
    )
    assert np.allclose(tilted.orientations, q)
    assert np.array_equal(tilted.normals, level.normals)  # rest normals
    same = detonate(form, (0, -1, 1), EVENT, p, ground_z=0.0, tilt_deg=(0.0, 0.0))
    assert np.array_equal(same.centres, level.centres)
    assert np.array_equal(same.orientations, level.orientations)


def test_a_batch_on_terrain_and_on_the_plane_is_bit_for_bit_as_alone(
    grid_form: Form, digest: Digest
) -> None:
    form = grid_form(5)
    p = PhysicalParams()
    slope, other = incline(), incline(gx=-0.3, gy=0.2)
    setups: list[tuple[int, float, Terrain | None, tuple[float, float]]] = [
        (0, 0.0, None, (0.0, 0.0)),
        (1, 0.25, Terrain(slope, ORIGIN, 40.0), (0.0, 0.0)),
        (2, 0.5, Terrain(slope, (5100.0, 4900.0, -35.0), 200.0), (0.0, 0.0)),
        (3, 0.0, Terrain(other, ORIGIN, 0.0), (5.0, -3.0)),
    ]

    def make(
        k: int, t0: float, terrain: Terrain | None, tilt: tuple[float, float]
    ) -> FragmentState:
        e = EventId(1, 1, k)
        return detonate(form, (0, -1, 1), e, p, time=t0, terrain=terrain, tilt_deg=tilt)

    batch = ExplosionBatch(p)
    handles = [batch.add(make(*m)) for m in setups]
    for t in np.arange(1, 121) / 30:  # four seconds at 30 frames/s
        batch.advance_to(float(t))
    for h, m in zip(handles, setups, strict=True):
        alone = advance_to(p, make(*m), 4.0)
        assert digest(batch.state(h)) == digest(alone)
    assert len(batch.fields) == 2


def test_terrain_view_heights_and_normals_in_the_level_frame() -> None:
    ground = incline(gx=0.5, gy=0.0)
    view = Terrain(ground, (5000.0, 5000.0, 10.0), 90.0).view()  # +y of the frame is west
    x, y = np.array([0.0, 0.0, 3.0]), np.array([0.0, 4.0, 0.0])
    h = view.height(x, y)
    assert h == pytest.approx([-10.0, -10.0 - 0.5 * 4.0, -10.0])  # 4 m west: 2 m lower
    n = view.normal(x, y)
    want = np.array([0.0, 0.5, 1.0]) / np.sqrt(1.25)  # up the slope (east) is the frame's -y
    assert np.allclose(n, want)
    part = view.take(np.array([1]))
    assert part.height(x[1:2], y[1:2]) == pytest.approx(h[1:2])
    per = TerrainView(ground, np.full(3, 5000.0), 5000.0, 10.0, np.zeros(3), np.ones(3))
    assert np.allclose(per.take(np.array([0, 2])).height(x[[0, 2]], y[[0, 2]]), h[[0, 2]])


def test_the_plane_default_is_unchanged(grid_form: Form, digest: Digest) -> None:
    form = grid_form(4)
    p = PhysicalParams()
    a = detonate(form, (0, -1, 1), EVENT, p)
    assert a.terrain is None and a.ground == a.ground_z
    assert digest(advance(p, a, 30)) == digest(advance(p, detonate(form, (0, -1, 1), EVENT, p), 30))
