"""The exact hard ball: analytic flights, summed chatter, sticking and release, the kicks,
continuation, the high-bounce limit (the impact map) and the stiff limit of the reduced model."""

import math

import numpy as np
import pytest

from tapcore import ColumnParams
from tapcore.errors import SimulationError  # noqa: F401  (documented failure type)
from tapcore.hard_ball import HardBallState, iter_hard_ball, simulate_hard_ball
from tapcore.impact_map import impact_map_orbit


def floor_y0(p, t):
    u = np.mod(t, p.T)
    return np.where(u < p.pulse_duration, p.a * np.sin(p.omega * u), 0.0)


def with_acceleration(ratio, **kw):
    """Parameters whose peak floor deceleration ``a omega^2`` is ``ratio g``."""
    p = ColumnParams(**kw)
    return p.copy(a_over_d=ratio * p.g / p.omega**2 / p.d)


@pytest.mark.parametrize("gravity", ["g", "g/N"])
def test_launch_at_tap_start_and_flight_are_analytic(gravity):
    p = ColumnParams(f=15.0, a_over_d=0.5, e_f=0.8)
    g_b = p.g / p.N if gravity == "g/N" else p.g
    scale = p.N if gravity == "g/N" else 1.0
    res = simulate_hard_ball(p, 1, gravity=gravity, record=("ybar", "positions"),
                             record_dt=1e-4)
    V = (1 + p.e_f) * p.a * p.omega  # resting ball, floor jumps to a omega
    first = res.floor_impacts[0]
    assert first["t"] == 0.0 and first["phase"] == 0.0 and first["v"] == pytest.approx(V)
    t_land = 2 * V / g_b  # lands in the rest window (floor at 0): exact parabola
    Y = p.r + V * res.t - 0.5 * g_b * res.t**2
    flying = res.t < min(t_land, p.T)
    np.testing.assert_allclose(res.positions[flying, 0], Y[flying], rtol=0, atol=1e-14)
    np.testing.assert_allclose(res.ybar, scale * res.positions[:, 0], rtol=1e-15)
    assert res.positions[flying, 0].max() <= p.r + V**2 / (2 * g_b) + 1e-15  # apex
    if t_land < p.T:
        second = res.floor_impacts[1]
        assert second["t"] == pytest.approx(t_land, rel=1e-12)
        assert second["v"] == pytest.approx(p.e_f * V, rel=1e-12)


def test_chatter_on_resting_floor_is_summed_and_ends_at_rest():
    p = ColumnParams(f=15.0, a_over_d=0.3, e_f=0.4)
    res = simulate_hard_ball(p, 1, gravity="g", record=("positions",), record_dt=2e-5)
    last = res.floor_impacts[-1]
    assert last["phase"] > math.pi  # it is in the rest window
    w, g, e = last["v"], p.g, p.e_f
    t_rest = last["t"] + 2 * w / (g * (1 - e))
    assert t_rest < p.T
    # Bounce by bounce (plain Python) after the last listed impact, against the record.
    t_k, w_k, expected = last["t"], w, {}
    while w_k > 1e-9:
        for i in np.flatnonzero((res.t >= t_k) & (res.t < t_k + 2 * w_k / g)):
            s = res.t[i] - t_k
            expected[i] = p.r + w_k * s - 0.5 * g * s * s
        t_k, w_k = t_k + 2 * w_k / g, e * w_k
    idx = np.array(sorted(expected))
    np.testing.assert_allclose(res.positions[idx, 0], [expected[i] for i in idx], atol=1e-9)
    assert np.all(res.positions[res.t >= t_rest, 0] == p.r)  # then at rest, exactly
    k1 = res.tap_samples[-1]
    assert k1["ybar"] == p.r and k1["w"] == 0.0 and res.final_state.stuck
    assert res.stats["energy_residual"] < 1e-12


