"""The DEM (eqs. 1-7): contact physics, conservation and balance laws, exact continuation,
agreement with the naive NumPy step, and errors that never pass silently."""

import math
import tracemalloc

import naive
import numpy as np
import pytest

from tapcore import ColumnParams, dem
from tapcore.contact import RESIDUAL_KEEP, RESIDUAL_LOWER, unload_ratio, wb_force, wb_history
from tapcore.dem import dem_column, dem_state, equilibrium, iter_dem, simulate_dem
from tapcore.dem_kernel import _advance_fused, _advance_vector, history_loss, new_accumulators
from tapcore.errors import SimulationError

LAWS = ("walton-braun", "bilinear")
RESTITUTIONS = (0.3, 0.7, 0.95, 1.0)


def _eps(e):
    return (1 - e**2) / (1 + e**2)


# ----------------------------------------------------------------------------- restitution
def _restitution_tolerance(law, e, omega_h):
    """Verlet keeps a harmonic contact's energy to O((omega h)^2), so the velocity ratio is
    good to about (omega h)^2.  Law B switches stiffness at the turning point from the half-step
    velocity, which can lag the true switch by at most one step: a further eps omega h."""
    return omega_h**2 + (_eps(e) * omega_h if law == "bilinear" else 0.0)


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("e", RESTITUTIONS)
def test_restitution_floor(law, e):
    # g = 1e-6 m/s^2: gravity changes the speed by g t / v ~ 5e-7 over the run, negligible.
    p = ColumnParams(N=1, e_f=e, contact_law=law, g=1e-6, a_over_d=0.0, tau_r=0.02)
    v_in = 0.1
    dt = 0.01 * p.dt_stable
    res = simulate_dem(p, 1, dt=dt, state=dem_state(p, [p.r + 1e-4], [-v_in]))
    (impact,) = res.floor_impacts
    tol = _restitution_tolerance(law, e, dt * math.sqrt(p.K1 / p.m))
    assert impact["v"] / v_in == pytest.approx(e, abs=tol)
    assert res.final_state.v[0] / v_in == pytest.approx(e, abs=tol)


@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("e", RESTITUTIONS)
def test_restitution_pair(law, e):
    # Two spheres high above the floor; uniform gravity does not change their relative speed.
    p = ColumnParams(N=2, e_p=e, contact_law=law, g=1e-6, a_over_d=0.0, tau_r=0.02)
    y1 = p.r + 0.01
    dt = 0.01 * p.dt_stable
    res = simulate_dem(p, 1, dt=dt, state=dem_state(p, [y1, y1 + p.d + 1e-4], [0.05, -0.05]))
    v1, v2 = res.final_state.v
    assert len(res.floor_impacts) == 0
    tol = _restitution_tolerance(law, e, dt * math.sqrt(2 * p.K1 / p.m))
    assert (v2 - v1) / 0.1 == pytest.approx(e, abs=tol)


# ----------------------------------------------------------------------------- the a_max rule
def _wb(a, a_max, K1, K2, rule=RESIDUAL_KEEP):
    """One law-A evaluation as the kernels do it: ``(F, a_max, loss closed)``."""
    res = unload_ratio(K1, K2)
    F, new_max = wb_force(a, a_max, K1, K2, res)
    a_max, closed = wb_history(a, new_max, K2, res, 0.5 * K1 * res, rule)
    return F, a_max, closed


def test_walton_braun_keeps_a_max_until_the_contact_opens():
    K1, K2 = 1.0, 4.0  # e = 0.5, a_res = a_max (1 - K1/K2) = 0.75 a_max
    assert _wb(2.0, 0.0, K1, K2) == (2.0, 2.0, 0.0)
    a_max = 2.0
    for a in (1.4, 1.0, 0.2):  # unloaded below a_res = 1.5: no force, history kept
        F, a_max, closed = _wb(a, a_max, K1, K2)
        assert (F, a_max, closed) == (0.0, 2.0, 0.0)
    F, a_max, _ = _wb(1.8, a_max, K1, K2)  # reloading climbs the K2 line from a_res
    assert F == pytest.approx(K2 * (1.8 - 1.5)) and a_max == 2.0
    F, a_max, closed = _wb(0.0, a_max, K1, K2)  # the contact opens: history forgotten, and
    assert (F, a_max) == (0.0, 0.0)             # its loss (the area between the lines) closed
    assert closed == pytest.approx(0.5 * 0.75 * 4.0)
    F, a_max, _ = _wb(0.2, a_max, K1, K2)  # a new contact loads on K1
    assert F == pytest.approx(0.2) and a_max == 0.2


