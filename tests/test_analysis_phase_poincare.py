"""Phase map Lambda (eq. 16) and Poincare section S (eq. 15): crossing times against an analytic
flight, fixed points on synthetic cycles, what the DEM at the paper's Fig. 1 gives, the rest height
against the DEM's equilibrium, and the map's section rebuilt from its flights."""

import math

import numpy as np
import pytest

from tapcore import ColumnParams, models
from tapcore.analysis import phase_map, poincare
from tapcore.analysis.phase import _from_times, downward_crossings
from tapcore.dem import equilibrium


def test_downward_crossings_of_a_parabola_match_the_analytic_time():
    g, V, h = 9.81, 2.0, 0.1
    t = np.linspace(0.0, 0.5, 20001)
    y = V * t - 0.5 * g * t * t
    expected = (V + math.sqrt(V * V - 2 * g * h)) / g  # the falling root only
    got = downward_crossings(t, y, h)
    assert got.size == 1 and got[0] == pytest.approx(expected, abs=1e-7)


def test_fixed_points_of_lambda_and_lambda_squared_on_synthetic_cycles():
    T = 0.45
    one = _from_times("x", np.arange(20) * T + 0.1, T, 0.0, 1e-3)
    assert one.fixed1 == pytest.approx([0.1]) and one.fixed2.size == 0
    two = _from_times("x", np.arange(20) * T + np.where(np.arange(20) % 2, 0.1, 0.3), T, 0.0,
                      1e-3)
    assert two.fixed1.size == 0
    np.testing.assert_allclose(two.fixed2, [[0.1, 0.3]])
    rng = np.random.default_rng(1)
    chaos = _from_times("x", np.arange(50) * T + rng.uniform(0, T, 50), T, 0.0, 1e-4)
    assert chaos.fixed1.size == 0


def test_dem_at_fig1_phase_map_has_one_landing_per_tap_and_a_fixed_point():
    """Recorded finding: at Fig. 1 (f = 15 Hz, a/d = 0.5, N = 20) the column settles before every
    tap (classify: rest, period 1) and lands once per tap, ~0.27 s after the tap start.  The
    landing phase jitters by ~1% of T from tap to tap (the settled column's elastic jitter seeds
    the next lift), so Lambda has a fixed point at tol = 2% of T, not at the default 1e-3."""
    p = ColumnParams()  # the paper's Fig. 1
    pm = phase_map("dem", p, taps=8, transient=2)
    assert pm.tau.size == 8  # one downward crossing per tap
    assert np.ptp(pm.phase) < 0.02 * p.T
    assert np.all((0.25 < pm.phase) & (pm.phase < 0.29))
    loose = phase_map(_run_fig1(p), tol=0.02)
    assert loose.fixed1.size == 1 and loose.fixed2.size == 0


def _run_fig1(p):
    dem = models.model("dem", p)
    return dem.simulate(8, state=dem.simulate(2).final_state, record=("ybar",))


def test_rest_height_equals_the_dem_equilibrium_mean():
    for p in (ColumnParams(), ColumnParams(N=3, K1=1e4)):
        assert models.model("dem", p).rest_height() == pytest.approx(
            np.mean(equilibrium(p)[0]), rel=1e-14)


def test_poincare_of_a_column_without_taps_is_the_rest_point():
    sec = poincare("dem", ColumnParams(a_over_d=0.0), taps=3)
    np.testing.assert_allclose(sec.y, 0.0, atol=1e-9)
    np.testing.assert_allclose(sec.w, 0.0, atol=1e-6)
    assert sec.rest.all() and sec.points.shape == (4, 2)


def test_map_poincare_rebuilds_flights_and_rests():
    # Locked: the ball rests before every tap start (y = w = 0, flagged).
    sec = poincare("map", ColumnParams(f=10.0, a_over_d=0.02), taps=5, transient=3)
    assert sec.rest.all() and np.all(sec.y == 0) and np.all(sec.w == 0)
    # In flight the section point lies on the parabola of the last impact: the apex height
    # y + w^2/2 (in units of d and g d) is V^2/(2 g d) <= (g v_max/2 omega)^2/(2 g d).
    p = ColumnParams(f=10.0, a_over_d=0.3)
    sec = poincare("map", p, taps=30)
    fly = ~sec.rest
    assert fly.any() and np.all(sec.y[fly] >= -1e-12)
    apex = sec.y[fly] + 0.5 * sec.w[fly] ** 2
    assert np.all(apex <= (p.gamma * p.g / (2 * p.omega)) ** 2 / (2 * p.g * p.d) * 1.0001
                  / (1 - p.e_f) ** 2)


@pytest.mark.parametrize("model", ["map", "hard_ball", "reduced", "dem"])
def test_every_model_without_taps_sits_at_the_common_origin(model):
    """Common units: with a = 0 every model's section is the rest point (0, 0) within the soft
    models' start offset (the reduced ball starts at the DEM's mean, not its own equilibrium)."""
    p = ColumnParams(N=5, a_over_d=0.0)
    sec = poincare(model, p, taps=4)
    assert np.all(np.abs(sec.y) < 1e-3) and np.all(np.abs(sec.w) < 1e-2)
    assert sec.rest.all()