def test_sticking_then_release_where_the_floor_outdecelerates_gravity():
    ratio = 1.2  # a omega^2 = 1.2 g: the floor pulls away at sin(omega u) = 1/1.2
    p = with_acceleration(ratio, f=15.0, e_f=0.05)
    res = simulate_hard_ball(p, 1, gravity="g", record=("positions",),
                             record_dt=p.pulse_duration / 4000)
    t, Y = res.t, res.positions[:, 0]
    gap = Y - p.r - floor_y0(p, t)
    t_rel = math.asin(1 / ratio) / p.omega
    fi = res.floor_impacts
    # After the last impact before the release, the summed chatter (< 1e-3 rad) ends at rest.
    t_stuck = fi["t"][fi["t"] < t_rel].max() + 1e-3 / p.omega
    on = (t > t_stuck) & (t <= t_rel)
    assert on.sum() > 100 and np.all(np.abs(gap[on]) < 1e-15)  # rides the floor ...
    # ... and from t_rel flies the parabola that leaves with the floor's position and speed.
    s = t - t_rel
    Y0, U0 = p.r + p.a * math.sin(p.omega * t_rel), p.a * p.omega * math.cos(p.omega * t_rel)
    after = (t > t_rel) & (t < fi["t"][fi["t"] > t_rel].min())
    np.testing.assert_allclose(Y[after], Y0 + U0 * s[after] - 0.5 * p.g * s[after] ** 2,
                               atol=1e-13)
    assert gap[after & (s > 0.1 / p.omega)].min() > 0  # really off the floor


def test_tap_end_kick_when_the_floor_never_outdecelerates_gravity():
    p = with_acceleration(0.5, f=15.0, e_f=0.1)  # a omega^2 < g: it sticks to the tap end
    res = simulate_hard_ball(p, 3, gravity="g", record=())
    ends = res.floor_impacts[res.floor_impacts["phase"] == math.pi]
    assert len(ends) == 3  # once per tap
    np.testing.assert_allclose(ends["v"], p.e_f * p.a * p.omega, rtol=1e-12)
    np.testing.assert_allclose(ends["t"], (np.arange(3) * p.T + p.pulse_duration), rtol=1e-14)


def test_no_tap_no_motion():
    p = ColumnParams(a_over_d=0.0)
    res = simulate_hard_ball(p, 5, gravity="g")
    assert len(res.floor_impacts) == 0
    assert np.all(res.tap_samples["ybar"] == p.r) and np.all(res.ybar == p.r)


@pytest.mark.parametrize("gravity", ["g", "g/N"])
@pytest.mark.parametrize("a_over_d", [0.5, 1.5])
def test_continuation_equals_one_long_run(gravity, a_over_d):
    p = ColumnParams(a_over_d=a_over_d, f=15.0)
    kw = {"gravity": gravity, "record": ("ybar",), "record_dt": 1e-3}
    long = simulate_hard_ball(p, 6, **kw)
    a = simulate_hard_ball(p, 3, **kw)
    b = simulate_hard_ball(p, 3, state=a.final_state, **kw)
    for field in ("tap_samples", "floor_impacts"):
        joined = np.concatenate([getattr(a, field), getattr(b, field)])
        np.testing.assert_array_equal(joined, getattr(long, field))
    np.testing.assert_array_equal(np.concatenate([a.t, b.t]), long.t)
    np.testing.assert_array_equal(np.concatenate([a.ybar, b.ybar]), long.ybar)
    assert long.final_state == b.final_state
    chunks = list(iter_hard_ball(p, 6, **kw))
    assert len(chunks) == 6
    np.testing.assert_array_equal(np.concatenate([c.tap_samples for c in chunks]),
                                  long.tap_samples)
    np.testing.assert_array_equal(np.concatenate([c.ybar for c in chunks]), long.ybar)


