"""Decimation to the plot's pixels: what is drawn lights the pixels every sample would light
(within half a pixel), with at most two points per pixel column and line, and fewer at rest."""

from __future__ import annotations

import numpy as np
import pytest

from app.decimate import _minmax, column_error_px, decimate, decimated_line
from tapcore import ColumnParams
from tapcore.models import model


def naive_minmax(t, ys, t0, dt_px):
    """Per pixel column, each line's first minimum and first maximum (plain Python)."""
    keep = {0, len(t) - 1}
    cols = {}
    for i, ti in enumerate(t):
        cols.setdefault(int(np.floor((ti - t0) / dt_px)), []).append(i)
    for idx in cols.values():
        for j in range(ys.shape[1]):
            col = [ys[i, j] for i in idx]
            keep |= {idx[int(np.argmin(col))], idx[int(np.argmax(col))]}
    return np.array(sorted(keep))


@pytest.fixture(scope="module")
def dem_run():
    p = ColumnParams(N=8)
    r = model("dem", p).simulate(3, record=("ybar", "positions"), record_dt=p.T / 400)
    return r.t, r.positions / p.d, p


def test_minmax_kernel_matches_a_plain_reference():
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0, 1, 500))
    ys = rng.normal(size=(500, 3)).cumsum(axis=0)
    np.testing.assert_array_equal(_minmax(t, ys, 0.0, 0.013), naive_minmax(t, ys, 0.0, 0.013))


@pytest.mark.parametrize("width", [300, 1000])
def test_the_drawing_lights_what_every_sample_lights(dem_run, width):
    t, y, p = dem_run
    x_range, height = (0.0, 10 * p.T), 300
    span = y.max() - y.min()
    keep = decimate(t, y, x_range, width, height, y_span=span)
    dt_px = (x_range[1] - x_range[0]) / width
    assert column_error_px(t, y, keep, 0.0, dt_px, span / height) <= 0.5 + 1e-9
    columns = len(np.unique(np.floor(t / dt_px)))
    assert len(keep) <= 2 * y.shape[1] * columns  # a minimum and a maximum per line and column
    assert len(keep) < len(t) / 2  # a column at rest needs few points
    assert keep[0] == 0 and keep[-1] == len(t) - 1


def test_noise_keeps_its_extremes_and_a_flat_line_two_points():
    rng = np.random.default_rng(2)
    t = np.linspace(0, 1, 4000)
    y = rng.normal(size=4000)
    keep = decimate(t, y, (0, 1), 100, 100)
    assert len(keep) <= 2 * 100 + 2
    assert column_error_px(t, y, keep, 0.0, 0.01, np.ptp(y) / 100) <= 0.5 + 1e-9
    flat = decimated_line(t, np.full(4000, 3.0), (0, 1), 100, 100)
    assert list(flat["t"]) == [0.0, 1.0] and list(flat["y"]) == [3.0, 3.0]


def test_the_check_sees_a_dropped_peak():
    t = np.linspace(0, 1, 1001)
    y = np.zeros(1001)
    y[500] = 10.0
    keep = np.array([0, 1000])  # the peak dropped
    assert column_error_px(t, y, keep, 0.0, 0.01, 10.0 / 100) == pytest.approx(100.0)
