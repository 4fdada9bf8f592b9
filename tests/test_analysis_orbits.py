"""Orbit diagrams: the map's period-1 -> period-2 transition at docs/physics.md's threshold when
seeded near v = omega T, the sample layout against the map's own orbits, continuation, streaming, and
the simulated models' parallel columns against serial runs."""

import math

import numpy as np
import pytest

from tapcore import ColumnParams
from tapcore.analysis import iter_orbit_diagram, lyapunov, orbit_diagram, period1_seed
from tapcore.impact_map import impact_map_orbit
from tapcore.reduced import reduced_model, simulate_reduced


def _threshold(e, omega_T, m=1):
    """docs/physics.md: period 1 stable for c_m < gamma < sqrt(c_m^2 + 4 (1 + e)^2)."""
    c = m * omega_T * (1 - e)
    return c, math.sqrt(c * c + 4 * (1 + e) ** 2)


def _base(e, omega_T):
    """A ColumnParams with e_f = e and the given omega_T (f = 10 Hz, tau_r from omega_T)."""
    f = 10.0
    omega = 2 * math.pi * f
    return ColumnParams(f=f, tau_r=omega_T / omega - math.pi / omega, e_f=e, e_p=e)


@pytest.mark.parametrize("e,omega_T", [(0.95, 28.274333882308138), (0.8, 28.274333882308138),
                                       (0.9, 15.0), (0.7, 10.0)])
def test_map_seeded_near_v_omega_T_doubles_at_the_threshold(e, omega_T):
    lo, hi = _threshold(e, omega_T)
    gammas = [0.5 * (lo + hi), 0.98 * hi, 1.02 * hi]
    od = orbit_diagram("map", "gamma", gammas, base=_base(e, omega_T), seeds=[1],
                       transient=20000, keep=64)
    assert od.seed_ids == ("v=1wT",)
    periods = od.periods()[:, 0]
    assert list(periods) == [1, 1, 2]
    # The period-1 samples are the fixed point v = omega T.
    np.testing.assert_allclose(od.samples[:2, :, 0], omega_T, rtol=1e-6)


def test_map_samples_are_the_tail_of_the_map_orbit():
    base = ColumnParams(f=10.0)
    gammas = np.linspace(1.0, 8.0, 7)
    od = orbit_diagram("map", "gamma", gammas, base=base, transient=30, keep=20,
                       seeds=[None, (0.5, 20.0)])
    for s, (th0, v0) in enumerate([(0.0, None), (0.5, 20.0)]):
        theta, v = impact_map_orbit(gammas, base.e_f, base.omega_T, 50, theta0=th0, v0=v0)
        np.testing.assert_array_equal(od.samples[:, :, s], v[:, 30:])
        np.testing.assert_array_equal(od.aux["theta"][:, :, s], theta[:, 30:])
    # A physical start relaunches from rest: at least one rest flag when it locks.
    assert od.rest[:, :, 0].any()


def test_map_parameter_sweep_uses_columnparams_gamma():
    base = ColumnParams(f=10.0)
    a = [0.1, 0.3]
    od = orbit_diagram("map", "a_over_d", a, base=base, transient=5, keep=5)
    odn = orbit_diagram("map", "a_over_d", a, base=base, transient=5, keep=5,
                        gamma_kind="gamma_N")
    for i, ai in enumerate(a):
        p = base.copy(a_over_d=ai)
        np.testing.assert_array_equal(od.samples[i, :, 0],
                                      impact_map_orbit(p.gamma, p.e_f, p.omega_T, 10)[1][5:])
        np.testing.assert_array_equal(odn.samples[i, :, 0],
                                      impact_map_orbit(p.gamma_N, p.e_f, p.omega_T, 10)[1][5:])


def test_map_continuation_starts_from_the_previous_last_state():
    base = ColumnParams(f=10.0)
    gammas = [2.0, 2.5, 3.0]
    od = orbit_diagram("map", "gamma", gammas, base=base, transient=7, keep=11,
                       continuation=True)
    theta, v = 0.0, gammas[0]
    for i, g in enumerate(gammas):
        th, vv = impact_map_orbit(g, base.e_f, base.omega_T, 18, theta0=theta, v0=v)
        np.testing.assert_array_equal(od.samples[i, :, 0], vv[7:])
        theta, v = th[-1], vv[-1]


def test_iter_orbit_diagram_yields_every_column_of_orbit_diagram():
    base = ColumnParams(f=10.0)
    gammas = np.linspace(1.0, 6.0, 1100)  # more than one parallel block
    od = orbit_diagram("map", "gamma", gammas, base=base, transient=10, keep=5, seeds="period-1")
    cols = list(iter_orbit_diagram("map", "gamma", gammas, base=base, transient=10, keep=5,
                                   seeds="period-1"))
    assert [c[0] for c in cols] == list(range(gammas.size))
    np.testing.assert_array_equal(np.array([c[2] for c in cols]), od.samples)


