"""The piecewise-exact reduced integrator (tapcore.reduced_exact).

It is checked against analytic facts (restitution, contact duration, free flight), the energy
balance it does not use, exact continuation, and velocity Verlet converging to it at Verlet's
own order.
"""

import math

import numpy as np
import pytest

from tapcore import ColumnParams
from tapcore.errors import SimulationError
from tapcore.reduced import iter_reduced, reduced_model, simulate_reduced
from tapcore.reduced_exact import (
    FREE,
    ReducedExactState,
    iter_reduced_exact,
    simulate_reduced_exact,
)

LAWS = ("walton-braun", "bilinear")


def _drop(p, v_in=0.1, gap=1e-5):
    """One ball (N = 1: mass m, gravity g) falling onto a still floor at ``v_in``."""
    st = ReducedExactState(k=0, t=0.0, Y=p.r + gap, V=-v_in, mode=FREE, a_max=0.0,
                           params=p.values())
    return simulate_reduced_exact(p, 1, record=("ybar",), record_dt=1e-6, state=st)


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("e", (0.3, 0.7, 0.95, 1.0))
def test_exact_restitution_of_one_impact(law, e):
    # g = 1e-9: gravity changes the speed by g t_c / v ~ 1e-12 during the contact.
    p = ColumnParams(N=1, e_f=e, contact_law=law, g=1e-9, a_over_d=0.0, f=1000.0, tau_r=1e-3)
    res = _drop(p)
    (imp,) = res.floor_impacts
    assert imp["v"] / 0.1 == pytest.approx(e, abs=1e-10)


@pytest.mark.parametrize("e", (0.3, 0.95))
def test_exact_contact_lasts_force_time_plus_residual_crossing(e):
    # docs/physics.md: force acts (pi/2)(sqrt(m/K1) + sqrt(m/K2)); the overlap lasts longer by
    # sqrt(m/K1)(1 - e^2)/e, the crossing of the residual overlap at speed e v_in.
    p = ColumnParams(N=1, e_f=e, g=1e-9, a_over_d=0.0, f=1000.0, tau_r=1e-3)
    gap, v_in = 1e-5, 0.1
    res = _drop(p, v_in, gap)
    t_touch = gap / v_in
    s = math.sqrt(p.m / p.K1)
    want = 0.5 * math.pi * (s + s * e) + s * (1 - e * e) / e
    assert res.floor_impacts["t"][0] - t_touch == pytest.approx(want, rel=1e-9)


@pytest.mark.parametrize("eps, touches", ((1e-9, True), (-1e-9, False)))
def test_exact_finds_a_graze_between_samples(eps, touches):
    # A ball at its apex just inside (eps > 0) or outside the floor's apex (a omega^2 > g, so
    # the floor is the sharper parabola): the overlap lasts ~12 us, far shorter than the search
    # interval 0.25/omega (2.7 ms); only the bound on x'' can find it.
    p = ColumnParams(N=1, a_over_d=0.5, f=15.0, tau_r=0.1)
    u_p = 0.5 * p.pulse_duration
    Y0 = p.r + p.a - eps - 0.5 * p.g * u_p**2
    st = ReducedExactState(k=0, t=0.0, Y=Y0, V=p.g * u_p, mode=FREE, a_max=0.0,
                           params=p.values())
    res = simulate_reduced_exact(p, 1, record=(), state=st)
    hit = res.floor_impacts["t"] < p.pulse_duration
    assert hit.sum() == (1 if touches else 0)
    if touches:
        assert res.floor_impacts["t"][hit][0] == pytest.approx(u_p, abs=1e-4)


