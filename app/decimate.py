"""Send what a plot can show: lines decimated to the plot's pixels (no Panel, no Bokeh).

A recorded run holds 400 samples per tap for every sphere; a plot ~1000 px wide shows ten taps in
about 100 px per tap.  ``decimate`` keeps, per pixel column, each line's minimum and maximum in
the order they occur (so every column's vertical extent is drawn exactly), then drops the points
that every line passes within ``tolerance_px`` of (a joint Douglas-Peucker pass in pixel units):
at rest, or along a smooth flight, a few points draw what the 400 samples draw.  Lines that share
one time column stay on one time column.  The record itself is kept whole (the CSV, a zoom).
"""

from __future__ import annotations

import numba as nb
import numpy as np

#: Where the pixel width is not known yet: a plot on a 1400 px wide screen is about this wide.
DEFAULT_WIDTH_PX = 1000
#: A dropped point lies at most this far (in pixels, vertically) from the drawn line.
TOLERANCE_PX = 0.5


@nb.njit(cache=True, nogil=True)
def _minmax(t, ys, t0, dt_px):  # pragma: no cover - numba
    """Per pixel column: the indices of each line's min and max, ordered, merged over lines."""
    n, m = ys.shape
    keep = np.zeros(n, np.bool_)
    keep[0] = keep[n - 1] = True
    start = 0
    while start < n:
        col = np.floor((t[start] - t0) / dt_px)
        stop = start + 1
        while stop < n and np.floor((t[stop] - t0) / dt_px) == col:
            stop += 1
        for j in range(m):
            lo = hi = start
            for i in range(start + 1, stop):
                if ys[i, j] < ys[lo, j]:
                    lo = i
                if ys[i, j] > ys[hi, j]:
                    hi = i
            keep[lo] = keep[hi] = True
        start = stop
    return np.nonzero(keep)[0]


@nb.njit(cache=True, nogil=True)
def _simplify(x, ys, tol):  # pragma: no cover - numba
    """Joint Douglas-Peucker: a point stays if any line is farther than ``tol`` (per line, in
    that line's own units) from the chord between the points kept around it."""
    n, m = ys.shape
    keep = np.zeros(n, np.bool_)
    keep[0] = keep[n - 1] = True
    stack = [(0, n - 1)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        worst, at = 0.0, -1
        for i in range(a + 1, b):
            w = (x[i] - x[a]) / (x[b] - x[a]) if x[b] > x[a] else 0.0
            for j in range(m):
                err = abs(ys[i, j] - (ys[a, j] + w * (ys[b, j] - ys[a, j]))) / tol[j]
                if err > worst:
                    worst, at = err, i
        if worst > 1.0:
            keep[at] = True
            stack.append((a, at))
            stack.append((at, b))
    return np.nonzero(keep)[0]


def decimate(t, ys, x_range, width_px=DEFAULT_WIDTH_PX, height_px=300, y_span=None,
             tolerance_px=TOLERANCE_PX):
    """The indices of the samples of lines ``ys`` (``(n, m)``, over times ``t``) to draw on a
    plot ``width_px`` wide showing ``x_range`` and ``height_px`` high showing ``y_span`` (per
    line or one for all; default: each line's own span, the finest a line may need)."""
    t = np.ascontiguousarray(t, float)
    ys = np.ascontiguousarray(np.asarray(ys, float).reshape(len(t), -1))
    if len(t) < 3:
        return np.arange(len(t))
    x0, x1 = x_range
    dt_px = max((x1 - x0) / max(width_px, 1), 1e-300)
    idx = _minmax(t, ys, float(x0), dt_px)
    span = np.ptp(ys, axis=0) if y_span is None else np.broadcast_to(y_span, ys.shape[1])
    tol = np.maximum(np.asarray(span, float), 1e-300) * tolerance_px / max(height_px, 1)
    sub = _simplify((t[idx] - x0) / dt_px, ys[idx], np.ascontiguousarray(tol, float))
    return idx[sub]


def column_error_px(t, ys, kept, x0, dt_px, dy_px) -> float:
    """How far, in pixels, the line drawn through ``kept`` misses the vertical extent of the
    samples in any pixel column (what a plot of every sample would light there)."""
    ys = np.asarray(ys, float).reshape(len(t), -1)
    col = np.floor((np.asarray(t) - x0) / dt_px)
    starts = np.r_[0, np.nonzero(np.diff(col))[0] + 1]
    worst = 0.0
    for j in range(ys.shape[1]):
        drawn = np.interp(t, t[kept], ys[kept, j])
        top = np.maximum.reduceat(ys[:, j], starts) - np.maximum.reduceat(drawn, starts)
        bottom = np.minimum.reduceat(drawn, starts) - np.minimum.reduceat(ys[:, j], starts)
        worst = max(worst, float(np.max(np.maximum(top, bottom))) / dy_px)
    return worst


def decimated_line(t, y, x_range, width_px=DEFAULT_WIDTH_PX, height_px=300) -> dict:
    """One line ``y(t)`` as ``{"t", "y"}`` decimated to a plot showing ``x_range`` (its
    tolerance from the line's own span: the finest it may be shown at)."""
    keep = decimate(t, y, x_range, width_px, height_px)
    return {"t": np.asarray(t)[keep], "y": np.asarray(y)[keep]}
