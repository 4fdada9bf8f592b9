"""The impact map (eqs. 13-14) with the rest and ride rules: analytic fixed points, thresholds,
Lyapunov exponents, the rules themselves, and a slow plain-Python reference."""

import math

import numpy as np
import pytest

from tapcore.impact_map import (
    RELAUNCH_TAP_END,
    RELAUNCH_TAP_START,
    V_RIDE,
    impact_map_jacobian,
    impact_map_lyapunov,
    impact_map_orbit,
    map_step,
)

# (e, omega T, m): docs/physics.md's example first (f = 10 Hz, tau_r = 0.4 s), then others.
CASES = [(0.95, 28.274, 1), (0.8, 28.274, 1), (0.95, 2 * math.pi * 15 * (1 / 30 + 0.4), 2),
         (0.5, 12.0, 1), (0.9, 20.0, 3)]


def period1(e, omega_T, m, gamma):
    """docs/physics.md: v = m omega T, cos theta* = m omega T (1 - e)/gamma."""
    v = m * omega_T
    return math.acos(v * (1 - e) / gamma), v


def thresholds(e, omega_T, m):
    c = m * omega_T * (1 - e)
    return c, math.sqrt(c * c + 4 * (1 + e) ** 2)


def naive_step(theta, v, gamma, e, omega_T):
    """The rules as written in the module docstring, in plain Python."""
    if math.pi <= theta and e < 1 and theta + v / (1 - e) < omega_T:
        return 0.0, gamma, 1
    s = (theta + v) % omega_T
    if s <= math.pi:
        v_next = e * v + gamma * math.cos(s)
        if v_next <= V_RIDE:
            return math.pi, e * gamma / (1 + e), 2
        return s, v_next, 0
    return s, e * v, 0


def test_physics_md_example_thresholds():
    lo, hi = thresholds(0.95, 28.274, 1)
    assert lo == pytest.approx(1.4137, abs=1e-4) and hi == pytest.approx(4.1483, abs=1e-4)


@pytest.mark.parametrize("e,omega_T,m", CASES)
def test_period1_fixed_point_is_exact(e, omega_T, m):
    lo, hi = thresholds(e, omega_T, m)
    gamma = 0.5 * (lo + hi)
    theta, v = period1(e, omega_T, m, gamma)
    t1, v1, kind = map_step(theta, v, gamma, e, omega_T)
    assert kind == 0
    assert t1 == pytest.approx(theta, abs=1e-12) and v1 == pytest.approx(v, rel=1e-12)


@pytest.mark.parametrize("e,omega_T,m", CASES)
def test_period_doubling_at_the_analytic_threshold(e, omega_T, m):
    _, hi = thresholds(e, omega_T, m)
    # Seed near the fixed point: the physical start does not reach it.
    below, above = hi * (1 - 0.01), hi * (1 + 0.01)
    theta, v = period1(e, omega_T, m, below)
    t, _ = impact_map_orbit(below, e, omega_T, 40000, theta0=theta + 1e-3, v0=v)
    assert np.abs(t[-100:] - theta).max() < 1e-8  # period 1 just below
    theta, v = period1(e, omega_T, m, above)
    t, _ = impact_map_orbit(above, e, omega_T, 40000, theta0=theta + 1e-3, v0=v)
    tail = t[-100:]
    assert np.abs(tail[2:] - tail[:-2]).max() < 1e-8  # period 2 just above ...
    assert np.abs(tail[1:] - tail[:-1]).min() > 1e-3  # ... and not period 1


@pytest.mark.parametrize("e,omega_T,m", CASES)
def test_period1_unstable_below_lower_threshold(e, omega_T, m):
    lo, _ = thresholds(e, omega_T, m)
    # Below c_m, cos theta* would exceed 1: no period-m orbit exists; just above it, it does.
    assert m * omega_T * (1 - e) / (0.99 * lo) > 1
    theta, v = period1(e, omega_T, m, 1.05 * lo)
    t, _ = impact_map_orbit(1.05 * lo, e, omega_T, 40000, theta0=theta + 1e-4, v0=v)
    assert np.abs(t[-100:] - theta).max() < 1e-8


