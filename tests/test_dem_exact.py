"""The step-free DEM (tapcore.dem_exact): analytic collisions, the energy balance it does not use,
Verlet converging to it at second order, a plain reference, continuation, the rest window's cost,
bad input and the event bound."""

import math

import naive
import numpy as np
import pytest

from tapcore import ColumnParams
from tapcore import dem_exact as D
from tapcore.dem import dem_state, equilibrium, simulate_dem
from tapcore.dem_choice import choose
from tapcore.dem_exact import iter_dem_exact, simulate_dem_exact
from tapcore.errors import SimulationError
from tapcore.reduced_exact import simulate_reduced_exact

FIGS = {"fig1": {}, "fig2": {"a_over_d": 1.5}, "fig4": {"f": 30.0, "a_over_d": 1.0}}


def _drop(p, y, v, **record):
    return simulate_dem_exact(p, 1, state=dem_state(p, y, v, 0, np.zeros(p.N)), **record)


# ----------------------------------------------------------------------------- collisions
@pytest.mark.parametrize("e", (0.3, 0.7, 0.95, 1.0))
def test_floor_restitution_is_exact(e):
    # g = 1e-9: gravity changes the speed by g t / v ~ 1e-12 during the contact and the
    # residual crossing (3e-4 s at e = 0.3)
    p = ColumnParams(N=1, e_f=e, g=1e-9, a_over_d=0.0, f=1000.0, tau_r=1e-3)
    res = _drop(p, [p.r + 1e-5], [-0.1])
    (imp,) = res.floor_impacts
    assert imp["v"] / 0.1 == pytest.approx(e, abs=1e-11)


@pytest.mark.parametrize("e", (0.3, 0.95, 1.0))
def test_pair_restitution_is_exact(e):
    # two free spheres closing at 0.2 m/s (no floor contact: sphere 1 far above it)
    p = ColumnParams(N=2, e_p=e, g=1e-9, a_over_d=0.0, f=1000.0, tau_r=1e-3)
    y = np.array([p.r + 0.1, p.r + 0.1 + p.d + 1e-5])
    res = _drop(p, y, [0.1, -0.1])
    v = res.final_state.v
    assert v[1] - v[0] == pytest.approx(e * 0.2, rel=1e-11)
    assert v.sum() == pytest.approx(-2 * p.g * p.T, rel=1e-6)  # momentum: gravity alone


@pytest.mark.parametrize("e", (0.3, 0.95))
def test_contact_lasts_the_force_time_plus_the_residual_crossing(e):
    # docs/physics.md: force (pi/2)(sqrt(m/K1) + sqrt(m/K2)), then sqrt(m/K1)(1 - e^2)/e
    p = ColumnParams(N=1, e_f=e, g=1e-9, a_over_d=0.0, f=1000.0, tau_r=1e-3)
    gap, v_in = 1e-5, 0.1
    res = _drop(p, [p.r + gap], [-v_in])
    s = math.sqrt(p.m / p.K1)
    want = 0.5 * math.pi * (s + s * e) + s * (1 - e * e) / e
    assert res.floor_impacts["t"][0] - gap / v_in == pytest.approx(want, rel=1e-10)
    assert res.stats["event_kinds"] == {**{k: 0 for k in D.EVENT_NAMES.values()},
                                        "onset": 1, "turn": 1, "force ends": 1, "opening": 1}


@pytest.mark.parametrize("kw", [{}, {"a_over_d": 1.5}, {"e_f": 1.0}, {"tau_r": 0.05}])
def test_one_sphere_is_the_exact_reduced_model(kw):
    # N = 1: the reduced model's ball has mass m and gravity g, the DEM's one sphere; the two
    # integrators share only the root finder
    p = ColumnParams(N=1, **kw)
    dem = simulate_dem_exact(p, 6, record_dt=1e-3)
    red = simulate_reduced_exact(p, 6, record_dt=1e-3)
    assert np.abs(dem.ybar - red.ybar).max() < 1e-10 * p.d
    np.testing.assert_allclose(dem.floor_impacts["t"], red.floor_impacts["t"], atol=1e-12)


