"""tapcore.accuracy.measures: the report's error measures on runs whose errors are known."""

import math

import numpy as np
import pytest

from tapcore import ColumnParams
from tapcore.accuracy import measures as acc


def test_wasserstein_of_shifted_and_point_samples():
    rng = np.random.default_rng(0)
    a = rng.normal(size=500)
    assert acc.wasserstein(a, a + 0.3) == pytest.approx(0.3, rel=1e-12)
    assert acc.wasserstein([1.0, 1.0], [4.0]) == pytest.approx(3.0)
    assert acc.wasserstein(a, a) == 0.0


class _Run:
    def __init__(self, t, y):
        self.t, self.ybar = np.asarray(t), np.asarray(y)


def test_interpolation_error_estimate_is_exact_for_a_parabola():
    # Linear interpolation of y = c t^2 between samples h apart errs by c h^2/4 at midpoints.
    p = ColumnParams(d=1.0, K1=2.8e11)  # K1 scaled with the mass: the default contacts
    h, c = 1e-3, 7.0
    t = np.arange(0.0, p.T, h)
    est = acc.interpolation_error(_Run(t, c * t**2), p)
    assert est == pytest.approx(c * h**2 / 4, rel=1e-6)


def test_divergence_time_and_first_tap_error():
    p = ColumnParams(d=1.0, K1=2.8e11)  # K1 scaled with the mass: the default contacts
    t = np.linspace(0, 2 * p.T, 2001)
    ref = _Run(t, np.zeros_like(t))
    run = _Run(t, 1e-3 * np.exp(10 * t))  # reaches 0.1 at t = ln(100)/10
    assert acc.divergence_time(run, ref, p) == pytest.approx(math.log(100) / 10, abs=2 * t[1])
    assert acc.first_tap_error(run, ref, p) == pytest.approx(1e-3 * math.exp(10 * p.T), rel=1e-2)