def test_walton_braun_lower_rule_moves_the_residual_overlap_with_the_spheres():
    K1, K2 = 1.0, 4.0
    F, a_max, closed = _wb(1.4, 2.0, K1, K2, RESIDUAL_LOWER)  # below a_res = 1.5: no force
    assert F == 0.0 and a_max == pytest.approx(1.4 / 0.75)    # a_res moved down to a = 1.4
    assert closed == pytest.approx(0.5 * 0.75 * (4.0 - a_max**2))
    F, a_max2, closed = _wb(1.5, a_max, K1, K2, RESIDUAL_LOWER)  # reloading from a = 1.4
    assert F == pytest.approx(K2 * (1.5 - 1.4)) and (a_max2, closed) == (a_max, 0.0)
    assert _wb(1.5, 2.0, K1, K2)[0] == 0.0  # the default rule still carries no force there


def test_geometric_contact_outlasts_the_force_by_the_residual_crossing():
    # docs/physics.md: force for (pi/2)(sqrt(m/K1) + sqrt(m/K2)); the overlap lasts
    # sqrt(m/K1)(1-e^2)/e longer.  Moving the residual overlap with the sphere instead would end both together.
    e = 0.5
    p = ColumnParams(N=1, e_f=e, g=1e-6, a_over_d=0.0, tau_r=0.01)
    gap, v_in = 1e-5, 0.1
    dt = 0.002 * p.dt_stable
    res = simulate_dem(p, 1, dt=dt, state=dem_state(p, [p.r + gap], [-v_in]))
    tau = math.sqrt(p.m / p.K1)
    expected = 0.5 * math.pi * tau * (1 + e) + tau * (1 - e**2) / e
    assert res.floor_impacts["t"][0] - gap / v_in == pytest.approx(expected, rel=1e-4)


# ----------------------------------------------------------------------------- rest and energy
@pytest.mark.parametrize("law", LAWS)
def test_unforced_column_stays_at_equilibrium(law):
    p = ColumnParams(N=20, a_over_d=0.0, tau_r=1.0 - 1.0 / 30.0, contact_law=law)  # T = 1 s
    res = simulate_dem(p, 1, record=("positions",))
    y_eq, _ = equilibrium(p)
    assert res.t[-1] == pytest.approx(1.0)
    assert np.abs(res.positions - y_eq).max() < 1e-9 * p.d


@pytest.mark.parametrize("law", LAWS)
def test_equilibrium_balances_gravity(law):
    p = ColumnParams(N=7, contact_law=law, e_p=0.6, e_f=0.8)
    res = simulate_dem(p, 0)
    assert np.abs(res.final_state.acc).max() < 1e-9 * p.g


def _max_residual(p, state, taps, fractions):
    out = []
    for frac in fractions:
        res = simulate_dem(p, taps, dt=frac * p.dt_stable, state=state, record_dt=p.T / 400)
        out.append(res.stats["energy_residual_max_abs"])
    return np.array(out)


@pytest.mark.parametrize("law", LAWS)
def test_elastic_unforced_energy_is_conserved_to_second_order(law):
    p = ColumnParams(N=5, e_p=1.0, e_f=1.0, a_over_d=0.0, tau_r=0.1, contact_law=law)
    y, v = equilibrium(p)
    launch = dem_state(p, y, v + np.linspace(0.3, 0.1, p.N))  # flies apart, lands, collides
    fractions = 0.2 / 2.0 ** np.arange(6)
    err = _max_residual(p, launch, 1, fractions)
    # Each contact opening or closing falls at a random phase inside its step, so successive
    # halvings scatter about the trend; the slope over a 32x range of dt is the order.
    order = np.polyfit(np.log(fractions), np.log(err), 1)[0]
    assert 1.6 < order < 2.4, (err, order)
    kinetic = 0.5 * p.m * np.sum(np.linspace(0.3, 0.1, p.N) ** 2)
    assert err[-1] < 1e-4 * kinetic


