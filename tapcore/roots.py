"""First roots of a quadratic plus sinusoids: the event finder of the exact integrators.

Between events the exact integrators' quantities (an overlap, its rate, a stuck ball's free
acceleration) are closed forms in the time ``tau`` since the piece began, all of one layout::

    f(tau) = poly[0] + poly[1] tau + poly[2] tau^2
             + sum_{k < n} ca[k] cos(freq[k] tau) + sb[k] sin(freq[k] tau)

``derivative`` gives the layout of ``f'``, so one finder serves every event: ``first_crossing``
returns the first ``tau`` in ``(0, tau_max]`` at which ``s (f(tau) - target)`` crosses from below
zero to zero or above, ``s = +1`` for an upward crossing and ``-1`` for a downward one.

It never skips a crossing deeper than its tolerance.  The bound ``M`` on ``|f''|`` over the whole
piece (``2 |poly[2]| + sum freq^2 hypot(ca, sb)``) proves an interval free of crossings when
``max(h(a), h(b)) + M L^2/8`` stays below the tolerance (a parabola of curvature ``M`` through
the ends is the highest the function can reach), and proves it monotone when
``h'(a) - M L > 0``; intervals are halved until one of the two holds.  A crossing found in a
monotone interval is refined by safeguarded Newton to round-off in the time.

The tolerance is ``TOL`` times the magnitude of the function's terms (``scale``): a graze that
reaches less than that past the target (a double root, or a touch within round-off) is not a
crossing.  A function that starts at the target or past it (the event that began the piece, or
its mirror) counts only after it has been clearly on the near side: the finder first looks for
the first point at ``2 TOL scale`` on the near side (itself a crossing, found the same way),
then for the crossing after it.

Bounds on the work, so that a search always ends:

- the window is scanned in chunks of ``ts`` (the caller's, a quarter period of the fastest
  term), at most ``ceil(tau_max/ts)`` of them; a chunk is split at most ``MAX_DEPTH`` times
  deep and never below ``1e-15 (t0 + tau_max)``;
- the Newton refinement takes at most 200 iterations (it needs ~60 bisections at worst);
- a search that evaluates the function more than ``MAX_EVALS`` times returns ``STALLED`` and the
  caller raises ``SimulationError`` (it has not happened in any test or benchmark).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Relative tolerance of an event function (times ``scale``).
TOL = 1e-13

#: Deepest subdivision of one chunk.
MAX_DEPTH = 78

#: Function evaluations allowed in one search.
MAX_EVALS = 5_000_000

#: ``first_crossing`` results besides a time: no crossing, or the search gave up.
NONE = -1.0
STALLED = -2.0

__all__ = ["MAX_DEPTH", "MAX_EVALS", "NONE", "STALLED", "TOL", "bound2", "derivative",
           "evaluate", "first_crossing", "out_of_range", "refine", "scale"]


@njit(cache=True, nogil=True)
def evaluate(poly, freq, ca, sb, n, tau):
    """``(f(tau), f'(tau))``."""
    f = poly[0] + tau * (poly[1] + poly[2] * tau)
    fd = poly[1] + 2.0 * poly[2] * tau
    for k in range(n):
        w = freq[k]
        c = math.cos(w * tau)
        s = math.sin(w * tau)
        f += ca[k] * c + sb[k] * s
        fd += w * (sb[k] * c - ca[k] * s)
    return f, fd


@njit(cache=True, nogil=True)
def derivative(poly, freq, ca, sb, n, dpoly, dca, dsb):
    """Write the layout of ``f'`` into ``dpoly``, ``dca``, ``dsb`` (same ``freq``)."""
    dpoly[0] = poly[1]
    dpoly[1] = 2.0 * poly[2]
    dpoly[2] = 0.0
    for k in range(n):
        a, b = ca[k], sb[k]
        dca[k] = freq[k] * b
        dsb[k] = -freq[k] * a


@njit(cache=True, nogil=True)
def bound2(poly, freq, ca, sb, n):
    """A bound on ``|f''|`` over all ``tau``."""
    M = 2.0 * abs(poly[2])
    for k in range(n):
        M += freq[k] * freq[k] * math.hypot(ca[k], sb[k])
    return M


@njit(cache=True, nogil=True)
def scale(poly, freq, ca, sb, n, target, ts):
    """Magnitude of the function's terms over a chunk ``ts``, for its round-off tolerance."""
    S = abs(target) + abs(poly[0]) + abs(poly[1]) * ts + abs(poly[2]) * ts * ts
    for k in range(n):
        S += math.hypot(ca[k], sb[k])
    return S


@njit(cache=True, nogil=True)
def _poly_range(poly, tau_max):
    """Least and greatest value of the quadratic part on ``[0, tau_max]``."""
    c0, c1, c2 = poly[0], poly[1], poly[2]
    e = c0 + tau_max * (c1 + c2 * tau_max)
    lo, hi = min(c0, e), max(c0, e)
    if c2 != 0.0:
        tv = -c1 / (2.0 * c2)
        if 0.0 < tv < tau_max:
            v = c0 + tv * (c1 + c2 * tv)
            lo, hi = min(lo, v), max(hi, v)
    return lo, hi


@njit(cache=True, nogil=True)
def out_of_range(poly, freq, ca, sb, n, target, s, tol, tau_max):
    """Whether ``s (f - target)`` provably stays below ``tol`` on ``[0, tau_max]``: the
    quadratic's range widened by the sinusoids' amplitudes never reaches the target.  This
    spares scanning a long window for an event that cannot happen (an overlap oscillating below
    its ``a_max``)."""
    half = 0.0
    for k in range(n):
        half += math.hypot(ca[k], sb[k])
    lo, hi = _poly_range(poly, tau_max)
    if s > 0.0:
        return hi + half - target < -tol
    return target - (lo - half) < -tol


@njit(cache=True, nogil=True)
def refine(poly, freq, ca, sb, n, target, s, a, b, t0):
    """Root of ``s (f - target)`` in ``[a, b]`` where it rises monotonically from < 0 to >= 0;
    returns a point just past it (``s (f - target) >= 0``).  ``t0 + tau`` is the absolute time,
    whose spacing sets the resolution."""
    tol = 4e-16 * (t0 + b) + 1e-300
    for _ in range(200):
        if b - a <= tol:
            break
        ha, da = evaluate(poly, freq, ca, sb, n, a)
        ha -= target
        m = 0.5 * (a + b)
        if da * s > 0.0:
            nt = a - ha / da
            if a < nt < b:
                m = nt
        hm = evaluate(poly, freq, ca, sb, n, m)[0] - target
        if s * hm >= 0.0:
            b = m
        else:
            a = m if m > a else 0.5 * (a + b)
    return b


@njit(cache=True, nogil=True)
def _scan(poly, freq, ca, sb, n, target, s, start, tau_max, ts, t0, M, tol, budget):
    """The first crossing after ``start`` (where ``s (f - target) < 0``); returns
    ``(tau or NONE or STALLED, evaluations used)``."""
    min_w = 1e-15 * (t0 + tau_max) + 1e-300
    stack_a = np.empty(MAX_DEPTH + 2)
    stack_b = np.empty(MAX_DEPTH + 2)
    evals = 0
    lo = start
    while lo < tau_max:
        hi = min(tau_max, lo + ts)
        depth = 1
        stack_a[0], stack_b[0] = lo, hi
        while depth > 0:
            if evals > budget:
                return STALLED, evals
            depth -= 1
            a, b = stack_a[depth], stack_b[depth]
            ha, da = evaluate(poly, freq, ca, sb, n, a)
            hb = evaluate(poly, freq, ca, sb, n, b)[0]
            evals += 2
            ha, da, hb = s * (ha - target), s * da, s * (hb - target)
            L = b - a
            if hb >= 0.0 and da - M * L > 0.0:
                return refine(poly, freq, ca, sb, n, target, s, a, b, t0), evals
            # no crossing deeper than tol: a graze within round-off is not an event (and
            # bounding it away would split a double root down to min_w)
            if hb < 0.0 and max(ha, hb) + 0.125 * M * L * L < tol:
                continue
            if L <= min_w or depth >= MAX_DEPTH:
                if hb >= 0.0:
                    return b, evals
                continue
            m = 0.5 * (a + b)
            stack_a[depth], stack_b[depth] = m, b
            stack_a[depth + 1], stack_b[depth + 1] = a, m
            depth += 2
        lo = hi
    return NONE, evals


@njit(cache=True, nogil=True)
def _search(poly, freq, ca, sb, n, target, s, start, tau_max, ts, t0, M, tol, budget):
    if out_of_range(poly, freq, ca, sb, n, target, s, tol, tau_max):
        return NONE, 0
    return _scan(poly, freq, ca, sb, n, target, s, start, tau_max, ts, t0, M, tol, budget)


@njit(cache=True, nogil=True)
def first_crossing(poly, freq, ca, sb, n, target, s, tau_max, ts, t0):
    """First ``tau`` in ``(0, tau_max]`` where ``s (f(tau) - target)`` crosses from < 0 to
    >= 0; ``NONE`` if there is none, ``STALLED`` if the search gave up (see the module
    docstring).  ``ts`` is the scanning chunk (a quarter period of the fastest term, or the
    whole window if there is none); ``t0`` the absolute time of ``tau = 0``."""
    M = bound2(poly, freq, ca, sb, n)
    tol = TOL * scale(poly, freq, ca, sb, n, target, ts)
    h0 = s * (evaluate(poly, freq, ca, sb, n, 0.0)[0] - target)
    start = 0.0
    used = 0
    if h0 >= -tol:
        # at or past the target: first find where it is clearly on the near side (2 tol)
        near = target - 2.0 * s * tol
        start, used = _search(poly, freq, ca, sb, n, near, -s, 0.0, tau_max, ts, t0, M, tol,
                              MAX_EVALS)
        if start < 0.0:
            return start
    tau, _ = _search(poly, freq, ca, sb, n, target, s, start, tau_max, ts, t0, M, tol,
                     MAX_EVALS - used)
    return tau