# ----------------------------------------------------------------------------- balance and order
@pytest.mark.parametrize("fig", FIGS)
def test_energy_balance_closes_to_1e_10_of_the_floor_work(fig):
    # The floor's work is integrated in closed form, the energy read from the state: a wrong
    # closed form or event leaves a residual of the energies involved (~1e-4 of the work).
    p = ColumnParams(**FIGS[fig])
    res = simulate_dem_exact(p, 1, record=())
    assert res.stats["floor_work_abs"] > p.N * p.m * p.g * p.d
    assert res.stats["dissipated"] > 0
    assert res.stats["energy_residual"] < 1e-10


@pytest.mark.parametrize("kw", [{"tau_r": 0.0}, {"e_p": 1.0, "e_f": 1.0, "tau_r": 0.05},
                                {"e_p": 0.3, "e_f": 0.5, "N": 8}])
def test_energy_balance_without_rest_elastic_and_soft(kw):
    p = ColumnParams(**kw)
    res = simulate_dem_exact(p, 2, record=())
    assert res.stats["energy_residual"] < 1e-10
    if p.e_p == 1.0 and p.e_f == 1.0:
        assert res.stats["dissipated"] == 0.0


@pytest.mark.parametrize("fig", ["fig1", "fig2"])
def test_verlet_converges_to_it_at_second_order_and_its_extrapolation_to_1e_8_d(fig):
    # One pulse (tau_r = 0), both recorded at the same 200 instants: Verlet's steps are chosen so
    # that its samples fall on the exact run's grid, so no interpolation enters.
    p = ColumnParams(**{**FIGS[fig], "tau_r": 0.0})
    L, m = p.pulse_duration, 200
    record_dt = L / m * (1 + 1e-9)
    exact = simulate_dem_exact(p, 1, record_dt=record_dt)
    errs, runs = [], []
    for k in (2048, 4096, 8192):
        v = simulate_dem(p, 1, dt=L / (m * k) * (1 + 1e-12), record_dt=record_dt,
                         integrator="verlet")
        assert np.abs(v.t - exact.t).max() < 1e-15
        runs.append(v.ybar)
        errs.append(np.abs(v.ybar - exact.ybar).max() / p.d)
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all((1.7 < orders) & (orders < 2.4)), (errs, orders)
    richardson = (4 * runs[2] - runs[1]) / 3
    assert np.abs(richardson - exact.ybar).max() < 1e-8 * p.d


def test_a_plain_verlet_at_a_tiny_step_agrees_over_a_short_window():
    # tests/naive.py's step (written from docs/physics.md, sharing no code) at 1e-8 s over
    # 1.5 ms: three spheres apart, falling onto a still floor and onto each other
    p = ColumnParams(N=3, a_over_d=0.0, f=1e3, tau_r=1e-3)  # T = 1.5 ms, the floor still
    y = np.array([p.r + 2e-6, p.r + p.d + 1e-6, p.r + 2 * p.d + 3e-6])
    v = np.array([-0.05, 0.0, -0.08])
    exact = _drop(p, y, v)
    consts = {"m": p.m, "g": p.g, "r": p.r, "d": p.d, "K1": p.K1, "e_f": p.e_f, "e_p": p.e_p,
              "law": "walton-braun", "penalty": False, "s_p": 0.2, "v_band": 0.0}
    yy, vv, am = y.copy(), v.copy(), np.zeros(3)
    acc = np.zeros(3)
    yy, vv, acc, am, _, _ = naive.step(yy, vv, acc, am, 0.0, 0.0, 0.0, consts)
    for length in (p.pulse_duration, p.tau_r):
        n = math.ceil(length / 1e-8)
        for _ in range(n):
            yy, vv, acc, am, _, _ = naive.step(yy, vv, acc, am, length / n, 0.0, 0.0, consts)
    kinds = exact.stats["event_kinds"]
    assert kinds["turn"] >= 3 and kinds["opening"] >= 1  # collisions happened in the window
    assert np.abs(exact.final_state.y - yy).max() < 1e-6 * p.d
    assert np.abs(exact.final_state.v - vv).max() < 1e-5 * math.sqrt(p.g * p.d)