def test_reduced_parallel_columns_equal_serial_runs():
    base = ColumnParams(N=20, f=10.0)
    vals = [0.2, 0.5, 0.8]
    od = orbit_diagram("reduced", "a_over_d", vals, base=base, transient=3, keep=4, workers=2)
    assert od.quantity == "ybar/d"
    for i, a in enumerate(vals):
        p = base.copy(a_over_d=a)
        ts = simulate_reduced(p, 7, record=()).tap_samples
        np.testing.assert_array_equal(od.samples[i, :, 0], ts["ybar"][-4:] / p.d)
    found = sorted(i for i, _, _ in iter_orbit_diagram("reduced", "a_over_d", vals, base=base,
                                                       transient=3, keep=4))
    assert found == [0, 1, 2]


def test_reduced_continuation_chains_final_states():
    base = ColumnParams(N=20, f=10.0)
    od = orbit_diagram("reduced", "a_over_d", [0.2, 0.4], base=base, transient=2, keep=3,
                       continuation=True)
    first = simulate_reduced(base.copy(a_over_d=0.2), 5, record=())
    second = simulate_reduced(base.copy(a_over_d=0.4), 5, record=(), state=first.final_state)
    np.testing.assert_array_equal(od.samples[1, :, 0], second.tap_samples["ybar"][-3:] / base.d)


@pytest.mark.parametrize("kw,match", [
    ({"model": "dem", "param": "gamma"}, "gamma"), ({"model": "ball", "param": "f"}, "model"),
    ({"model": "map", "param": "K1"}, "param"),
])
def test_bad_arguments_raise(kw, match):
    with pytest.raises(ValueError, match=match):
        orbit_diagram(kw["model"], kw["param"], [1.0])


def test_bad_sweep_value_names_the_parameter():
    with pytest.raises(ValueError, match="a_over_d"):
        orbit_diagram("map", "a_over_d", [0.1, -0.5])


def test_hard_ball_seeds_reveal_the_coexisting_period_1_orbit():
    """From rest the exact ball locks (comes to rest) at a/d = 0.12 and 0.2; seeded on the map's
    v = omega T orbit it keeps one bounce per tap: two attractors at one parameter."""
    od = orbit_diagram("hard_ball", "a_over_d", [0.12, 0.2], base=ColumnParams(N=1, f=10.0),
                       seeds=[None, period1_seed("hard_ball")], transient=300, keep=60)
    assert od.seed_ids == ("rest", "seed1")
    kinds = [[c.kind for c in row] for row in od.classify()]
    assert kinds == [["rest", "periodic"], ["rest", "periodic"]]
    assert list(od.periods()[:, 1]) == [1, 1]


def test_map_orbit_classes_agree_with_their_exponents_at_e_1():
    """e_f = 1: KAM circles (gamma = 2, 2.5: exponent 0) are quasi-periodic, the chaotic sea
    (gamma = 3, 3.5: exponent > 0) chaotic."""
    base = ColumnParams(f=10.0, e_f=1.0, e_p=1.0)
    start = (0.3, base.omega_T)
    od = orbit_diagram("map", "gamma", [2.0, 2.5, 3.0, 3.5], base=base, seeds=[start],
                       transient=1000, keep=1000)
    kinds = [row[0].kind for row in od.classify()]
    assert kinds == ["quasi-periodic"] * 2 + ["chaotic"] * 2
    for g, kind in zip(od.values, kinds):
        lam = lyapunov("map", base, gamma=g, n=20000, transient=0, theta0=start[0],
                       v0=start[1]).largest
        assert (abs(lam) < 2e-3) if kind == "quasi-periodic" else (lam > 0.1)


def test_dt_reaches_the_soft_models_and_is_refused_where_there_is_none():
    base = ColumnParams(N=20, f=10.0)
    dt = 0.5 * reduced_model(base).dt_default
    od = orbit_diagram("reduced", "a_over_d", [0.3], base=base, transient=1, keep=2, dt=dt)
    ts = simulate_reduced(base.copy(a_over_d=0.3), 3, dt=dt, record=()).tap_samples
    np.testing.assert_array_equal(od.samples[0, :, 0], ts["ybar"][-2:] / base.d)
    assert not np.array_equal(od.samples, orbit_diagram("reduced", "a_over_d", [0.3], base=base,
                                                        transient=1, keep=2).samples)
    with pytest.raises(ValueError, match="no time step"):
        orbit_diagram("map", "gamma", [1.0], dt=1e-6)
    with pytest.raises(ValueError, match="event-driven"):
        orbit_diagram("hard_ball", "f", [10.0], keep=1, transient=0, dt=1e-6)
