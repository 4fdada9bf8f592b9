"""Stiff and extreme cases: each ends in a result whose diagnostics are within
the bounds below, or in a clear error.

Documented bounds for a finished DEM run:

- no sphere passes another or the floor: every recorded gap ``y_{i+1} - y_i`` and
  ``y_1 - y_0(t)`` stays positive, and ``max_overlap`` (over ``d``) stays below 1 (a pair's
  centres meet at overlap ``d``, the floor's at ``r = d/2``);
- the energy balances: ``energy_residual`` (over the absolute floor work) below ``1e-3``; below
  ``2e-3`` for law B, whose stiffness switch lags a turning point by up to a step (first order;
  its default step shrinks with ``eps`` to keep it near 1e-3: measured 1.3e-3 at ``e = 0.05``);
  below ``3e-2`` when the penalty acts, whose dissipation is booked by a first-order rectangle
  rule (measured 1.5e-2 at the default step in the violent case here, falling as ``dt``);
- a take-off never faster than the floor can throw a sphere, ``(1 + e_f) a omega``.

Otherwise a ``ValueError`` before any work (a step above the stability limit, quoting it) or a
``SimulationError`` (a sphere through the floor with the penalty off).  Runs are kept short: one
tap with a shortened rest, at the model's default (coarse but stable) step.
"""

import math

import numpy as np
import pytest

from tapcore import ColumnParams
from tapcore.dem import simulate_dem
from tapcore.errors import SimulationError
from tapcore.floor import floor_position
from tapcore.impact_map import impact_map_lyapunov, impact_map_orbit, map_step, reduce_phase
from tapcore.reduced import simulate_reduced
from tapcore.reduced_exact import simulate_reduced_exact

RESIDUAL = 1e-3
RESIDUAL_LAW_B = 2e-3
RESIDUAL_PENALTY = 3e-2


def _run(taps=1, dt=None, record_dt=None, integrator="verlet", **kw):
    p = ColumnParams(**{"tau_r": 0.02, **kw})
    res = simulate_dem(p, taps, dt=dt, record=("ybar", "positions"), record_dt=record_dt,
                       integrator=integrator)
    return p, res


def _check_bounds(p, res, residual=RESIDUAL):
    """The documented bounds; returns the smallest gap over d."""
    y = res.positions
    floor_gap = y[:, 0] - floor_position(res.t, p.a, p.omega, p.T)
    gaps = np.diff(y, axis=1) if p.N > 1 else np.full((len(y), 1), np.inf)
    assert floor_gap.min() > 0, "sphere 1 passed the floor"
    assert gaps.min() > 0, "a sphere passed its neighbour"
    assert 0 <= res.stats["max_overlap"] < 1
    assert res.stats["energy_residual"] < residual
    if len(res.floor_impacts):
        assert res.floor_impacts["v"].max() <= (1 + p.e_f) * p.a * p.omega * (1 + 1e-3) + 1e-9
    assert np.isfinite(res.ybar).all()
    return min(floor_gap.min(), gaps.min()) / p.d


# ----------------------------------------------------------------------------- stiffness
@pytest.mark.parametrize("K1", (1e2, 1e4, 1e6, 1e9))
def test_K1_from_1e2_to_1e9(K1):
    p, res = _run(N=10, K1=K1, record_dt=2e-4)
    _check_bounds(p, res)
    # the static column's overlaps scale as 1/K1: N m g / K1 at the floor at t = 0
    assert p.r - res.positions[0, 0] == pytest.approx(p.N * p.m * p.g / K1, rel=1e-9)
    assert res.stats["dt"] <= p.dt_stable
    # the reduced model's exact integrator: same bounds, and a balance at round-off (1e-8 where
    # K1 = 1e2 rests in the penalty region, integrated by RK4)
    red = simulate_reduced_exact(p, 1, record=())
    assert 0 < red.stats["max_overlap"] < 0.5
    assert red.stats["energy_residual"] < 1e-8


def test_step_above_the_limit_is_refused_with_the_limit_quoted():
    p = ColumnParams(K1=1e9)
    with pytest.raises(ValueError, match=f"{p.dt_stable:.6g}"):
        simulate_dem(p, 1, dt=1.01 * p.dt_stable)