# ----------------------------------------------------------------------------- runs and cost
def test_continuation_is_bitwise_and_the_chunks_concatenate():
    p = ColumnParams(N=8, a_over_d=1.0, f=20.0, tau_r=0.1)
    whole = simulate_dem_exact(p, 4, record_dt=1e-3)
    first = simulate_dem_exact(p, 2, record_dt=1e-3)
    second = simulate_dem_exact(p, 2, record_dt=1e-3, state=first.final_state)
    np.testing.assert_array_equal(whole.tap_samples,
                                  np.concatenate([first.tap_samples, second.tap_samples]))
    np.testing.assert_array_equal(whole.ybar, np.concatenate([first.ybar, second.ybar]))
    chunks = list(iter_dem_exact(p, 4, record_dt=1e-3))
    np.testing.assert_array_equal(whole.ybar, np.concatenate([c.ybar for c in chunks]))
    # the samples at tap starts are the tap samples
    k = np.searchsorted(whole.t, whole.tap_samples["t"])
    np.testing.assert_array_equal(whole.ybar[k], whole.tap_samples["ybar"])


def test_a_resting_column_costs_a_handful_of_events():
    # The column at rest, stirred by small random velocities, no tap: its contacts reload
    # while their oscillation first passes a_max (the first tap's events), then it rests on
    # fixed branches, one linear oscillator: a handful of events per 0.43 s tap, where Verlet
    # takes 4.2e5 steps.  The events scale out: the counts are those of any small stirring.
    p = ColumnParams(a_over_d=0.0)
    y, v = equilibrium(p)
    v = v + 1e-5 * np.random.default_rng(0).standard_normal(p.N)
    res = simulate_dem_exact(p, 3, record=(), state=dem_state(p, y, v))
    per_tap = res.stats["events_per_tap"]
    assert max(per_tap[1:]) <= 10, per_tap
    assert {k for k, n in res.stats["event_kinds"].items() if n} == {"reload", "turn"}
    assert res.stats["energy_residual"] < 1e-12
    # unstirred, the rest state's round-off may reload a contact once (a reload and its turn)
    unforced = simulate_dem_exact(p, 2, record=())
    assert unforced.stats["events_per_tap"][0] <= 2 and unforced.stats["events_per_tap"][1] == 0
    np.testing.assert_allclose(unforced.final_state.y, y, rtol=0, atol=1e-15)


def test_the_auto_choice_and_its_reason_are_in_the_stats():
    small, large = ColumnParams(N=3), ColumnParams(N=20)
    assert simulate_dem(small, 1, record=()).stats["integrator"] == "exact"
    res = simulate_dem(large, 1, record=())
    assert res.stats["integrator"] == "verlet"
    assert res.stats["integrator_choice"].startswith("auto: Verlet is cheaper")
    assert simulate_dem(small, 1, record=(), dt=small.dt_default).stats["integrator"] == "verlet"
    assert simulate_dem(small.copy(contact_law="bilinear"), 1,
                        record=()).stats["integrator"] == "verlet"
    stiff = simulate_dem(ColumnParams(N=8, K1=1e8), 1, record=())  # exact the cheaper (bench_dem_exact)
    assert stiff.stats["integrator"] == "exact" and stiff.stats["dt"] is None


