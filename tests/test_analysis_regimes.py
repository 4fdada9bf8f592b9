"""regime_map: each grid point equals the classification and exponent computed directly, the
simulated maps are progressive, and a failing point is recorded instead of losing the map."""

import numpy as np
import pytest

from tapcore import ColumnParams, models
from tapcore.analysis import KINDS, classify, iter_regime_map, orbit_diagram, regime_map, regimes
from tapcore.errors import SimulationError
from tapcore.impact_map import impact_map_lyapunov


def test_map_regime_points_equal_direct_computations():
    base = ColumnParams(f=10.0)
    xs, ys = np.array([0.05, 0.2, 0.6]), np.array([8.0, 15.0])
    rm = regime_map("map", ("a_over_d", xs), ("f", ys), base=base, transient=200, keep=100)
    assert rm.kinds.shape == (2, 3)
    for iy, f in enumerate(ys):
        row = base.copy(f=f)
        od = orbit_diagram("map", "a_over_d", xs, base=row, transient=200, keep=100)
        for ix, a in enumerate(xs):
            x = np.stack([od.aux["theta"][ix, :, 0], od.samples[ix, :, 0]], axis=1)
            c = classify(x, rest=od.rest[ix, :, 0])
            assert (rm.kinds[iy, ix], rm.periods[iy, ix]) == (c.code, c.period)
            p = row.copy(a_over_d=a)
            lam = impact_map_lyapunov(p.gamma, p.e_f, p.omega_T, 100, transient=200)[0]
            assert rm.exponents[iy, ix] == lam
    assert not np.isnan(rm.exponents).any()


def test_hard_ball_regime_map_is_progressive_and_matches_direct_runs():
    base = ColumnParams(N=4, f=10.0)
    x, y = ("a_over_d", [0.025, 0.125]), ("tau_r", [0.3, 0.4])
    calls = []
    rm = regime_map("hard_ball", x, y, base=base, transient=10, keep=40,
                    progress=lambda done, total: calls.append((done, total)))
    assert calls == [(k, 4) for k in range(1, 5)]
    points = list(iter_regime_map("hard_ball", x, y, base=base, transient=10, keep=40,
                                  lyapunov=False))
    assert sorted((ix, iy) for ix, iy, _, _ in points) == [(0, 0), (0, 1), (1, 0), (1, 1)]
    for ix, iy, c, lam in points:
        assert rm.kinds[iy, ix] == c.code and np.isnan(lam)
    assert all(KINDS[k] == "rest" for k in rm.kinds[:, 0])
    assert np.all(rm.exponents[:, 0] == -np.inf) and np.all(rm.exponents[:, 1] > 0)


def test_a_failing_point_is_recorded(monkeypatch):
    real = models.HardBall.simulate

    def flaky(self, taps, **kw):
        if self.params.a_over_d > 0.1:
            raise SimulationError("boom at a/d > 0.1")
        return real(self, taps, **kw)

    monkeypatch.setattr(models.HardBall, "simulate", flaky)
    rm = regime_map("hard_ball", ("a_over_d", [0.025, 0.125]), ("f", [10.0]),
                    base=ColumnParams(N=4), transient=2, keep=10, lyapunov=False)
    assert rm.kinds[0, 1] == regimes.FAILED and "boom" in rm.failures[(0, 1)]
    assert rm.kinds[0, 0] != regimes.FAILED and np.isnan(rm.exponents[0, 1])


def test_gamma_only_on_the_x_axis_of_the_map():
    with pytest.raises(ValueError, match="x axis"):
        regime_map("map", ("f", [10.0]), ("gamma", [1.0]))
    with pytest.raises(ValueError, match="gamma"):
        regime_map("hard_ball", ("gamma", [1.0]), ("f", [10.0]))