@pytest.mark.parametrize("gamma", [1e-5, 1e-3, 0.05, 0.5, 1.3])
@pytest.mark.parametrize("e", [0.5, 0.95])
def test_small_gamma_relaunches_every_tap(gamma, e):
    omega_T = 28.274
    t, v = impact_map_orbit(gamma, e, omega_T, 2_000_000)
    relaunch = np.flatnonzero((t == 0.0) & (v == gamma))
    # It never stalls: the ball comes to rest and is relaunched again and again, and since a
    # relaunch forgets the state, the gaps between relaunches are all equal.
    assert relaunch.size >= 3
    assert np.unique(np.diff(relaunch)).size == 1


def test_elastic_ball_never_rests_but_keeps_moving():
    t, v = impact_map_orbit(0.5, 1.0, 28.274, 200000)
    assert not np.any((t == 0.0) & (v == 0.5))  # e = 1: no kind-1 relaunch
    assert np.sum(np.diff(t) < 0) > 100  # the phase wraps: it passes tap after tap


def test_rest_rule_and_its_boundary():
    gamma, e, omega_T = 3.0, 0.9, 28.0
    theta, v = 20.0, 0.7  # accumulation at 20 + 7 = 27 < 28: comes to rest
    assert map_step(theta, v, gamma, e, omega_T) == (0.0, gamma, RELAUNCH_TAP_START)
    theta, v = 20.0, 0.9  # accumulation at 29 > 28: the next impact is ordinary
    t1, v1, kind = map_step(theta, v, gamma, e, omega_T)
    assert kind == 0 and t1 == pytest.approx(20.9) and v1 == pytest.approx(e * 0.9)
    assert map_step(20.0, 1e-6, gamma, 1.0, omega_T)[2] == 0  # e = 1 never rests


def test_ride_rule_when_floor_falls_faster():
    gamma, e, omega_T = 3.0, 0.9, 28.0
    # Lands at 2.5 (cos < 0) with e v + gamma cos(2.5) < 0: rides to the tap end.
    t1, v1, kind = map_step(2.4, 0.1, gamma, e, omega_T)
    assert kind == RELAUNCH_TAP_END and t1 == math.pi and v1 == pytest.approx(e * gamma / (1 + e))


def test_huge_gamma_stays_reduced_and_finite():
    for gamma in (1e6, 1e12):
        t, v = impact_map_orbit(gamma, 0.95, 28.274, 5000, theta0=1.0, v0=gamma)
        assert np.all((t >= 0) & (t < 28.274)) and np.isfinite(v).all()


def test_orbit_equals_plain_python_reference():
    rng = np.random.default_rng(1)
    for _ in range(40):
        gamma, e, omega_T = rng.uniform(0, 8), rng.uniform(0.3, 1.0), rng.uniform(4, 40)
        theta, v = rng.uniform(0, omega_T), rng.uniform(0, 2 * omega_T)
        t, vv = impact_map_orbit(gamma, e, omega_T, 15, theta0=theta, v0=v)
        for k in range(15):
            theta, v, _ = naive_step(theta, v, gamma, e, omega_T)
            assert t[k] == pytest.approx(theta, rel=1e-7, abs=1e-9)
            assert vv[k] == pytest.approx(v, rel=1e-7, abs=1e-9)


def test_vectorised_rows_equal_scalar_runs():
    # Six rows: one interleaved block of four and two left over.
    gammas = np.array([0.3, 2.0, 4.3, 9.0, 4.25, 1e-3])
    e = np.array([0.95, 0.8, 0.95, 0.5, 0.95, 1.0])
    t, v = impact_map_orbit(gammas, e, 28.274, 500, theta0=0.7, v0=28.274)
    assert t.shape == v.shape == (6, 500)
    t2, _ = impact_map_orbit(gammas.reshape(2, 3), e.reshape(2, 3), 28.274, 500, theta0=0.7,
                             v0=28.274)
    np.testing.assert_array_equal(t2.reshape(6, 500), t)
    for i in range(6):
        ts, vs = impact_map_orbit(gammas[i], e[i], 28.274, 500, theta0=0.7, v0=28.274)
        np.testing.assert_array_equal(t[i], ts)
        np.testing.assert_array_equal(v[i], vs)