def test_high_bounce_limit_approaches_the_impact_map():
    """Take-offs ``(phase, 2 omega V/g)`` from the same start: the map's error is first order
    in the flight (ratio ``a / height ~ gamma / v^2``); long rests give long flights."""
    e, gamma, theta0 = 0.95, 3.0, 0.5
    errors = []
    for tau_r in (1.6, 6.4, 25.6):
        p = ColumnParams(f=10.0, tau_r=tau_r, e_f=e, a_over_d=0.1)
        p = p.copy(a_over_d=gamma * p.g / (2 * p.omega**2 * (1 + e)) / p.d)
        assert p.gamma == pytest.approx(gamma)
        v0 = p.omega_T  # a take-off at theta0 in the previous tap, one period of flight
        V0, s = v0 * p.g / (2 * p.omega), p.T - theta0 / p.omega
        state = HardBallState(k=0, t=0.0,
                              Y=p.r + p.a * math.sin(theta0) + V0 * s - 0.5 * p.g * s * s,
                              V=V0 - p.g * s, stuck=False, gravity="g", params=p.values())
        res = simulate_hard_ball(p, 4, gravity="g", record=(), state=state)
        theta, v = impact_map_orbit(gamma, e, p.omega_T, 3, theta0=theta0, v0=v0)
        # The first landing repeats the map exactly (its flight is the exact parabola); the
        # second one shows the approximation.
        first, second = res.floor_impacts[:2]
        assert first["phase"] == pytest.approx(theta[0], abs=1e-9)
        assert 2 * p.omega * first["v"] / p.g == pytest.approx(v[0], rel=1e-12)
        errors.append(max(abs(second["phase"] - theta[1]),
                          abs(2 * p.omega * second["v"] / p.g - v[1])))
    errors = np.array(errors)
    assert errors[-1] < 2e-3
    order = np.log(errors[:-1] / errors[1:]) / np.log(4.0)  # omega T grows ~ 4x per step
    assert np.all(order > 0.9), order  # measured 0.97 and 1.0


def test_reduced_model_tends_to_the_hard_ball_as_K1_grows():
    """Measured (N = 20, dt = 0.01 of the reduced model's stability limit, K1 x 1, 4, 16, 64):
    the first take-off speed's error falls as K1^-1.0 (1.06e-2 -> 1.6e-4 m/s), the tap samples'
    as K1^-(1.0..1.2) (26 d -> 0.31 d over 3 taps)."""
    from tapcore.reduced import reduced_model, simulate_reduced
    p0 = ColumnParams(f=15.0)
    hb = simulate_hard_ball(p0, 3, gravity="g/N", record=())
    err_v, err_y = [], []
    for factor in (1, 4, 16, 64):
        p = p0.copy(K1=p0.K1 * factor)
        red = simulate_reduced(p, 3, record=(), dt=0.01 * reduced_model(p).dt_stable)
        err_v.append(abs(red.floor_impacts["v"][0] - hb.floor_impacts["v"][0]))
        err_y.append(np.abs(red.tap_samples["ybar"] - hb.tap_samples["ybar"]).max())
    order_v = np.log(np.array(err_v[:-1]) / err_v[1:]) / np.log(4.0)
    order_y = np.log(np.array(err_y[:-1]) / err_y[1:]) / np.log(4.0)
    assert np.all((order_v > 0.85) & (order_v < 1.15)), order_v
    assert np.all(order_y > 0.7), order_y


@pytest.mark.parametrize("kw,name", [
    ({"gravity": "g/2"}, "gravity"), ({"record": ("z",)}, "record"),
    ({"record_dt": 0.0}, "record_dt"), ({"state": object()}, "state")])
def test_bad_input_names_the_parameter(kw, name):
    with pytest.raises(ValueError, match=name):
        simulate_hard_ball(ColumnParams(), 2, **kw)
    with pytest.raises(ValueError, match="taps"):
        simulate_hard_ball(ColumnParams(), -1)


@pytest.mark.parametrize("a_over_d,f,e_f", [(0.5, 15.0, 0.95), (1.5, 15.0, 0.95),
                                           (1.0, 30.0, 0.5), (0.3, 10.0, 0.1)])
def test_energy_balance_closes(a_over_d, f, e_f):
    p = ColumnParams(a_over_d=a_over_d, f=f, e_f=e_f)
    res = simulate_hard_ball(p, 20, gravity="g", record=())
    assert res.stats["energy_residual"] < 1e-9
    assert res.stats["dissipated"] > 0 and res.stats["steps"] >= len(res.floor_impacts)


def test_random_parameters_never_below_the_floor_and_balance_energy():
    """Property check over random taps (incl. tau_r = 0, e = 1, a = 0 and long runs whose times
    outgrow the landing tolerance): no error, never below the floor, the energy balance closes."""
    rng = np.random.default_rng(0)
    for i in range(60):
        p = ColumnParams(f=float(rng.uniform(3, 40)), N=int(rng.integers(1, 40)),
                         a_over_d=float(rng.choice([0.0, rng.uniform(0, 3)])),
                         e_f=float(rng.choice([1.0, rng.uniform(0.05, 1)])),
                         tau_r=float(rng.choice([0.0, rng.uniform(0, 1)])))
        gravity = ("g", "g/N")[i % 2]
        res = simulate_hard_ball(p, 300, gravity=gravity, record=("positions",),
                                 record_dt=p.T / 50)
        gap = res.positions[:, 0] - p.r - floor_y0(p, res.t)
        assert gap.min() > -1e-9 * p.d  # round-off of the floor evaluated here
        assert res.stats["energy_residual"] < 1e-9