def test_small_e_stiff_unloading_is_refused_at_a_step_chosen_from_K1():
    # e = 0.05: K2 = 400 K1 and dt_stable = e sqrt(m/K1); 0.2 sqrt(m/K1) is stable for e = 0.95
    # (dt_stable ~ 0.95 sqrt(m/K1)) but not here.
    soft, stiff = ColumnParams(), ColumnParams(e_p=0.05, e_f=0.05)
    dt = 0.2 * math.sqrt(soft.m / soft.K1)
    assert stiff.K2_pair == pytest.approx(400 * stiff.K1)
    simulate_dem(soft.copy(tau_r=0.0), 0, dt=dt)
    with pytest.raises(ValueError, match="stability limit"):
        simulate_dem(stiff, 1, dt=dt)


@pytest.mark.parametrize("law", ("walton-braun", "bilinear"))
def test_e_005_runs_within_bounds_and_dissipates(law):
    p, res = _run(N=10, e_p=0.05, e_f=0.05, contact_law=law, record_dt=2e-4)
    _check_bounds(p, res, RESIDUAL if law == "walton-braun" else RESIDUAL_LAW_B)
    assert res.stats["dissipated"] > 0.5 * res.stats["floor_work_abs"] * 0.1


@pytest.mark.parametrize("law", ("walton-braun", "bilinear"))
def test_e_1_dissipates_nothing(law):
    # Elastic contacts: no loss at all (no penalty acts at this gentle tap), so the floor's work
    # is all in the column's energy.
    p, res = _run(N=10, e_p=1.0, e_f=1.0, contact_law=law, record_dt=2e-4)
    _check_bounds(p, res)
    assert res.stats["dissipated"] == 0.0
    assert res.stats["floor_work"] > 0


# ----------------------------------------------------------------------------- size
def test_N_1_is_the_reduced_model_of_one_sphere():
    # With N = 1 the reduced model (mass N^2 m, gravity g/N) is the DEM's single sphere.
    p, res = _run(N=1, record_dt=2e-4)
    _check_bounds(p, res)
    red = simulate_reduced(p, 1, record=(), integrator="verlet")  # same default step
    np.testing.assert_allclose(red.tap_samples["ybar"], res.tap_samples["ybar"], rtol=1e-12)
    exact = simulate_reduced_exact(p, 1, record=())
    assert exact.tap_samples["ybar"][-1] == pytest.approx(res.tap_samples["ybar"][-1], rel=1e-3)


def test_N_2000_within_bounds():
    p, res = _run(N=2000, tau_r=0.005, record_dt=2e-3)
    _check_bounds(p, res)
    # the bottom contact carries the whole column at rest: N m g / K1
    assert p.r - res.positions[0, 0] == pytest.approx(p.N * p.m * p.g / p.K1, rel=1e-9)


# ----------------------------------------------------------------------------- drive
@pytest.mark.parametrize("a_over_d, f", ((5.0, 15.0), (0.5, 200.0), (5.0, 200.0)))
def test_large_amplitude_and_frequency(a_over_d, f):
    p, res = _run(N=10, a_over_d=a_over_d, f=f, record_dt=5e-5)
    gap = _check_bounds(p, res, RESIDUAL_PENALTY)
    assert gap > 0.05
    assert res.ybar.max() > res.ybar[0] + 0.5 * p.a  # the column was thrown


def test_no_rest_between_taps():
    p, res = _run(taps=3, N=10, tau_r=0.0, record_dt=1e-4)
    _check_bounds(p, res)
    np.testing.assert_allclose(res.tap_samples["t"], np.arange(4) * p.pulse_duration, rtol=1e-12)


# ----------------------------------------------------------------------------- penalty
VIOLENT = {"N": 20, "K1": 1e5, "a_over_d": 5.0, "f": 200.0, "tau_r": 0.01}


def test_penalty_holds_a_violent_tap():
    p, res = _run(record_dt=5e-6, **VIOLENT)
    _check_bounds(p, res, RESIDUAL_PENALTY)
    # it was needed: a pair got past the penalty onset (0.2 d) ...
    assert res.stats["max_overlap"] > 0.2
    # ... and the same tap without it fails loudly, not with garbage
    with pytest.raises(SimulationError, match="passed through"):
        _run(record_dt=5e-6, **{**VIOLENT, "penalty": False})


