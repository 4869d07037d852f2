"""Dead reckoning against direct numerical integration of the motion it describes."""

from __future__ import annotations

import numpy as np
import pytest

from dynfx.dis.deadreckon import (
    euler_to_matrix,
    extrapolate,
    extrapolate_each,
    matrix_to_euler,
    rotation_matrices,
)

RNG = np.random.default_rng(7)


def integrate(alg: int, p0, o0, v, a, w, dt, steps=4000):  # type: ignore[no-untyped-def]
    """RK4 of dR/dt = -[w]x R (world-to-body), dp/dt = world velocity of the algorithm."""
    r0 = euler_to_matrix(o0)
    k = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    vb = r0 @ v

    def deriv(t: float, r: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        dr = -k @ r
        if alg >= 6:
            vel = r.T @ (vb + (a * t if alg in (8, 9) else 0))
        else:
            vel = v + (a * t if alg in (4, 5) else 0)
        return dr, vel

    h = dt / steps
    r, p = r0.copy(), np.array(p0, float)
    for i in range(steps):
        t = i * h
        k1r, k1p = deriv(t, r)
        k2r, k2p = deriv(t + h / 2, r + h / 2 * k1r)
        k3r, k3p = deriv(t + h / 2, r + h / 2 * k2r)
        k4r, k4p = deriv(t + h, r + h * k3r)
        r = r + h / 6 * (k1r + 2 * k2r + 2 * k3r + k4r)
        p = p + h / 6 * (k1p + 2 * k2p + 2 * k3p + k4p)
    rotates = alg in (3, 4, 7, 8)
    return p, (r if rotates else r0)


@pytest.mark.parametrize("alg", range(2, 10))
@pytest.mark.parametrize("case", range(3))
def test_closed_form_matches_integration(alg: int, case: int) -> None:
    p0 = RNG.normal(0, 1000, 3)
    o0 = RNG.uniform(-1.2, 1.2, 3)
    v = RNG.normal(0, 50, 3)
    a = RNG.normal(0, 5, 3)
    w = RNG.normal(0, 0.8, 3) if case else np.array([0.0, 0.0, 1e-9])
    dt = 2.5
    p, o = extrapolate(alg, p0, o0, v, a, w, dt)
    p_ref, r_ref = integrate(alg, p0, o0, v, a, w, dt)
    assert np.allclose(p, p_ref, atol=1e-6, rtol=1e-9)
    assert np.allclose(euler_to_matrix(o), r_ref, atol=1e-9)


def test_static_and_first_orders() -> None:
    p, o = extrapolate(1, (1, 2, 3), (0.1, 0.2, 0.3), (100, 0, 0), (1, 1, 1), (1, 1, 1), 10.0)
    assert p.tolist() == [1, 2, 3] and np.allclose(o, (0.1, 0.2, 0.3))
    p, o = extrapolate(4, (0, 0, 0), (0, 0, 0), (10, 0, 0), (0, 1, 0), (0, 0, 0.5), 2.0)
    assert np.allclose(p, (20, 2, 0)) and np.allclose(o, (1.0, 0, 0))  # psi grows by w_z dt
    p, o = extrapolate(5, (0, 0, 0), (0.3, 0, 0), (10, 0, 0), (0, 1, 0), (0, 0, 0.5), 2.0)
    assert np.allclose(o, (0.3, 0, 0))


def test_body_turn_is_a_circle_not_a_tangent() -> None:
    # 10 m/s with a 0.5 rad/s yaw rate: radius 20 m; half a turn ends 40 m to the side
    p, o = extrapolate(7, (0, 0, 0), (0, 0, 0), (10, 0, 0), (0, 0, 0), (0, 0, 0.5), np.pi / 0.5)
    assert np.allclose(p, (0, 40, 0), atol=1e-9) and np.isclose(o[0], np.pi)


def test_vectorised_over_entities() -> None:
    n = 50
    p0, o0 = RNG.normal(0, 10, (n, 3)), RNG.uniform(-1, 1, (n, 3))
    v, a, w = RNG.normal(0, 10, (n, 3)), RNG.normal(0, 1, (n, 3)), RNG.normal(0, 1, (n, 3))
    p, o = extrapolate(8, p0, o0, v, a, w, 1.5)
    assert p.shape == (n, 3) and o.shape == (n, 3)
    for i in (0, 17, 49):
        pi, oi = extrapolate(8, p0[i], o0[i], v[i], a[i], w[i], 1.5)
        assert np.allclose(p[i], pi) and np.allclose(o[i], oi)


def test_series_and_closed_form_agree_at_the_switch() -> None:
    w = np.array([0.0, 0.0, 1.0])
    below = rotation_matrices(w * (0.01 - 1e-12), 1.0)
    above = rotation_matrices(w * (0.01 + 1e-12), 1.0)
    for m1, m2 in zip(below, above, strict=True):
        assert np.allclose(m1, m2, atol=1e-12)


def test_euler_round_trip() -> None:
    o = np.array([[0.3, -0.4, 2.0], [-3.0, 1.2, -0.1]])
    assert np.allclose(matrix_to_euler(euler_to_matrix(o)), o)
    m = euler_to_matrix(o)
    assert np.allclose(m @ np.swapaxes(m, -1, -2), np.eye(3))


def test_bad_algorithm_is_local_misuse() -> None:
    with pytest.raises(ValueError):
        extrapolate(10, (0, 0, 0), (0, 0, 0), (0, 0, 0), dt=1.0)


def test_an_enum_member_is_an_algorithm() -> None:
    """Models built in-process hold DeadReckoningAlgorithm members (the default is one); they were
    once refused as 'not 0-9', which crashed the entity table on its own Entity State PDUs."""
    from dynfx.dis.enums import DeadReckoningAlgorithm

    args = ((0, 0, 0), (0, 0, 0), (10.0, 0, 0))
    by_enum = extrapolate(DeadReckoningAlgorithm.FPW, *args, dt=2.0)
    by_int = extrapolate(2, *args, dt=2.0)
    assert np.array_equal(by_enum[0], by_int[0]) and by_enum[0][0] == 20.0
    for bad in (True, 2.0):
        with pytest.raises(ValueError):
            extrapolate(bad, *args, dt=1.0)  # type: ignore[arg-type]


def test_each_entity_by_its_own_algorithm_and_time_as_one_at_a_time() -> None:
    rng = np.random.default_rng(5)
    n = 300
    alg = rng.integers(0, 12, n)  # 0, 1 and 10-11 (remote garbage) stay put
    p0 = rng.normal(0, 1e6, (n, 3))
    o0 = rng.uniform(-1.5, 1.5, (n, 3))
    v, a = rng.normal(0, 50, (n, 3)), rng.normal(0, 5, (n, 3))
    w = rng.normal(0, 0.5, (n, 3)) * (rng.random((n, 1)) < 0.7)  # some not turning at all
    dt = rng.uniform(-0.5, 6.0, n)  # a few before the report: they stay put too
    loc, ori = extrapolate_each(alg, p0, o0, v, a, w, dt)
    for i in range(n):
        k, t = int(alg[i]), float(dt[i])
        if not 2 <= k <= 9 or t <= 0:
            assert np.array_equal(loc[i], p0[i])
            assert np.allclose(ori[i], o0[i], rtol=0, atol=1e-12)  # through a matrix and back
            continue
        want_loc, want_ori = extrapolate(k, p0[i], o0[i], v[i], a[i], w[i], t)
        assert np.allclose(loc[i], want_loc, rtol=0, atol=1e-6), (k, t)
        turned = euler_to_matrix(ori[i]) @ euler_to_matrix(want_ori).T  # compare rotations
        assert np.allclose(turned, np.eye(3), atol=1e-9), (k, t)