def test_jacobian_matches_finite_differences_and_has_det_e():
    gamma, e, omega_T = 3.0, 0.9, 28.0
    theta, v = 27.5, 1.8  # lands at 1.3, inside the pulse
    t1, _, _ = map_step(theta, v, gamma, e, omega_T)
    J = impact_map_jacobian(t1, gamma, e, omega_T)
    h = 1e-6
    fd = np.empty((2, 2))
    for j, (dt, dv) in enumerate([(h, 0), (0, h)]):
        p = np.array(map_step(theta + dt, v + dv, gamma, e, omega_T)[:2])
        m = np.array(map_step(theta - dt, v - dv, gamma, e, omega_T)[:2])
        fd[:, j] = (p - m) / (2 * h)
    np.testing.assert_allclose(J, fd, atol=1e-7)
    assert np.linalg.det(J) == pytest.approx(e)
    assert np.array_equal(impact_map_jacobian(20.0, gamma, e, omega_T), [[1, 1], [0, e]])


# Period 1, period 2, and two chaotic orbits that never come to rest in 1e5 iterates.
@pytest.mark.parametrize("e,gamma,chaotic", [
    (0.95, 4.1, False), (0.95, 4.2, False), (0.95, 4.273, True), (0.8, 7.269, True)])
def test_lyapunov_exponents_sum_to_ln_e(e, gamma, chaotic):
    omega_T = 28.274
    theta, _ = period1(e, omega_T, 1, gamma)
    l1, l2 = impact_map_lyapunov(gamma, e, omega_T, 100000, theta0=theta, v0=omega_T)
    assert np.isfinite([l1, l2]).all()
    assert l1 + l2 == pytest.approx(math.log(e), abs=1e-8)
    assert (l1 > 0.1) == chaotic


@pytest.mark.parametrize("gamma", [2.0, 4.1])  # complex and real eigenvalues
def test_lyapunov_at_stable_fixed_point_is_log_eigenvalues(gamma):
    e, omega_T = 0.95, 28.274
    theta, v = period1(e, omega_T, 1, gamma)
    expected = np.sort(np.log(np.abs(np.linalg.eigvals(
        impact_map_jacobian(theta, gamma, e, omega_T)))))[::-1]
    l1, l2 = impact_map_lyapunov(gamma, e, omega_T, 200000, theta0=theta, v0=v, transient=0)
    np.testing.assert_allclose([l1, l2], expected, atol=2e-4)


def test_lyapunov_of_a_relaunching_orbit_is_minus_inf():
    l1, l2 = impact_map_lyapunov(np.array([0.5, 1.0]), 0.95, 28.274, 1000)
    assert np.all(l1 == -np.inf) and np.all(l2 == -np.inf)


@pytest.mark.parametrize("kw,name", [
    ({"gamma": -1.0}, "gamma"), ({"e": 0.0}, "e"), ({"e": 1.2}, "e"),
    ({"omega_T": 3.0}, "omega_T"), ({"gamma": np.nan}, "gamma"), ({"n": -1}, "n"),
    ({"theta0": 1.0}, "theta0"), ({"v0": -1.0}, "v0")])
def test_bad_input_names_the_parameter(kw, name):
    args = {"gamma": 2.0, "e": 0.9, "omega_T": 28.0, "n": 10}
    args.update(kw)
    with pytest.raises(ValueError, match=name):
        impact_map_orbit(**args)


def test_tau_r_zero_omega_T_accepted_despite_rounding():
    from tapcore import ColumnParams

    p = ColumnParams(tau_r=0.0)
    theta, v = impact_map_orbit(p.gamma, p.e_f, p.omega_T, 50)
    assert np.all((theta >= 0) & (theta < np.pi)) and np.all(np.isfinite(v))
    l1, l2 = impact_map_lyapunov(p.gamma, p.e_f, p.omega_T, 200, transient=10)
    assert not (np.isnan(l1) or np.isnan(l2))
    with pytest.raises(ValueError, match="omega_T"):
        impact_map_orbit(1.0, 0.9, 3.0, 5)
