"""classify: known periods on synthetic sequences, the 0-1 test on chaotic and quasi-periodic
sequences, rest, and the tolerance's meaning (relative to the sample scale)."""

import numpy as np
import pytest

from tapcore.analysis import KINDS, classify
from tapcore.analysis.periods import RTOL, zero_one_test


def _noisy_cycle(values, n, noise, seed=0):
    x = np.tile(np.asarray(values, dtype=float), n // len(values) + 1)[:n]
    return x + np.random.default_rng(seed).uniform(-noise, noise, n)


@pytest.mark.parametrize("cycle", [[3.0], [3.0, 5.0], [3.0, 5.0, 4.0], [3.0, 5.0, 4.0, 6.0]])
def test_known_periods_with_noise_below_tolerance(cycle):
    tol = RTOL * 6.0  # scale = max |x| ~ 6
    x = _noisy_cycle(cycle, 400, 0.2 * tol)  # differences <= 0.4 tol
    c = classify(x)
    assert (c.kind, c.period) == ("periodic", len(cycle))


def test_noise_above_tolerance_is_not_periodic():
    x = _noisy_cycle([3.0, 5.0], 400, 50 * RTOL * 5.0)
    assert classify(x).period == 0


def test_tolerance_is_relative_to_the_sample_scale():
    x = _noisy_cycle([1.0, 2.0], 400, 1e-3)
    assert classify(x).period == 0
    assert classify(1e3 * x + 1e6).period == 2  # same noise, larger scale: within tolerance
    assert classify(x, rtol=1e-2).period == 2


def test_logistic_map_is_chaotic_and_rotation_is_quasi_periodic():
    x = np.empty(1000)
    x[0] = 0.3
    for i in range(999):
        x[i + 1] = 3.9 * x[i] * (1 - x[i])
    c = classify(x)
    assert c.kind == "chaotic" and c.K > 0.9
    n = np.arange(1000)
    q = np.cos(2 * np.pi * n * (np.sqrt(5) - 1) / 2)  # irrational rotation
    c = classify(q)
    assert c.kind == "quasi-periodic" and abs(c.K) < 0.2
    assert zero_one_test(q) < 0.2 and zero_one_test(x) > 0.9


@pytest.mark.parametrize("slow", [0.02, 0.05, 0.1])
def test_a_short_window_reads_a_slow_second_frequency_as_chaos(slow):
    """The 0-1 test's limit that the atlas' 60 samples meet (the paper report's C7): a
    quasi-periodic sequence whose second frequency has a period of 25-125 samples grows
    ``p_c`` steadily over 60 samples, so ``K`` is high there; over 300 its displacement is
    bounded and ``K ~ 0``.  A chaotic sequence reads ``K ~ 1`` on both windows."""
    n = np.arange(300)
    x = np.cos(n * (np.sqrt(5) - 1) * np.pi) + 0.5 * np.cos(n * slow * np.pi * (1 + np.sqrt(2)) / 3)
    assert zero_one_test(x[:60]) > 0.5 and classify(x[:60]).kind == "chaotic"
    assert abs(zero_one_test(x)) < 0.1 and classify(x).kind == "quasi-periodic"
    y = np.empty(300)
    y[0] = 0.3
    for i in range(1, 300):
        y[i] = 3.9 * y[i - 1] * (1 - y[i - 1])
    assert zero_one_test(y[:60]) > 0.9 and zero_one_test(y) > 0.9


def test_rest_flag_makes_a_periodic_orbit_rest():
    x = np.tile([0.0, 1.0, 2.0], 50)
    rest = x == 0.0
    c = classify(x, rest=rest)
    assert (c.kind, c.period, c.code) == ("rest", 3, KINDS.index("rest"))
    assert classify(x).kind == "periodic"


def test_bad_samples_raise():
    with pytest.raises(ValueError, match="NaN"):
        classify([1.0, np.nan, 1.0])
    with pytest.raises(ValueError, match="at least 3"):
        classify([1.0, 2.0])  # too short for the 0-1 test's lags
    with pytest.raises(ValueError, match="at least 3"):
        zero_one_test(np.array([0.1, 0.7]))


def _naive_K(x, c):
    """Gottwald & Melbourne (2009), written out: p, q, M, D and the correlation, one c at a time."""
    n = x.size
    n_cut = max(n // 10, 2)
    j = np.arange(1, n + 1)
    p, q = np.cumsum(x * np.cos(j * c)), np.cumsum(x * np.sin(j * c))
    lags = np.arange(1, n_cut + 1)
    M = np.array([np.mean((p[k:] - p[:-k]) ** 2 + (q[k:] - q[:-k]) ** 2) for k in lags])
    D = M - np.mean(x) ** 2 * (1 - np.cos(lags * c)) / (1 - np.cos(c))
    return np.corrcoef(lags, D)[0, 1]


def test_zero_one_kernel_equals_the_naive_formula():
    from tapcore.analysis.periods import _frequencies, _zero_one_K

    x = np.random.default_rng(3).standard_normal(300).cumsum() * 0.1 + np.sin(np.arange(300))
    c = _frequencies(64, 0)
    np.testing.assert_allclose(_zero_one_K(x, c, 30), [_naive_K(x, ci) for ci in c],
                               rtol=1e-9, atol=1e-12)
    assert zero_one_test(x) == pytest.approx(np.median([_naive_K(x, ci) for ci in c]), abs=1e-12)