def test_auto_follows_the_restitution_where_it_changes_the_events():
    # at e = 0.5 the upper contacts bounce on their K2 lines inside the residual overlap (force
    # ends, force resumes, the contact never opening) through every rest window: many times the
    # events of e = 0.95 at N = 4, so auto runs Verlet there; a nearly elastic column lands in a
    # shorter cascade than e = 0.95's, and at N = 8 auto runs exact
    runs = {(N, e): simulate_dem(ColumnParams(N=N, e=e), 6, record=(), integrator="exact")
            for N, e in [(4, 0.5), (4, 0.95), (8, 0.95), (8, 1.0)]}
    events = {k: np.mean(r.stats["events_per_tap"][1:]) for k, r in runs.items()}
    kinds = runs[4, 0.5].stats["event_kinds"]
    assert events[4, 0.5] > 10 * events[4, 0.95], events
    assert kinds["force resumes"] > 10 * kinds["onset"], kinds
    assert events[8, 1.0] < events[8, 0.95] / 2, events
    assert choose(ColumnParams(N=4, e=0.5))[0] == "verlet"
    assert choose(ColumnParams(N=4))[0] == "exact"
    assert choose(ColumnParams(N=8))[0] == "verlet"
    assert choose(ColumnParams(N=8, e=1.0))[0] == "exact"


def test_the_default_at_the_papers_column_is_verlet_bit_for_bit():
    # N = 20 at the defaults: 'auto' runs Verlet, so the atlas and the paper report's DEM runs
    # are those of integrator = 'verlet'
    p = ColumnParams()
    auto = simulate_dem(p, 1, record_dt=1e-3)
    verlet = simulate_dem(p, 1, record_dt=1e-3, integrator="verlet")
    assert auto.stats["integrator"] == "verlet"
    np.testing.assert_array_equal(auto.ybar, verlet.ybar)
    np.testing.assert_array_equal(auto.tap_samples, verlet.tap_samples)


# ----------------------------------------------------------------------------- bad input
def test_what_it_does_not_model_is_a_value_error_before_any_work():
    with pytest.raises(ValueError, match="law A"):
        simulate_dem_exact(ColumnParams(contact_law="bilinear"), 1)
    with pytest.raises(ValueError, match="penalty onset"):
        simulate_dem_exact(ColumnParams(K1=1e2), 1)  # rests 0.6 r deep in the floor
    with pytest.raises(ValueError, match="takes no step"):
        simulate_dem(ColumnParams(), 1, integrator="exact", dt=1e-7)
    with pytest.raises(ValueError, match="'keep'"):
        simulate_dem(ColumnParams(), 1, integrator="exact", residual="lower")
    with pytest.raises(ValueError, match="integrator"):
        simulate_dem(ColumnParams(), 1, integrator="rk4")


@pytest.mark.parametrize("K1", (1e3, 1e6, 1e9))
def test_K1_from_1e3_to_1e9_ends_in_a_sound_result(K1):
    p = ColumnParams(N=10, K1=K1, tau_r=0.05)
    res = simulate_dem_exact(p, 1, record=("positions",), record_dt=2e-4)
    assert res.stats["energy_residual"] < 1e-10
    assert np.diff(res.positions, axis=1).min() > 0
    assert 0 < res.stats["max_overlap"] < 0.2


def test_the_penalty_region_stops_the_run_naming_the_contact_and_time():
    p = ColumnParams(N=3, K1=2e3, a_over_d=3.0, f=15.0, tau_r=0.05)
    with pytest.raises(SimulationError, match=r"t = [0-9.e-]+ s the overlap at the .*penalty"):
        simulate_dem_exact(p, 1, record=())


def test_an_event_storm_is_stopped_naming_the_contact_and_time(monkeypatch):
    # The bound is a documented constant; a small one makes an ordinary rest window a storm.
    monkeypatch.setattr(D.ExactColumn, "max_events", 500)
    p = ColumnParams()
    with pytest.raises(SimulationError, match=r"more than 500 events in one segment by t = "
                                              r"[0-9.]+ s, \d+ of them at the (floor contact "
                                              r"of sphere 1|contact of spheres \d+ and \d+)"):
        simulate_dem_exact(p, 1, record=())


def test_a_nan_state_is_a_simulation_error():
    p = ColumnParams(N=3)
    y, v = equilibrium(p)
    y[1] = np.nan
    with pytest.raises(SimulationError, match="NaN"):
        simulate_dem_exact(p, 1, state=dem_state(p, y, v))
