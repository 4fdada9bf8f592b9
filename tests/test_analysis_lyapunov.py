"""Lyapunov exponents: the map's sum rule ln e, the analytic Jacobian at a stable period-1 point,
a converged positive exponent in a chaotic band, -inf (never NaN) when locked, and the Benettin
sign against classify for the hard ball and the reduced model."""

import math

import numpy as np
import pytest

from tapcore import ColumnParams, models
from tapcore.analysis import classify_taps, lyapunov, period1_state
from tapcore.analysis.lyapunov import map_lyapunov
from tapcore.impact_map import impact_map_lyapunov

OMEGA_T = 28.274333882308138  # f = 10 Hz, tau_r = 0.4 s (docs/physics.md's example)


def _period1(gamma, e, omega_T=OMEGA_T):
    """docs/physics.md: v* = omega T, cos theta* = omega T (1 - e)/gamma; Jacobian eigenvalues."""
    theta = math.acos(omega_T * (1 - e) / gamma)
    k = -gamma * math.sin(theta)
    J = np.array([[1.0, 1.0], [k, e + k]])
    return theta, np.sort(np.log(np.abs(np.linalg.eigvals(J))))[::-1]


@pytest.mark.parametrize("gamma", [1.6, 3.0, 4.1])  # real (1.6) and complex eigenvalues
def test_map_exponents_at_stable_period_1_equal_the_analytic_jacobian(gamma):
    e = 0.95
    theta, expected = _period1(gamma, e)
    r = map_lyapunov(gamma, e, OMEGA_T, n=20000, transient=0, theta0=theta, v0=OMEGA_T)
    assert not r.locked
    np.testing.assert_allclose(r.exponents, expected, atol=2e-4)
    assert sum(r.exponents) == pytest.approx(math.log(e), abs=1e-8)


@pytest.mark.parametrize("gamma,e,v0", [(4.3, 0.95, OMEGA_T),  # period 2
                                        (6.2, 0.8, OMEGA_T),  # period 1
                                        (3.5, 1.0, 10 * OMEGA_T)])  # chaotic
def test_map_exponents_sum_to_ln_e_on_orbits_that_never_rest(gamma, e, v0):
    theta = 0.3 if e == 1.0 else _period1(gamma, e)[0] * 1.001
    r = map_lyapunov(gamma, e, OMEGA_T, n=20000, transient=1000, theta0=theta, v0=v0)
    assert not r.locked
    assert sum(r.exponents) == pytest.approx(math.log(e), abs=1e-8)
    # The map module's own vectorised exponents agree.
    np.testing.assert_allclose(impact_map_lyapunov(gamma, e, OMEGA_T, 20000, theta0=theta,
                                                   v0=v0, transient=1000),
                               r.exponents, rtol=1e-12)


def test_map_largest_exponent_is_positive_and_converged_in_a_chaotic_band():
    """The band: e_f = 1 (the paper's Fig. 3 floor), omega T = 28.27, gamma in [3, 3.75],
    started high (v0 = 10 omega T).  With e < 1 the rest and ride rules end every chaotic
    orbit we found in a relaunch within ~10-1000 iterates (a chaotic transient, then -inf)."""
    base = ColumnParams(f=10.0, e_f=1.0, e_p=1.0)
    for gamma in (3.0, 3.25, 3.5, 3.75):
        r = lyapunov("map", base, gamma=gamma, n=100000, transient=1000, theta0=0.3,
                     v0=10 * OMEGA_T)
        assert not r.locked and r.largest > 0.15
        run = r.running[:, 0]
        assert abs(run[-1] - run[49999]) < 0.01  # converged: second half moves it < 0.01
        assert r.drift < 0.01


def test_locked_map_orbit_is_minus_infinity_with_a_reason():
    r = lyapunov("map", ColumnParams(f=10.0), gamma=5.0, n=20000)
    assert r.locked and r.exponents == (-math.inf, -math.inf)
    assert "locked" in r.reason and "relaunch" in r.reason
    assert not np.isnan(r.running).any()