@pytest.mark.parametrize("law,min_order", [("walton-braun", 1.7), ("bilinear", 0.9)])
def test_forced_energy_balance_converges(law, min_order):
    # Law A's forces depend on positions only: Verlet's second order.  Law B switches stiffness
    # on the half-step velocity's sign, a first-order error at every turning point.
    p = ColumnParams(N=5, e_p=0.9, e_f=0.8, contact_law=law)
    fractions = 0.2 / 2.0 ** np.arange(6)
    res = [simulate_dem(p, 1, dt=f * p.dt_stable) for f in fractions]
    err = np.array([r.stats["energy_residual_max"] for r in res])
    order = np.polyfit(np.log(fractions), np.log(err), 1)[0]
    assert order > min_order, (err, order)
    assert err[-1] < 1e-3
    # the balance is not trivially zero: the floor did work and the laws dissipated it
    assert res[-1].stats["floor_work_abs"] > 3 * p.N * p.m * p.g * p.d
    assert res[-1].stats["dissipated"] > 0.5 * res[-1].stats["floor_work"]


# ----------------------------------------------------------------------------- continuation
@pytest.mark.parametrize("law", LAWS)
def test_continuation_is_bitwise(law):
    p = ColumnParams(N=20, contact_law=law)  # Fig. 1: at t = 3T the column rests, contacts closed
    rec = ("ybar", "positions")
    whole = simulate_dem(p, 6, record=rec)
    first = simulate_dem(p, 3, record=rec)
    second = simulate_dem(p, 3, record=rec, state=first.final_state)
    chunks = list(iter_dem(p, 6, record=rec))
    assert len(whole.floor_impacts) > 6
    for parts in ([first, second], chunks):
        for name in ("t", "ybar", "positions"):
            joined = np.concatenate([getattr(r, name) for r in parts])
            assert np.array_equal(joined, getattr(whole, name)), name
        assert np.array_equal(np.concatenate([r.tap_samples for r in parts]), whole.tap_samples)
        assert np.array_equal(np.concatenate([r.floor_impacts for r in parts]),
                              whole.floor_impacts)
        end = parts[-1].final_state
        for name in ("y", "v", "acc", "a_max"):
            assert np.array_equal(getattr(end, name), getattr(whole.final_state, name))
    # tap samples fall on t = kT exactly
    assert np.array_equal(whole.tap_samples["t"], np.arange(7) * p.T)


def test_chunking_and_impact_buffer_flushes_change_nothing(monkeypatch):
    p = ColumnParams(N=20)  # Fig. 1: hundreds of floor impacts per tap
    ref = simulate_dem(p, 2)
    monkeypatch.setattr(dem, "IMPACT_BUFFER", 3)
    monkeypatch.setattr(dem, "CHUNK_SPHERE_STEPS", 20 * 997)
    small = simulate_dem(p, 2)
    assert len(ref.floor_impacts) > 10 * 3
    assert np.array_equal(small.floor_impacts, ref.floor_impacts)
    assert np.array_equal(small.ybar, ref.ybar)
    assert np.array_equal(small.final_state.y, ref.final_state.y)


@pytest.mark.parametrize("kw", [{"N": 20}, {"N": 7, "K1": 50.0, "a_over_d": 2.0, "tau_r": 0.1}],
                         ids=["fig1", "penalty"])