@pytest.mark.parametrize("margin", [0.01, -0.01])
def test_rest_window_chatter_sticks_only_if_it_ends_before_the_next_tap(margin):
    """Dropped at t = 0 from rest, a ball lands at t_l = sqrt(2H/g) on the still floor; its
    rebounds end at t_l (1 + e)/(1 - e).  Put that end a margin of T before (or after) the next
    tap: before, the series is summed (one impact listed, at rest at T); after, it is iterated."""
    p = ColumnParams(f=15.0, tau_r=0.4, a_over_d=0.1, e_f=0.5)
    e = p.e_f
    t_l = (1 - margin) * p.T * (1 - e) / (1 + e)
    H = 0.5 * p.g * t_l**2
    state = HardBallState(k=0, t=0.0, Y=p.r + H, V=0.0, stuck=False, gravity="g",
                          params=p.values())
    res = simulate_hard_ball(p, 1, gravity="g", record=(), state=state)
    fi = res.floor_impacts
    assert fi["t"][0] == pytest.approx(t_l, rel=1e-12)
    end = res.tap_samples[-1]
    if margin > 0:
        assert len(fi) == 1 and end["ybar"] == p.r and end["w"] == 0.0
    else:
        # Iterated one by one: each flight lasts e times the one before.
        assert len(fi) > 5
        np.testing.assert_allclose(np.diff(fi["t"])[1:] / np.diff(fi["t"])[:-1], e, rtol=1e-9)
        assert end["ybar"] > p.r


def naive_impacts(p, n_impacts):
    """Plain Python reference under gravity g: scan the gap on a fine grid, bisect the first sign
    change, apply the impact law; rest-window rebounds that end before the next tap are summed
    (the ball then rests until the kick at that tap start).  No sticking in the pulse."""
    g, e, h = p.g, p.e_f, p.T / 10000

    def floor(t):
        u = t % p.T
        if u < p.pulse_duration:
            return p.a * math.sin(p.omega * u), p.a * p.omega * math.cos(p.omega * u)
        return 0.0, 0.0

    t0, Y0, V0 = 0.0, p.r, (1 + e) * p.a * p.omega
    out = [(t0, V0)]
    t = t0
    while len(out) < n_impacts:
        if Y0 + V0 * (t + h - t0) - 0.5 * g * (t + h - t0) ** 2 - p.r - floor(t + h)[0] >= 0:
            t += h
            continue
        a, b = t, t + h
        for _ in range(200):
            m = 0.5 * (a + b)
            s = m - t0
            if Y0 + V0 * s - 0.5 * g * s * s - p.r - floor(m)[0] > 0:
                a = m
            else:
                b = m
        U = floor(a)[1]
        V = U - e * (V0 - g * (a - t0) - U)
        out.append((a, V))
        t0, Y0, V0, t = a, p.r + floor(a)[0], V, a
        t_next = (math.floor(a / p.T) + 1) * p.T
        if U == 0.0 and a + 2 * V / (g * (1 - e)) < t_next:
            t0, Y0, V0, t = t_next, p.r, (1 + e) * p.a * p.omega, t_next
            out.append((t0, V0))
    return np.array(out[:n_impacts])


@pytest.mark.parametrize("kw", [{"a_over_d": 1.5, "f": 15.0}, {"a_over_d": 1.0, "f": 30.0},
                                {"a_over_d": 0.5, "f": 15.0, "e_f": 0.8}])
def test_impacts_equal_a_plain_python_reference(kw):
    p = ColumnParams(**kw)
    ref = naive_impacts(p, 10)
    fi = simulate_hard_ball(p, 20, gravity="g", record=()).floor_impacts[:10]
    np.testing.assert_allclose(fi["t"], ref[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(fi["v"], ref[:, 1], rtol=0, atol=1e-12)