# ----------------------------------------------------------------------------- the map
def test_map_elastic_exponents_sum_to_zero():
    # e = 1: the map preserves area (det J = 1), so l1 + l2 = ln e = 0.  Started fast (v0 = 1000)
    # so that the ball never rides the floor (a ride forgets the state: exponents -inf).
    for gamma in (2.0, 8.0, 30.0):
        l1, l2 = impact_map_lyapunov(gamma, 1.0, 28.274, 20000, theta0=1.0, v0=1000.0)
        assert l1 > 0.1  # chaotic: the sum is not trivially 0 + 0
        assert abs(l1 + l2) < 1e-9


def test_map_tiny_gamma_locks():
    # gamma = 1e-9: the ball barely leaves the floor; the orbit relaunches every tap (locked,
    # superstable), never stalls, and stays tiny.
    theta, v = impact_map_orbit(1e-9, 0.95, 28.274, 5000)
    assert np.all((theta >= 0) & (theta < 28.274))
    assert v.max() < 1e-7
    l1, l2 = impact_map_lyapunov(1e-9, 0.95, 28.274, 2000)
    assert l1 == -np.inf and l2 == -np.inf


def test_map_huge_gamma_keeps_theta_reduced():
    # gamma = 1e6: v ~ gamma/(1 - e) ~ 2e7 per flight.  Each returned iterate must follow from
    # the previous (reduced) one in one step: an unreduced phase would grow by ~1e11 over the
    # orbit and cos(theta) would lose ~1e-5 absolute, i.e. v would drift by ~10.
    gamma, e, wT = 1e6, 0.95, 28.274
    theta, v = impact_map_orbit(gamma, e, wT, 10000)
    assert np.all((theta >= 0) & (theta < wT))
    assert v.max() < gamma / (1 - e) * 1.01
    for n in range(0, 9999, 97):
        th1, v1, _ = map_step(theta[n], v[n], gamma, e, wT)
        assert th1 == pytest.approx(theta[n + 1], abs=1e-9 * wT)
        assert v1 == pytest.approx(v[n + 1], rel=1e-12)
    assert reduce_phase(theta[-1] + v[-1], wT) < wT


@pytest.mark.parametrize("closure", ["paper", "block"])
def test_the_smallest_restitution_keeps_the_exact_ball_above_the_floor_and_in_balance(closure):
    """At ``config.E_MIN`` (``K2 = 1e4 K1``) the exact reduced ball still balances its energy to
    round-off and its floor overlap stays below the radius (``max_overlap`` is over ``d``); below
    it (``e_f = 1e-6``) the ball fell through, to an overlap of 14 d."""
    from tapcore import config
    from tapcore.reduced import simulate_reduced
    res = simulate_reduced(ColumnParams(N=2, e_f=config.E_MIN), 2, closure=closure)
    assert res.stats["energy_residual"] < 1e-12
    assert 0 < res.stats["max_overlap"] < 0.5


@pytest.mark.parametrize("K1", [1e12, 1e16])
def test_the_exact_integrators_balance_energy_up_to_the_stiffest_column_allowed(K1):
    """Beyond ``K1 = 1e9`` Verlet would take 1e8 steps a tap; the exact integrators still
    balance energy to round-off up to ``params.MAX_CONTACTS_PER_TAP`` contact times a tap
    (``K1 = 1e16`` at N = 2: 8e8), where ``ColumnParams`` stops."""
    from tapcore.reduced import simulate_reduced
    p = ColumnParams(N=2, K1=K1)
    assert simulate_dem(p, 1, integrator="exact", record=()).stats["energy_residual"] < 1e-9
    assert simulate_reduced(p, 1, record=()).stats["energy_residual"] < 1e-12


def test_verlet_refuses_a_tap_of_more_than_its_step_budget_before_any_work():
    from tapcore.dem import MAX_STEPS_PER_TAP
    p = ColumnParams(N=2, K1=1e14)
    assert p.T / p.dt_default > MAX_STEPS_PER_TAP
    with pytest.raises(ValueError, match=r"steps a tap .* above 1e\+09.*integrator='exact'"):
        simulate_dem(p, 1, integrator="verlet")


def test_a_rest_shorter_than_any_step_is_one_step_of_its_length():
    p = ColumnParams(N=2, tau_r=1e-300)
    verlet = simulate_dem(p, 1, integrator="verlet", record=("ybar",))
    exact = simulate_dem(p, 1, integrator="exact", record=())
    assert abs(verlet.tap_samples["ybar"][-1] - exact.tap_samples["ybar"][-1]) < 1e-3 * p.d