def test_layouts_give_the_same_trajectory_bit_for_bit(monkeypatch, kw):
    # The scalar and the vector layouts perform the same operations in the same order; the
    # second case reaches the penalty region (the vector layout's scalar pass).
    p = ColumnParams(**kw)
    runs = {}
    for layout in (_advance_fused, _advance_vector):
        monkeypatch.setattr(dem, "advance", layout)
        runs[layout] = simulate_dem(p, 2, record=("positions",))
    fused, vector = runs.values()
    assert fused.stats["max_overlap"] > (0.1 if "K1" in kw else 0.0)
    assert len(fused.floor_impacts) > 2
    assert np.array_equal(fused.positions, vector.positions)
    assert np.array_equal(fused.floor_impacts, vector.floor_impacts)
    for name in ("y", "v", "acc", "a_max"):
        assert np.array_equal(getattr(fused.final_state, name), getattr(vector.final_state, name))
    assert vector.stats["energy_residual_max"] == pytest.approx(
        fused.stats["energy_residual_max"], rel=1e-6)


def test_floor_impact_phase_and_tap_samples_are_consistent():
    p = ColumnParams(N=3, a_over_d=1.0, f=15.0, tau_r=0.1)
    res = simulate_dem(p, 4, record=("ybar",), record_dt=p.T / 2000)
    fi = res.floor_impacts
    assert np.allclose(fi["phase"], p.omega * np.mod(fi["t"], p.T))
    k = np.searchsorted(res.t, res.tap_samples["t"])
    assert np.array_equal(res.t[k], res.tap_samples["t"])
    assert np.array_equal(res.ybar[k], res.tap_samples["ybar"])


# ----------------------------------------------------------------------------- naive step
def _random_state(p, rng, y0):
    """Overlaps from open to the penalty region, random histories and relative velocities."""
    N = p.N
    a = rng.uniform(-0.05, 0.45, N) * np.r_[p.r, np.full(N - 1, p.d)]
    y = np.empty(N)
    y[0] = y0 + p.r - a[0]
    for i in range(1, N):
        y[i] = y[i - 1] + p.d - a[i]
    v = rng.normal(0.0, 0.3, N)
    a_max = np.maximum(a, 0.0) * rng.uniform(0.5, 4.0, N)  # some below their residual overlap
    acc = rng.normal(0.0, 50.0, N)
    return y, v, acc, a_max


LAYOUTS = [("walton-braun", "keep", _advance_fused), ("walton-braun", "keep", _advance_vector),
           ("walton-braun", "lower", _advance_fused), ("walton-braun", "lower", _advance_vector),
           ("bilinear", "keep", _advance_fused)]


@pytest.mark.parametrize("law,residual,layout", LAYOUTS,
                         ids=["A-fused", "A-vector", "A-lower-fused", "A-lower-vector", "B-fused"])
def test_kernel_step_equals_naive_step(law, residual, layout):
    rng = np.random.default_rng(7)
    p = ColumnParams(N=6, e_p=0.6, e_f=0.8, a_over_d=0.7, f=12.0, contact_law=law)
    model = dem_column(p, residual)
    n = math.ceil(p.pulse_duration / p.dt_default)
    h = p.pulse_duration / n
    consts = {"m": p.m, "g": p.g, "r": p.r, "d": p.d, "K1": p.K1, "e_f": p.e_f, "e_p": p.e_p,
              "law": law, "penalty": True, "s_p": 0.2, "v_band": 1e-9 * math.sqrt(p.g * p.d),
              "residual": residual}
    penalised = lowered = 0
    for _ in range(40):
        j = int(rng.integers(0, n - 1))
        y0_old, _ = naive.floor(j * h, p.a, p.omega)
        y, v, acc, a_max = _random_state(p, rng, y0_old)
        a_max_in = a_max.copy()
        y0_new, _ = naive.floor((j + 1) * h, p.a, p.omega)
        want = naive.step(y, v, acc, a_max, h, y0_old, y0_new, consts)
        accum, err = new_accumulators(), np.zeros(4)
        held = history_loss(a_max, model.kernel)
        status, j_end, _, _ = layout(y, v, acc, a_max, accum, model.kernel, True, n, j, j + 1, h,
                                     0.0, 0.0, 1, np.empty(0), np.empty(0), np.empty((0, p.N)),
                                     0, np.empty((4, 3)), 0, err)
        assert (status, j_end) == (0, j + 1), err
        dissipated = accum[0]["dissipated_closed"] + history_loss(a_max, model.kernel) - held
        for got, ref in zip((y, v, acc, a_max, accum[0]["floor_force"]), want):
            np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12 * np.max(np.abs(ref)))
        # law A's step dissipation is a difference of the histories' held losses
        assert dissipated == pytest.approx(want[5], rel=1e-10, abs=1e-13 * held)
        new = naive.overlaps(want[0], y0_new, p.r, p.d)
        penalised += np.any(new / np.r_[p.r, np.full(p.N - 1, p.d)] > 0.2)
        if law == "walton-braun":  # histories below max(a_max, a): lowered by the rule
            lowered += np.sum((new > 0) & (want[3] < np.maximum(a_max_in, new) * (1 - 1e-12)))
    assert penalised > 10  # the penalty region was exercised
    assert (lowered > 10) == (residual == "lower")