# -- Benettin for the simulated models ---------------------------------------------------------
# N = 4 (the ball feels g/4), f = 10 Hz: at a/d = 0.025 it comes to rest before every tap; at
# a/d = 0.125 it bounces irregularly.
N, REST, CHAOS = 4, 0.025, 0.125


def _classified(model, a):
    p = ColumnParams(N=N, f=10.0, a_over_d=a)
    res = models.model(model, p).simulate(120)
    tail = res.tap_samples[-100:]
    return p, classify_taps(model, p, tail)


@pytest.mark.slow
@pytest.mark.parametrize("model", ["hard_ball", "reduced"])
def test_benettin_sign_agrees_with_classify(model):
    p, c = _classified(model, REST)
    r = lyapunov(model, p, n=40, transient=20)
    assert c.kind == "rest" and r.largest < 0
    p, c = _classified(model, CHAOS)
    r = lyapunov(model, p, n=60, transient=20)
    assert c.kind == "chaotic" and r.largest > 0.3
    assert not np.isnan(r.running).any()


def test_hard_ball_at_rest_is_locked_minus_infinity():
    r = lyapunov("hard_ball", ColumnParams(N=N, f=10.0, a_over_d=REST), n=20, transient=5)
    assert r.locked and r.largest == -math.inf and "coincide" in r.reason


def test_benettin_separation_is_checked():
    with pytest.raises(ValueError, match="delta0"):
        lyapunov("reduced", ColumnParams(N=1), delta0=2.0)


@pytest.mark.slow
def test_dem_benettin_sign_agrees_with_classify_at_figs_1_and_2():
    """The paper's claim at N = 20: Fig. 1 (a/d = 0.5) periodic, Fig. 2 (a/d = 1.5) irregular.
    Measured: Fig. 1 settles before every tap (rest, period 1); after the alignment tap (~ +5:
    the random start excites the column's internal modes) its taps average ~ -0.3; Fig. 2 stays
    near +5.4 per tap."""
    for a, kind, n, sign in [(0.5, "rest", 40, -1), (1.5, "chaotic", 20, +1)]:
        p = ColumnParams(a_over_d=a)
        res = models.model("dem", p).simulate(60)
        tail = res.tap_samples[-40:]
        c = classify_taps("dem", p, tail)
        r = lyapunov("dem", p, n=n, transient=0, state=res.final_state)
        assert c.kind == kind and np.sign(r.largest) == sign


def test_hard_ball_on_its_period_1_orbit_is_periodic_with_a_negative_exponent():
    """Seeded on the map's v = omega T orbit (N = 1, f = 10 Hz, gamma = 2.5 inside docs/physics.md's
    window 1.41-4.15), the exact ball settles on one bounce per tap; the exponent is negative
    (measured ~ -0.045 per tap; the high-bounce map gives ln sqrt(e) = -0.026)."""
    p = ColumnParams(N=1, f=10.0, a_over_d=0.16)
    res = models.model("hard_ball", p).simulate(400, state=period1_state("hard_ball", p))
    c = classify_taps("hard_ball", p, res.tap_samples[-100:])
    assert (c.kind, c.period) == ("periodic", 1)
    assert len(res.floor_impacts) == 400  # one impact per tap, never at rest
    r = lyapunov("hard_ball", p, n=200, transient=0, state=res.final_state)
    assert not r.locked and -0.1 < r.largest < -0.01


@pytest.mark.parametrize("model", ["hard_ball", "reduced"])
def test_long_flights_classify_chaotic_with_a_positive_exponent(model):
    """N = 20, f = 15 Hz, a/d = 1.5 (Fig. 2's tap on the g/N ball): flights last several taps,
    so ybar(kT) is smooth and the 0-1 test must read w (see classify_taps)."""
    p = ColumnParams(a_over_d=1.5)
    res = models.model(model, p).simulate(300)
    c = classify_taps(model, p, res.tap_samples[-200:])
    r = lyapunov(model, p, n=100, transient=0, state=res.final_state)
    assert c.kind == "chaotic" and r.largest > 0
