"""Missiles over a height field: launchers and targets on the ground, arcs lofted over it, and a
flight that meets the ground short of its target -- a ridge in the way -- detonating there."""

from __future__ import annotations

import math
import random
from typing import Any

import numpy as np
import pytest

from dynfx.dis import Detonation, DetonationResult, EntityState, decode_datagram
from dynfx.terrain.craters import CraterShape
from dynfx.terrain.heightfield import HeightField
from dynfx.terrain.missile import launcher_position, plan_flight
from dynfx.terrain.player import Player, PlayerConfig

TM = (1, 1)
HOST = 10
SITE = 1
RIDGE_H, RIDGE_W = 220.0, 120.0  # metres high, Gaussian width (sigma)
ENTITY = (1, 100, 1)


def _wall() -> float:
    return 1_700_000_000.0


def _launcher_xy() -> tuple[float, float]:
    x, y, _ = launcher_position(SITE, HOST, ground=HeightField.flat(0.0, 0.0, 10_000.0, 10_000.0))
    return x, y


def ridge_field(ridge_x: float, cell: float = 50.0) -> HeightField:
    """A plain at 40 m with a north-south Gaussian ridge at ``x = ridge_x``."""
    xs = np.arange(0.0, 10_000.0 + cell, cell)
    ys = np.arange(0.0, 10_000.0 + cell, cell)
    z = 40.0 + RIDGE_H * np.exp(-(((xs - ridge_x) / RIDGE_W) ** 2))
    return HeightField(np.broadcast_to(z, (len(ys), len(xs))), 0.0, 0.0, cell)


def scenario(clearance: float | None) -> tuple[HeightField, float, tuple[float, float], Player]:
    """A player whose launcher sits 1.5 km from a ridge, aiming at a target 1.5 km behind it."""
    lx, ly = _launcher_xy()
    side = 1.0 if lx < 5000.0 else -1.0
    ridge_x = lx + side * 1500.0
    target = (lx + side * 3000.0, ly)
    ground = ridge_field(ridge_x)

    def aim(rng: random.Random, launcher: Any, shot: int) -> tuple[Any, Any]:
        return (target[0], target[1], 0.0), ENTITY

    cfg = PlayerConfig(SITE, HOST, TM, auto_fire=True, max_missiles=1, aim=aim, clearance=clearance)
    return ground, ridge_x, target, Player(cfg, wall=_wall, ground=ground)


def fly(p: Player, until: float = 120.0, during: Any = None) -> list[Any]:
    """Run the player alone on its timers; every PDU it sends."""
    pdus: list[Any] = []
    t = 0.0
    while t <= until:
        t = p.next_timer() or t
        p.handle_timer(t)
        if during is not None:
            during(p, t)
        pdus += [
            getattr(it, "pdu", None) for d, _ in p.datagrams_to_send(t) for it in decode_datagram(d)
        ]
        if any(type(x) is Detonation for x in pdus):
            break
    return pdus


def never_below(p: Player, ground: HeightField, pdus: list[Any], number: int) -> None:
    """Neither the flight nor any of its Entity State PDUs is ever under the ground."""
    es = [x for x in pdus if type(x) is EntityState and x.entity_id[2] == number]
    assert len(es) >= 3
    pts = np.array([p.frame.point_from_ecef(x.location) for x in es])
    assert (pts[:, 2] >= ground.height(pts[:, 0], pts[:, 1]) - 1e-6).all()


def test_a_low_arc_across_a_ridge_detonates_on_the_ridge() -> None:
    ground, ridge_x, target, p = scenario(clearance=None)
    launcher = p.launcher
    assert launcher[2] == pytest.approx(float(ground.height([launcher[0]], [launcher[1]])[0]))
    pdus = fly(p)
    (det,) = [x for x in pdus if type(x) is Detonation]
    x, y, z = p.frame.point_from_ecef(det.location)
    assert abs(z - float(ground.height([x], [y])[0])) < 0.1  # on the ground
    lo, hi = sorted((launcher[0], target[0]))
    assert lo < x < hi and abs(y - target[1]) < 1.0
    assert abs(x - ridge_x) < 2.5 * RIDGE_W and z > 40.0 + 0.2 * RIDGE_H  # on the ridge's flank
    assert abs(x - launcher[0]) < abs(ridge_x - launcher[0])  # the near side
    assert det.detonation_result == DetonationResult.GROUND_IMPACT
    assert det.target_entity_id == (0, 0, 0)  # it never reached the target
    assert p.detonations == [(x, y, z)] or math.dist(p.detonations[0], (x, y, z)) < 1e-3
    never_below(p, ground, pdus, det.munition_id[2])


