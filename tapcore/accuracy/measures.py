"""The report's error measures: a run against a reference, both with ``t``/``ybar`` recorded."""

from __future__ import annotations

import math

import numpy as np

from ..params import ColumnParams

#: The predictability horizon is the first time the error reaches ``HORIZON_D d``.
HORIZON_D = 0.1


def first_tap_error(run, ref, p: ColumnParams) -> float:
    """``max |ybar - ybar_ref|/d`` over the first tap, at the run's own samples."""
    m = run.t <= p.T
    return float(np.max(np.abs(run.ybar[m] - np.interp(run.t[m], ref.t, ref.ybar))) / p.d)


def pulse_error(run, ref, p: ColumnParams) -> float:
    """``max |ybar - ybar_ref|/d`` over the first pulse (the launch), at the run's samples."""
    m = run.t <= p.pulse_duration
    return float(np.max(np.abs(run.ybar[m] - np.interp(run.t[m], ref.t, ref.ybar))) / p.d)


def interpolation_error(ref, p: ColumnParams) -> float:
    """Estimated error of interpolating ``ref`` linearly: a quarter of the error made when every
    other sample is dropped (linear interpolation is second order in the spacing)."""
    m = ref.t <= p.T
    t, y = ref.t[m], ref.ybar[m]
    mid = np.interp(t[1:-1:2], t[::2], y[::2])
    return float(np.max(np.abs(mid - y[1:-1:2])) / 4 / p.d)


def tap_error(run, ref, p: ColumnParams) -> float:
    """``|ybar - ybar_ref|/d`` at the last tap sample (after ``k`` taps)."""
    return float(abs(run.tap_samples["ybar"][-1] - ref.tap_samples["ybar"][-1]) / p.d)


def divergence_time(run, ref, p: ColumnParams, level: float = HORIZON_D) -> float:
    """First time ``|ybar - ybar_ref|`` reaches ``level d`` (inf if never)."""
    err = np.abs(run.ybar - np.interp(run.t, ref.t, ref.ybar)) / p.d
    hit = np.nonzero(err >= level)[0]
    return float(run.t[hit[0]]) if hit.size else math.inf


def wasserstein(a, b) -> float:
    """Earth mover's distance between two 1-D samples (the orbit diagram's histograms)."""
    a, b = np.sort(np.asarray(a)), np.sort(np.asarray(b))
    grid = np.sort(np.concatenate([a, b]))
    ca = np.searchsorted(a, grid[:-1], side="right") / a.size
    cb = np.searchsorted(b, grid[:-1], side="right") / b.size
    return float(np.sum(np.abs(ca - cb) * np.diff(grid)))


def growth_rate(t, err) -> float | None:
    """Rate of ``log err`` per second between 1e-6 d and 1e-2 d (the exp(lambda t) law)."""
    m = (err > 1e-6) & (err < 1e-2)
    if m.sum() < 10 or np.ptp(t[m]) <= 0:
        return None
    return float(np.polyfit(t[m], np.log(err[m]), 1)[0])