def _naive_run(p, state, dt, residual):
    """Whole taps of the naive step with the floor at rest (``a = 0``), segments as the DEM's."""
    consts = {"m": p.m, "g": p.g, "r": p.r, "d": p.d, "K1": p.K1, "e_f": p.e_f, "e_p": p.e_p,
              "law": p.contact_law, "penalty": True, "s_p": 0.2,
              "v_band": 1e-9 * math.sqrt(p.g * p.d), "residual": residual}
    y, v, acc, a_max = state.y.copy(), state.v.copy(), state.acc.copy(), state.a_max.copy()
    for length in (p.pulse_duration, p.tau_r):
        n = math.ceil(length / dt)
        for _ in range(n):
            y, v, acc, a_max, _, _ = naive.step(y, v, acc, a_max, length / n, 0.0, 0.0, consts)
    return y, v, a_max


def test_residual_lower_run_equals_naive_liggghts_rule():
    # Four soft-restitution spheres, slightly apart, dropped onto the floor: contacts unload
    # into their residual overlaps and reload there, where the two rules differ.
    p = ColumnParams(N=4, e_p=0.5, e_f=0.5, a_over_d=0.0, f=60.0, tau_r=0.004)
    y, v = equilibrium(p)
    start = dem_state(p, y + (0.1 + 0.02 * np.arange(p.N)) * p.d, v - 0.3)
    dt = 0.02 * p.dt_stable
    runs = {rule: simulate_dem(p, 1, dt=dt, state=start, residual=rule, record=("positions",))
            for rule in ("keep", "lower")}
    for rule, res in runs.items():
        y_ref, v_ref, a_ref = _naive_run(p, start, dt, rule)
        np.testing.assert_allclose(res.final_state.y, y_ref, rtol=0, atol=1e-9 * p.d)
        np.testing.assert_allclose(res.final_state.v, v_ref, rtol=1e-7, atol=1e-9)
        np.testing.assert_allclose(res.final_state.a_max, a_ref, rtol=1e-7, atol=1e-12 * p.d)
        assert res.stats["energy_residual_max"] < 1e-3  # the balance holds under either rule
    gap = np.abs(runs["keep"].positions - runs["lower"].positions).max()
    assert gap > 1e-4 * p.d  # the rules differ on this run


def test_residual_rule_is_checked():
    p = ColumnParams(N=2)
    with pytest.raises(ValueError, match=r"residual = 'liggghts' is not one of \('keep', 'lower'\)"):
        simulate_dem(p, 1, residual="liggghts")
    with pytest.raises(ValueError, match="needs contact_law = 'walton-braun'"):
        simulate_dem(p.copy(contact_law="bilinear"), 1, residual="lower")
    with pytest.raises(ValueError, match="residual = 3 is not one of"):
        next(iter_dem(p, 1, residual=3))
    # the registry's DEM carries the option; an unknown value lists the known ones
    from tapcore.models import model
    m = model("dem", p, residual="lower")
    assert m.options["residual"] == "lower" and model("dem", p).options["residual"] == "keep"
    assert np.array_equal(m.simulate(1).final_state.y,
                          simulate_dem(p, 1, residual="lower").final_state.y)
    with pytest.raises(ValueError, match="keep.*lower"):
        model("dem", p, residual="liggghts")