def test_a_lofted_arc_clears_the_ridge_and_hits_the_target() -> None:
    ground, _, target, p = scenario(clearance=30.0)
    pdus = fly(p)
    (det,) = [x for x in pdus if type(x) is Detonation]
    x, y, z = p.frame.point_from_ecef(det.location)
    tz = float(ground.height([target[0]], [target[1]])[0])
    assert math.dist((x, y, z), (target[0], target[1], tz)) < 0.01
    assert det.detonation_result == DetonationResult.ENTITY_IMPACT
    assert det.target_entity_id == ENTITY
    never_below(p, ground, pdus, det.munition_id[2])


def test_the_flight_is_never_below_the_ground() -> None:
    for clearance in (None, 30.0):
        ground, _, _, p = scenario(clearance)
        p.handle_timer(0.0)
        f = p.flight
        assert f is not None
        s = np.linspace(f.launched, f.lands, 4001)
        pts = np.array([f.position(float(t)) for t in s])
        assert (pts[:, 2] >= ground.height(pts[:, 0], pts[:, 1]) - 1e-6).all()


def test_ground_rising_during_the_flight_stops_it_early() -> None:
    """The path is checked again as it is flown: a mound made after the launch stops it."""
    ground, _, target, p = scenario(clearance=30.0)
    made: list[float] = []

    def raise_mound(pl: Player, t: float) -> None:
        f = pl.flight
        if f is not None and not made and t > f.launched:
            mx = f.p0[0] + 0.7 * (f.target[0] - f.p0[0])
            mz = f.position(f.launched + 0.7 * f.duration)[2]
            # a "crater" of negative depth: a mound whose top is above the arc there
            shape = CraterShape(mx, f.target[1], 80.0, 80.0, -(mz - 40.0 + 60.0))
            ground.set_crater((9, 9, 9), shape)
            made.append(mx)

    pdus = fly(p, during=raise_mound)
    (det,) = [x for x in pdus if type(x) is Detonation]
    x, y, z = p.frame.point_from_ecef(det.location)
    assert made and abs(x - made[0]) < 200.0
    assert abs(z - float(ground.height([x], [y])[0])) < 0.1
    assert det.detonation_result == DetonationResult.GROUND_IMPACT


def test_on_flat_ground_missiles_land_where_they_did_without_a_ground() -> None:
    def shots(ground: HeightField | None) -> list[tuple[Any, ...]]:
        def aim(rng: random.Random, launcher: Any, shot: int) -> tuple[Any, Any]:
            return ((4000.0, 6000.0, 1.0), ENTITY) if shot == 0 else (None, None)

        cfg = PlayerConfig(
            SITE, HOST, TM, auto_fire=True, max_missiles=3, fire_interval=1.0, aim=aim, seed=4
        )
        p = Player(cfg, wall=_wall, ground=ground)
        out: list[tuple[Any, ...]] = []
        t = 0.0
        while len(out) < 3 and t < 200.0:
            t = p.next_timer() or t
            p.handle_timer(t)
            for d, _ in p.datagrams_to_send(t):
                for it in decode_datagram(d):
                    if type(it.pdu) is Detonation:  # type: ignore[union-attr]
                        det = it.pdu  # type: ignore[union-attr]
                        loc = p.frame.point_from_ecef(det.location)
                        out.append((loc, det.detonation_result, det.target_entity_id, p.launcher))
        return out

    flat, bare = shots(HeightField.flat(0.0, 0.0, 10_000.0, 10_000.0)), shots(None)
    assert len(flat) == len(bare) == 3
    for (a, ra, ea, la), (b, rb, eb, lb) in zip(flat, bare, strict=True):
        assert la == lb and ra == rb and ea == eb
        assert math.dist(a, b) < 1e-3
    assert flat[0][1] == DetonationResult.ENTITY_IMPACT
    assert math.dist(flat[0][0], (4000.0, 6000.0, 1.0)) < 1e-6


def test_launchers_and_random_targets_stand_on_land() -> None:
    # a coast: the western 60 % of the box is sea (elevation -20 m), the rest land at +30 m
    xs = np.arange(101) * 100.0
    z = np.where(xs < 6000.0, -20.0, 30.0)[None, :].repeat(101, axis=0)
    sea = HeightField(z.astype(np.float32), 0.0, 0.0, 100.0)
    for host in range(1, 30):
        x, y, _ = launcher_position(1, host, ground=sea)
        assert float(sea.elevation(x, y)) >= 0.0, (host, x)
    rng = random.Random(4)
    for n in range(30):
        f = plan_flight(rng, (8000.0, 5000.0, 30.0), 0.0, n, n, ground=sea)
        assert float(sea.elevation(f.target[0], f.target[1])) >= 0.0, f.target
