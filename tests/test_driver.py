"""tapcore.driver: the checks, the start, the per-tap iterator and the Result every simulated
model shares."""

import numpy as np
import pytest

from tapcore import ColumnParams, driver
from tapcore.dem import DEMState, iter_dem, simulate_dem
from tapcore.hard_ball import HardBallState, iter_hard_ball, simulate_hard_ball
from tapcore.reduced import iter_reduced, simulate_reduced
from tapcore.reduced_exact import ReducedExactState

P = ColumnParams(N=3, f=20.0, tau_r=0.05, a_over_d=1.0)

#: (simulate, iterate, keywords) of every simulated model and integrator.
RUNS = {
    "dem": (simulate_dem, iter_dem, {}),
    "reduced-exact": (simulate_reduced, iter_reduced, {}),
    "reduced-verlet": (simulate_reduced, iter_reduced, {"integrator": "verlet"}),
    "hard_ball": (simulate_hard_ball, iter_hard_ball, {}),
}


@pytest.mark.parametrize("name", RUNS)
def test_per_tap_chunks_concatenate_to_the_long_run_bit_for_bit(name):
    simulate, iterate, kw = RUNS[name]
    whole = simulate(P, 3, record=("ybar", "positions"), **kw)
    chunks = list(iterate(P, 3, record=("ybar", "positions"), **kw))
    assert [c.final_state.k for c in chunks] == [1, 2, 3]  # each chunk keeps its own state
    for key in ("t", "ybar", "positions", "tap_samples", "floor_impacts"):
        np.testing.assert_array_equal(np.concatenate([getattr(c, key) for c in chunks]),
                                      getattr(whole, key))
    # and a run continued from a final_state is the rest of the long run
    first = simulate(P, 1, record=("ybar",), **kw)
    rest = simulate(P, 2, record=("ybar",), state=first.final_state, **kw)
    np.testing.assert_array_equal(np.concatenate([first.ybar, rest.ybar]), whole.ybar)
    assert first.final_state.k == 1  # continuing copied it, never advanced it


@pytest.mark.parametrize("name", RUNS)
def test_every_model_refuses_bad_common_arguments_alike(name):
    simulate, iterate, kw = RUNS[name]
    for bad, match in (({"taps": -1}, "taps = -1 is outside"), ({"taps": 1.5}, "taps = 1.5"),
                       ({"record": ("z",)}, "record = "), ({"record_dt": 0.0}, "record_dt = 0.0"),
                       ({"state": object()}, "state must be the final_state of")):
        args = {"taps": 1, **kw, **bad}
        with pytest.raises(ValueError, match=match):
            simulate(P, **args)
        with pytest.raises(ValueError, match=match):
            iterate(P, **args)  # checked when called, not at the first tap


def test_the_three_states_share_one_base():
    for cls in (DEMState, ReducedExactState, HardBallState):
        assert issubclass(cls, driver.TapState)
        assert {"model", "k", "t", "params", "dissipated", "floor_work"} <= set(
            cls.__dataclass_fields__)
    dem = simulate_dem(P, 1, record=()).final_state
    with pytest.raises(ValueError, match="final_state of a 'hard_ball' result, got DEMState"):
        simulate_hard_ball(P, 1, state=dem)
    with pytest.raises(ValueError, match="got DEMState of 'dem'"):
        simulate_reduced(P, 1, state=dem)


def test_check_dt_names_the_limit():
    assert driver.check_dt(None, 1e-3, 2e-5) == 2e-5
    assert driver.check_dt(0.999e-3, 1e-3, 2e-5) == 0.999e-3
    for above in (1e-3, 1.1e-3):
        with pytest.raises(ValueError, match="not below the stability limit dt_stable = 0.001 s"):
            driver.check_dt(above, 1e-3, 2e-5)
    for bad in (0.0, -1.0, float("nan"), "1e-5", True):
        with pytest.raises(ValueError, match="dt = "):
            driver.check_dt(bad, 1e-3, 2e-5)


def test_record_defaults_and_result_fields():
    record, rdt = driver.check_record(None, None, P)
    assert record == () and rdt == min(P.pulse_duration / 20, P.T / 200)
    t, y = np.arange(3.0), np.arange(3.0) * 2
    res = driver.result("dem", P, driver.tap_samples([0], [0.0], [1.0], [0.0]),
                        driver.floor_impacts([]), None, {}, ("ybar",), t=t, ybar=y, positions=y)
    assert res.t is t and res.ybar is y and res.positions is None and res.params == P.values()
    res = driver.result("dem", P, res.tap_samples, res.floor_impacts, None, {}, (), t=t, ybar=y)
    assert res.t is None and res.ybar is None


def test_impacts_and_energy_balance():
    imp = driver.floor_impacts([np.array([[1.0, 2.0, 3.0]]), np.array([[4.0, 5.0, 6.0]])])
    assert imp["t"].tolist() == [1.0, 4.0] and imp["v"].tolist() == [3.0, 6.0]
    stats = driver.energy_stats(-2.0, 1.0, 3.0, 4.0, 10.0)
    assert stats["energy_residual"] == 0.5 and stats["energy_scale"] == 4.0
    assert driver.energy_stats(-2.0, 1.0, 0.0, 0.0, 10.0)["energy_residual"] == 0.2


@pytest.mark.parametrize("integrator", ["exact", "verlet"])
def test_a_record_finer_than_memory_allows_is_refused_before_any_work(integrator):
    p = ColumnParams(N=2)
    with pytest.raises(ValueError, match=r"record_dt = 1e-12 s would record 4.33e\+11 values a "
                                         r"tap .* above 1e\+07"):
        simulate_dem(p, 1, integrator=integrator, record_dt=1e-12)
    with pytest.raises(ValueError, match="3.9e\\+07 values a tap"):  # (1 + N) values a sample
        simulate_dem(p, 1, integrator=integrator, record_dt=p.T / 1.3e7,
                     record=("ybar", "positions"))
    quiet = simulate_dem(p, 1, integrator=integrator, record=(), record_dt=1e-12)
    assert quiet.ybar is None and quiet.tap_samples["ybar"].size == 2
