"""Phase map Lambda (eq. 16): crossing times against an analytic flight, fixed points on
synthetic cycles, and what the DEM at the paper's Fig. 1 gives."""

import math

import numpy as np
import pytest

from tapcore import ColumnParams, models
from tapcore.analysis import phase_map
from tapcore.analysis.phase import _from_times, downward_crossings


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