# ----------------------------------------------------------------------------- errors
@pytest.mark.parametrize("law", LAWS)
def test_penalty_stops_a_violent_tap_that_passes_through_without_it(law):
    # Soft springs (K1 = 50 N/m) let a 1.9 m/s floor drive sphere 1 through it (r sqrt(K1/m) =
    # 1.4 m/s would be needed to stop it within r on K1 alone).
    p = ColumnParams(N=3, K1=50.0, a_over_d=2.0, f=15.0, tau_r=0.1, contact_law=law)
    with pytest.raises(SimulationError, match="passed through the floor contact"):
        simulate_dem(p.copy(penalty=False), 1)
    res = simulate_dem(p, 1, record=("positions",))
    floor_overlap = p.r - (res.positions[:, 0] - 0.0)
    assert res.stats["max_overlap"] > 0.2 * 0.5  # the penalty region was reached
    assert np.all(floor_overlap < p.r) and np.all(np.diff(res.positions, axis=1) > 0)


def test_unstable_penalty_step_is_refused():
    p = ColumnParams(N=3, K1=50.0, a_over_d=3.0, f=15.0, tau_r=0.1)
    with pytest.raises(SimulationError, match=r"unstable.*must be below [0-9.e-]+ s"):
        simulate_dem(p, 1, dt=0.05 * p.dt_stable)


def test_dt_at_or_above_the_stability_limit_is_a_value_error():
    p = ColumnParams(N=4)
    for dt in (1.01 * p.dt_stable, p.dt_stable):
        with pytest.raises(ValueError, match=f"not below the stability limit.*{p.dt_stable:.6g}"):
            simulate_dem(p, 1, dt=dt)
    for bad in (0.0, -1e-6, float("nan")):
        with pytest.raises(ValueError, match="dt"):
            simulate_dem(p, 1, dt=bad)
    assert simulate_dem(p, 0, dt=0.999 * p.dt_stable).stats["steps"] == 0


def test_verlet_at_the_stability_limit_itself_grows_an_oscillation():
    """Why the limit is open: one free oscillator at omega dt = 2 (eigenvalue -1 twice) grows
    linearly; just below, it stays bounded (numpy reference of the kernel's update)."""
    def amplitude(w_dt, steps=2000):
        x, v, h = 1.0, 1.0, w_dt
        a = -x
        for _ in range(steps):
            v += 0.5 * h * a
            x += h * v
            a = -x
            v += 0.5 * h * a
        return abs(x) + abs(v)
    assert amplitude(2.0) > 100 and amplitude(1.99) < 30


def test_bad_arguments_are_value_errors():
    p = ColumnParams(N=2)
    for kw in ({"record": ("velocity",)}, {"record_dt": 0.0}, {"record_dt": float("inf")}):
        with pytest.raises(ValueError):
            simulate_dem(p, 1, **kw)
    for taps in (-1, 1.5):
        with pytest.raises(ValueError, match="taps"):
            simulate_dem(p, taps)
    with pytest.raises(ValueError, match="spheres"):
        simulate_dem(p, 1, state=simulate_dem(p.copy(N=3), 0).final_state)


def test_nan_state_is_a_simulation_error():
    p = ColumnParams(N=3)
    y, v = equilibrium(p)
    v[1] = np.nan
    with pytest.raises(SimulationError, match="NaN"):
        simulate_dem(p, 1, state=dem_state(p, y, v))


def test_recording_ybar_allocates_nothing_per_step():
    p = ColumnParams(N=50, K1=2e3, tau_r=0.02, f=30.0)

    def peak(dt):
        simulate_dem(p, 1, dt=dt)  # compile and warm caches outside the measurement
        tracemalloc.start()
        res = simulate_dem(p, 20, dt=dt)
        size = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        return size, res.stats["steps"]

    coarse, steps_coarse = peak(p.dt_default)
    fine, steps_fine = peak(p.dt_default / 8)
    assert steps_fine > 7 * steps_coarse
    assert fine < 1.2 * coarse + 10_000  # 8x the steps, the same memory
    assert fine < 0.01 * steps_fine * p.N * 8
