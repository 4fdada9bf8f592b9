"""The first-root finder of the exact integrators (tapcore.roots), on functions whose roots are
known, and against a plain numpy scan on random ones."""

import math

import numpy as np
import pytest

from tapcore import roots


def _lay(poly=(0.0, 0.0, 0.0), terms=()):
    """Layout arrays from a quadratic and ``(freq, ca, sb)`` terms."""
    n = len(terms)
    freq = np.array([t[0] for t in terms] + [0.0])
    ca = np.array([t[1] for t in terms] + [0.0])
    sb = np.array([t[2] for t in terms] + [0.0])
    return np.array(poly, dtype=float), freq, ca, sb, n


def _amp(lay):
    _, _, ca, sb, n = lay
    amp = np.empty(max(n, 1))
    roots.amplitudes(ca, sb, n, amp)
    return amp


def _ts(freq, n, tau_max):
    fast = max(freq[:n], default=0.0)
    return 0.25 / fast if fast > 0 else tau_max


def first(lay, target, s, tau_max, t0=0.0):
    poly, freq, ca, sb, n = lay
    return roots.first_crossing(poly, freq, ca, sb, n, target, s, tau_max,
                                _ts(freq, n, tau_max), t0, 0.0, False)


def f(lay, tau):
    poly, freq, ca, sb, n = lay
    return roots.evaluate(poly, freq, ca, sb, n, tau)[0]