def test_exact_free_flight_is_a_parabola_at_g():
    p = ColumnParams(N=20)
    res = simulate_reduced_exact(p, 1, record_dt=1e-3)
    t, z = res.t, res.ybar
    flying = (t > res.floor_impacts["t"][0] + 1e-3) & (t < p.T - 1e-3)
    coef = np.polyfit(t[flying], z[flying], 2)
    assert 2 * coef[0] == pytest.approx(-p.g, rel=1e-10)  # z = N Y falls at g


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("a_over_d", (0.5, 1.5))  # 1.5 enters the penalty region (RK4 part)
def test_exact_energy_balance_closes(law, a_over_d):
    # The floor work is integrated separately (Gauss-Legendre); a wrong closed form or event
    # would leave a residual of the order of the energies involved.
    p = ColumnParams(a_over_d=a_over_d, contact_law=law)
    res = simulate_reduced_exact(p, 4, record=())
    assert res.stats["floor_work_abs"] > 0.1 * p.N * p.m * p.g * p.d
    assert res.stats["energy_residual"] < (1e-13 if a_over_d < 1 else 1e-9)
    assert res.stats["dissipated"] > 0


@pytest.mark.parametrize("law", LAWS)
def test_exact_continuation_is_bitwise(law):
    p = ColumnParams(a_over_d=1.5, contact_law=law)
    whole = simulate_reduced_exact(p, 4, record_dt=1e-3)
    first = simulate_reduced_exact(p, 2, record_dt=1e-3)
    second = simulate_reduced_exact(p, 2, record_dt=1e-3, state=first.final_state)
    np.testing.assert_array_equal(whole.tap_samples,
                                  np.concatenate([first.tap_samples, second.tap_samples]))
    np.testing.assert_array_equal(whole.ybar, np.concatenate([first.ybar, second.ybar]))
    chunks = list(iter_reduced_exact(p, 4, record_dt=1e-3))
    np.testing.assert_array_equal(whole.ybar, np.concatenate([c.ybar for c in chunks]))


@pytest.mark.slow
def test_verlet_converges_to_exact_at_second_order():
    # Law A: force continuous (kinks only), floor jumps on step boundaries, so Verlet is second
    # order; its tap sample must approach the exact one as h^2.  Where a kink falls inside a
    # step varies with h, so the order is fitted over a factor 16 in h, not taken pairwise.
    p = ColumnParams()
    exact = simulate_reduced_exact(p, 1, record=()).tap_samples["ybar"][-1]
    stable = reduced_model(p).dt_stable
    fr = np.array([0.004, 0.002, 0.001, 0.0005, 0.00025])
    errs = [abs(simulate_reduced(p, 1, dt=f * stable, record=()).tap_samples["ybar"][-1] - exact)
            for f in fr]
    order = np.polyfit(np.log(fr), np.log(errs), 1)[0]
    assert errs[-1] < 1e-4 * p.d
    assert 1.7 < order < 2.5, (order, errs)


def test_exact_is_a_reduced_model_integrator():
    p = ColumnParams(a_over_d=1.5)
    via = simulate_reduced(p, 2, integrator="exact", record_dt=1e-3)
    direct = simulate_reduced_exact(p, 2, record_dt=1e-3)
    np.testing.assert_array_equal(via.ybar, direct.ybar)
    assert via.model == "reduced" and via.extra["integrator"] == "exact"
    chunks = list(iter_reduced(p, 2, integrator="exact", record_dt=1e-3))
    np.testing.assert_array_equal(np.concatenate([c.ybar for c in chunks]), direct.ybar)


def test_exact_without_penalty_refuses_a_ball_through_the_floor():
    p = ColumnParams(N=20, a_over_d=16.7, f=60.0, K1=1e3, penalty=False, tau_r=0.01)
    with pytest.raises(SimulationError, match="passed through the floor"):
        simulate_reduced_exact(p, 1, record=())


def test_exact_rejects_a_resonant_closed_form():
    p = ColumnParams(N=20)  # the ball (mass N^2 m) resonates at a pulse ColumnParams resolves
    w = math.sqrt(p.K1 / (p.N**2 * p.m))
    with pytest.raises(ValueError, match="omega"):
        simulate_reduced_exact(p.copy(f=w / (2 * math.pi)), 1)
