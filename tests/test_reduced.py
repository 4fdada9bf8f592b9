"""The reduced mass-centre model (eqs. 8-11): one ball of mass N^2 m under g/N on the floor."""

import math

import naive
import numpy as np
import pytest

from tapcore import ColumnParams, presets
from tapcore.dem import dem_state, make_state, simulate_dem
from tapcore.reduced import reduced_model, simulate_reduced

LAWS = ("walton-braun", "bilinear")


def _equilibrium_mass_centre(p):
    """Mean of the paper's static start, summed directly from the overlaps."""
    k = p.K1 if p.contact_law == "walton-braun" else naive.kappa_eps(p.K1, p.e_f)[0]
    kp = p.K1 if p.contact_law == "walton-braun" else naive.kappa_eps(p.K1, p.e_p)[0]
    w = p.m * p.g
    y = [p.r - p.N * w / k]
    for i in range(1, p.N):
        y.append(y[-1] + p.d - (p.N - i) * w / kp)
    return float(np.mean(y))


def _naive_ball(p, taps, dt):
    """Integrate eq. 10 as a ball (mass N^2 m, gravity g/N) with tests/naive.py's step."""
    N = p.N
    c = {"m": N * N * p.m, "g": p.g / N, "r": p.r, "d": p.d, "K1": p.K1, "e_f": p.e_f,
         "e_p": p.e_p, "law": p.contact_law, "penalty": p.penalty, "s_p": 0.2,
         "v_band": 1e-9 * math.sqrt(p.g * p.d)}
    y = np.array([_equilibrium_mass_centre(p) / N])
    v = np.zeros(1)
    a_max = np.array([p.r - y[0]])
    k_rest = p.K1 if p.contact_law == "walton-braun" else naive.kappa_eps(p.K1, p.e_f)[0]
    acc = np.array([k_rest * a_max[0] / c["m"] - c["g"]])
    samples = [(y[0], v[0])]
    for _ in range(taps):
        for length, pulse in ((p.pulse_duration, True), (p.tau_r, False)):
            n = math.ceil(length / dt)
            h = length / n
            for j in range(n):
                y0_old = naive.floor(j * h, p.a, p.omega)[0] if pulse else 0.0
                y0_new = naive.floor((j + 1) * h, p.a, p.omega)[0] if pulse and j + 1 < n else 0.0
                y, v, acc, a_max, _, _ = naive.step(y, v, acc, a_max, h, y0_old, y0_new, c)
        samples.append((y[0], v[0]))
    return N * np.array(samples)


@pytest.mark.parametrize("law", LAWS)
def test_reduced_model_is_one_ball_of_mass_N2m_under_g_over_N(law):
    p = ColumnParams(N=10, a_over_d=1.0, f=15.0, tau_r=0.2, e_f=0.7, contact_law=law)
    dt = 0.05 * 2 * math.sqrt(p.N**2 * p.m / p.stiffest()[0])
    res = simulate_reduced(p, 2, dt=dt)
    want = _naive_ball(p, 2, dt)
    assert res.tap_samples["ybar"][-1] > 2 * res.tap_samples["ybar"][0]  # it was launched
    np.testing.assert_allclose(res.tap_samples["ybar"], want[:, 0], rtol=1e-9)
    np.testing.assert_allclose(res.tap_samples["w"], want[:, 1], rtol=1e-9, atol=1e-9)


def test_free_flight_of_z_falls_at_g():
    # z = N Y and Y falls at g/N, so z itself falls at g between contacts.
    p = ColumnParams(N=20, a_over_d=0.5, f=15.0)
    res = simulate_reduced(p, 1, record_dt=1e-3, integrator="verlet")
    t, z = res.t, res.ybar
    take_off = res.floor_impacts["t"][0]
    assert take_off < p.pulse_duration  # launched during the pulse, flies through the rest
    flying = (t > p.pulse_duration + 1e-3) & (t < p.T)
    h = np.diff(t[flying])
    assert np.allclose(h, h[0])
    accel = np.diff(z[flying], 2) / h[0] ** 2
    assert np.allclose(accel, -p.g, rtol=1e-6)


@pytest.mark.parametrize("law", LAWS)
def test_start_is_the_dem_equilibrium_mass_centre_at_rest(law):
    p = ColumnParams(N=12, contact_law=law, e_f=0.8, e_p=0.9)
    res = simulate_reduced(p, 0, integrator="verlet")
    start = res.tap_samples[0]
    assert start["ybar"] == pytest.approx(_equilibrium_mass_centre(p), rel=1e-14)
    assert start["w"] == 0.0
    dem = simulate_dem(p, 0)
    assert start["ybar"] == pytest.approx(dem.tap_samples[0]["ybar"], rel=1e-14)
    overlap = p.r - start["ybar"] / p.N
    assert res.final_state.a_max[0] == pytest.approx(overlap, rel=1e-12)