def test_evaluate_and_derivative_match_the_formula():
    lay = _lay((0.3, -1.2, 0.7), ((3.0, 0.5, -0.25), (11.0, 0.1, 0.2)))
    tau = np.linspace(0, 2, 7)
    want = 0.3 - 1.2 * tau + 0.7 * tau**2 + 0.5 * np.cos(3 * tau) - 0.25 * np.sin(3 * tau) \
        + 0.1 * np.cos(11 * tau) + 0.2 * np.sin(11 * tau)
    dwant = -1.2 + 1.4 * tau - 1.5 * np.sin(3 * tau) - 0.75 * np.cos(3 * tau) \
        - 1.1 * np.sin(11 * tau) + 2.2 * np.cos(11 * tau)
    got = np.array([roots.evaluate(*lay, t) for t in tau])
    np.testing.assert_allclose(got[:, 0], want, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(got[:, 1], dwant, rtol=1e-14, atol=1e-14)
    poly, freq, ca, sb, n = lay
    dp, dc, ds = np.empty(3), np.empty(2), np.empty(2)
    roots.derivative(poly, freq, ca, sb, n, dp, dc, ds)
    np.testing.assert_allclose([roots.evaluate(dp, freq, dc, ds, n, t)[0] for t in tau], dwant,
                               rtol=1e-14, atol=1e-14)


def test_a_sine_rising_through_a_level():
    # sin(w tau) = 0.5 first at w tau = pi/6 (upward); downward first at 5 pi/6
    w = 7.0
    lay = _lay(terms=((w, 0.0, 1.0),))
    assert first(lay, 0.5, 1.0, 10.0) == pytest.approx(math.pi / 6 / w, rel=1e-14)
    assert first(lay, 0.5, -1.0, 10.0) == pytest.approx(5 * math.pi / 6 / w, rel=1e-14)


def test_the_first_of_several_roots():
    # a fast ripple on a slow wave, 0.3 cos(tau) + 0.05 sin(40 tau) = 0.28, has many roots;
    # the first one must be returned
    lay = _lay(terms=((1.0, 0.3, 0.0), (40.0, 0.0, 0.05)))
    tau = first(lay, 0.28, 1.0, 20.0)
    grid = np.linspace(0, 20, 2_000_001)
    vals = 0.3 * np.cos(grid) + 0.05 * np.sin(40 * grid) - 0.28
    up = np.nonzero((vals[:-1] < 0) & (vals[1:] >= 0))[0]
    assert up.size > 5
    assert tau == pytest.approx(grid[up[0] + 1], abs=2e-5)
    assert f(lay, tau) - 0.28 >= 0 and abs(f(lay, tau) - 0.28) < 1e-14


def test_a_parabola_crossing_and_a_graze():
    # 1 - (tau - 1)^2 = c: roots at 1 -+ sqrt(1 - c)
    lay = _lay((0.0, 2.0, -1.0))
    assert first(lay, 0.75, 1.0, 5.0) == pytest.approx(0.5, rel=1e-14)
    assert first(lay, 0.75, -1.0, 5.0) == pytest.approx(1.5, rel=1e-14)
    # the apex is 1: a target just below it is reached, one above it is not
    assert first(lay, 1.0 - 1e-9, 1.0, 5.0) == pytest.approx(1 - math.sqrt(1e-9), rel=1e-7)
    assert first(lay, 1.0 + 1e-9, 1.0, 5.0) == roots.NONE


def test_a_flat_sum_of_large_cancelling_modes_is_searched_cheaply():
    # two unit sinusoids that cancel to 1e-20 over the window (a wave that has not arrived):
    # a bound on f'' alone (~1e6) would need intervals of 1e-13 to prove that 1e-12 is not
    # reached; the Taylor bounds see the cancellation
    w = 1e3
    lay = _lay((0.0, 0.0, 0.0), ((w, 1.0, 0.0), (w, -1.0, 1e-20)))
    poly, freq, ca, sb, n = lay
    d = np.empty(roots.MAX_ORDER + 1)
    tol = roots.TOL * roots.scale(poly, freq, ca, sb, n, 1e-12, 1 / w)
    tau, evals = roots.crossing_after(poly, freq, ca, sb, _amp(lay), n, 1e-12, 1.0, 0.0, 1.0,
                                      1 / w, 0.0, tol, d)
    assert tau == roots.NONE and evals < 2000


def test_a_small_fast_ripple_on_a_slow_approach_does_not_set_the_scan_length():
    # a line closing a unit gap over 1 s, with a ripple of 1e-6 at 1e6 rad/s: scanning at the
    # ripple's period would take ~1e6 intervals
    lay = _lay((-1.0, 1.0, 0.0), ((1e6, 1e-6, 0.0),))
    poly, freq, ca, sb, n = lay
    d = np.empty(roots.MAX_ORDER + 1)
    tol = roots.TOL * roots.scale(poly, freq, ca, sb, n, 0.0, 1e-6)
    tau, evals = roots.crossing_after(poly, freq, ca, sb, _amp(lay), n, 0.0, 1.0, 0.0, 2.0,
                                      1e-6, 0.0, tol, d)
    assert abs(tau - 1.0) < 2e-6 and evals < 500
    assert roots.evaluate(poly, freq, ca, sb, n, tau)[0] >= 0


def test_a_short_graze_between_scan_points_is_found():
    # a slow wave of amplitude 1 whose peak exceeds the target by 1e-8 only for
    # 2 sqrt(2e-8)/w ~ 3e-4 / w: far shorter than the scanning chunk 0.25 / w
    w = 3.0
    lay = _lay(terms=((w, 1.0, 0.0),))
    target = 1.0 - 1e-8  # cos(w tau) peaks at 1 at tau = 2 pi / w
    tau = first(lay, target, 1.0, 10.0)
    assert tau == pytest.approx(2 * math.pi / w - math.sqrt(2e-8) / w, rel=1e-6)


def test_a_double_root_within_round_off_is_not_an_event():
    # cos(tau) touches its maximum 1 at 2 pi: a target of exactly 1 is a double root
    lay = _lay(terms=((1.0, 1.0, 0.0),))
    assert first(lay, 1.0 + 1e-15, 1.0, 10.0) == roots.NONE
    assert first(lay, 1.0, -1.0, 10.0) < 0  # starts at it, never clearly below and back


def test_no_root_anywhere_is_proved_without_scanning():
    lay = _lay((0.2, 0.0, 0.0), ((5e4, 0.05, 0.05),))
    # bounded by 0.2 + 0.0708: never reaches 0.3, over any window
    assert first(lay, 0.3, 1.0, 1e3) == roots.NONE
    assert first(lay, 0.1, -1.0, 1e3) == roots.NONE
    poly, freq, ca, sb, n = lay
    assert roots.out_of_range(poly, freq, ca, sb, n, 0.3, 1.0, 1e-15, 1e3)


def test_roots_close_to_the_ends():
    # a line crossing 1e-12 after the start, and 1e-12 before the end
    lay = _lay((-1e-12, 1.0, 0.0))
    assert first(lay, 0.0, 1.0, 1.0) == pytest.approx(1e-12, rel=1e-3)
    lay = _lay((-(1.0 - 1e-12), 1.0, 0.0))
    assert first(lay, 0.0, 1.0, 1.0) == pytest.approx(1.0 - 1e-12, abs=1e-15)
    lay = _lay((-(1.0 + 1e-9), 1.0, 0.0))
    assert first(lay, 0.0, 1.0, 1.0) == roots.NONE  # just beyond the window


def test_a_function_starting_at_its_target_counts_only_after_leaving_it():
    # sin(tau): starts at 0 moving up; the next upward crossing of 0 is at 2 pi
    lay = _lay(terms=((1.0, 0.0, 1.0),))
    assert first(lay, 0.0, 1.0, 10.0) == pytest.approx(2 * math.pi, rel=1e-14)
    assert first(lay, 0.0, -1.0, 10.0) == pytest.approx(math.pi, rel=1e-14)
    # ... and one that starts at its target and stays there has none
    assert first(_lay((0.5, 0.0, 0.0)), 0.5, 1.0, 10.0) == roots.NONE


def test_the_absolute_time_sets_the_resolution():
    lay = _lay((-1.0, 1.0, 0.0))
    tau = first(lay, 0.0, 1.0, 2.0, t0=1e6)
    assert abs(tau - 1.0) < 1e-9 and tau >= 1.0


@pytest.mark.parametrize("seed", range(40))
def test_against_a_plain_scan(seed):
    # random sums of 1-6 sinusoids plus a quadratic; the reference scans 2e5 points (its own
    # resolution bounds the comparison).  Crossings shallower than the scan can see are
    # excluded by requiring the reference's crossing to be clear.
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 7))
    freq = rng.uniform(0.5, 30.0, n)
    ca, sb = rng.normal(size=n) / np.arange(1, n + 1), rng.normal(size=n) / np.arange(1, n + 1)
    poly = (rng.normal(), rng.normal() * 0.2, rng.normal() * 0.02)
    lay = _lay(poly, list(zip(freq, ca, sb)))
    tau_max = 8.0
    grid = np.linspace(0.0, tau_max, 200_001)
    vals = poly[0] + poly[1] * grid + poly[2] * grid**2 + (
        ca * np.cos(np.outer(grid, freq)) + sb * np.sin(np.outer(grid, freq))).sum(axis=1)
    for target in np.quantile(vals, [0.1, 0.5, 0.9]):
        for s in (1.0, -1.0):
            h = s * (vals - target)
            got = first(lay, target, s, tau_max)
            ups = np.nonzero((h[:-1] < 0) & (h[1:] >= 0))[0]
            if h[0] >= 0:  # starts past the target: only crossings after a clear dip count
                dips = np.nonzero(h < -1e-9)[0]
                ups = ups[ups >= dips[0]] if dips.size else ups[:0]
            if ups.size == 0:
                assert got == roots.NONE or h.max() > -1e-6, (got, target, s)
                continue
            ref = grid[ups[0] + 1]
            assert got <= ref + 1e-9, (got, ref)
            assert got >= grid[ups[0]] - 1e-3 or h[: ups[0]].max() > -1e-6, (got, ref)
            assert s * (f(lay, got) - target) >= 0


def test_a_search_gives_up_with_stalled_rather_than_running_forever():
    # MAX_EVALS is compiled in; the scan's budget argument is the same contract: a function
    # touching its target at every peak (double roots, not events) over 16000 periods costs more
    # than a budget of 100, and the scan says so
    lay = _lay((0.0, 0.0, 0.0), ((1.0, 1.0, 0.0),))
    poly, freq, ca, sb, n = lay
    d = np.empty(roots.MAX_ORDER + 1)
    amp = _amp(lay)
    tau, evals = roots._scan(poly, freq, ca, sb, amp, n, 1.0, 1.0, 0.0, 1e5, 1.0, 0.0, 1e-13, 100,
                             d)
    assert tau == roots.STALLED and evals > 100
    tau, evals = roots.crossing_after(poly, freq, ca, sb, amp, n, 1.0, 1.0, 0.0, 1e5, 1.0, 0.0,
                                      1e-13, d)
    assert tau == roots.NONE