@pytest.mark.parametrize("law", LAWS)
def test_contact_lasts_N_times_longer_than_one_spheres(law):
    # Drop the ball and one sphere on a still floor (g tiny): the geometric contact lasts
    # (pi/2)(tau + e tau) + tau (1 - e^2)/e for law A and (pi/2)(tau + tau/e) for law B,
    # tau = sqrt(mass/K1), with mass N^2 m for the ball and m for the sphere.
    e, N = 0.6, 16
    p = ColumnParams(N=N, e_f=e, g=1e-6, a_over_d=0.0, tau_r=0.05, contact_law=law)
    gap, v_in = 1e-5, 0.05
    durations = []
    for model, mass in ((reduced_model(p), N * N * p.m),
                        (None, p.m)):
        if model is None:
            sphere = p.copy(N=1)
            dt = 0.002 * sphere.dt_stable
            res = simulate_dem(sphere, 1, dt=dt, state=dem_state(sphere, [p.r + gap], [-v_in]))
        else:
            dt = 0.002 * model.dt_stable
            state = make_state(model, [p.r + gap], [-v_in])
            res = simulate_reduced(p, 1, dt=dt, state=state)
        duration = res.floor_impacts["t"][0] - gap / v_in
        tau = math.sqrt(mass / p.K1)
        if law == "walton-braun":
            expected = 0.5 * math.pi * tau * (1 + e) + tau * (1 - e**2) / e
        else:
            expected = 0.5 * math.pi * tau * (1 + 1 / e)  # kappa(1 +- eps) = K1, K1 e^2
        assert duration == pytest.approx(expected, rel=2e-3)
        durations.append(duration)
    assert durations[0] / durations[1] == pytest.approx(N, rel=2e-3)


def test_own_step_limit_and_default():
    p = ColumnParams(N=20)
    model = reduced_model(p)
    ball_limit = 2 * math.sqrt(p.N**2 * p.m / p.K2_floor)
    assert model.dt_stable == pytest.approx(ball_limit)
    assert model.dt_stable == pytest.approx(p.N * p.copy(N=1).dt_stable)
    res = simulate_reduced(p, 1, integrator="verlet")
    frac = presets.INTERACTIVE
    assert res.stats["dt"] <= frac * ball_limit and res.stats["dt"] > 0.8 * frac * ball_limit
    simulate_reduced(p, 0, dt=0.9 * ball_limit)  # far above the DEM's limit: accepted
    with pytest.raises(ValueError, match=f"{ball_limit:.6g}"):
        simulate_reduced(p, 1, dt=1.01 * ball_limit)
    with pytest.raises(ValueError, match="integrator"):
        simulate_reduced(p, 1, integrator="rk4")


def test_reduced_continuation_is_bitwise():
    p = ColumnParams(N=5, a_over_d=1.0, f=20.0, tau_r=0.3)
    whole = simulate_reduced(p, 4, integrator="verlet")
    first = simulate_reduced(p, 2, integrator="verlet")
    second = simulate_reduced(p, 2, state=first.final_state)
    assert np.array_equal(np.concatenate([first.ybar, second.ybar]), whole.ybar)
    assert np.array_equal(np.concatenate([first.tap_samples, second.tap_samples]),
                          whole.tap_samples)
    with pytest.raises(ValueError, match="reduced"):
        simulate_dem(p.copy(N=1), 1, state=first.final_state)


def test_integrator_follows_the_step_or_the_state_and_defaults_to_exact():
    from tapcore.dem import DEMState
    from tapcore.reduced_exact import ReducedExactState

    p = ColumnParams(N=5, a_over_d=1.0, f=20.0, tau_r=0.3)
    exact = simulate_reduced(p, 1)
    assert isinstance(exact.final_state, ReducedExactState) and exact.stats["dt"] is None
    stepped = simulate_reduced(p, 1, dt=0.5 * reduced_model(p).dt_default)
    assert isinstance(stepped.final_state, DEMState)
    # a final_state continues with the integrator that made it
    assert isinstance(simulate_reduced(p, 1, state=stepped.final_state).final_state, DEMState)
    assert isinstance(simulate_reduced(p, 1, state=exact.final_state).final_state,
                      ReducedExactState)
    with pytest.raises(ValueError, match="takes no step"):
        simulate_reduced(p, 1, dt=1e-5, integrator="exact")
    with pytest.raises(ValueError, match="final_state of an integrator='exact'"):
        simulate_reduced(p, 1, state=stepped.final_state, integrator="exact")
