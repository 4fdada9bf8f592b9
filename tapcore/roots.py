"""First roots of a quadratic plus sinusoids: the event finder of the exact integrators.

Between events the exact integrators' quantities (an overlap, its rate, a stuck ball's free
acceleration) are closed forms in the time ``tau`` since the piece began, all of one layout::

    f(tau) = poly[0] + poly[1] tau + poly[2] tau^2
             + sum_{k < n} ca[k] cos(freq[k] tau) + sb[k] sin(freq[k] tau)

``derivative`` gives the layout of ``f'``, so one finder serves every event: ``first_crossing``
returns the first ``tau`` in ``(0, tau_max]`` at which ``s (f(tau) - target)`` crosses from below
zero to zero or above, ``s = +1`` for an upward crossing and ``-1`` for a downward one.

It never skips a crossing deeper than its tolerance.  An interval ``[a, a + L]`` is tested on the
quadratic's exact range on it, the Taylor expansion at ``a`` of the sinusoids slow on it
(``freq L <= FAST_PHASE``) to the order ``p`` whose remainder, at most
``rtot (wmax L)^(p+1)/(p+1)!`` (``rtot`` their total amplitude, ``wmax`` the fastest of them), is
below the tolerance, and the fast sinusoids' amplitudes (the better of this bound and one
expansion of the whole sum is kept).  It is free of crossings when the upper bound (the value,
the linear term with its sign, ``|coefficients|`` times powers of ``L`` above it, the remainder and
the fast amplitudes) stays below the tolerance, and monotone when the lower bound of the
derivative is positive; otherwise it is halved.  Local bounds matter: a quiet contact in a long
chain is a sum of large modes that cancel (a wave that has not arrived yet), flat although a
global bound on ``f''`` is huge; a small fast ripple on a slow approach does not force intervals
of the ripple's period; and a function leaving its target fast is not split near its start.  A
crossing found in a monotone interval is refined by safeguarded Newton to round-off in the time.

The tolerance is ``TOL`` times the magnitude of the function's terms (``scale``): a graze that
reaches less than that past the target (a double root, or a touch within round-off) is not a
crossing.  A function that starts at the target or past it (the event that began the piece, or
its mirror) counts only after it has been clearly on the near side: the finder first looks for
the first point at ``2 TOL scale`` on the near side (itself a crossing, found the same way),
then for the crossing after it.

Bounds on the work, so that a search always ends:

- the window is scanned in chunks that start at ``ts`` (the caller's, about a period of the
  fastest term) and double while they pass whole; a chunk is split at most ``MAX_DEPTH`` times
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

#: Highest order of the Taylor bounds.
MAX_ORDER = 40

#: ``1/j!`` for the remainders.
_INV_FACT = np.array([1.0 / math.factorial(j) for j in range(MAX_ORDER + 2)])

#: A term is expanded on an interval of length ``L`` if ``freq L <= FAST_PHASE``, else bounded by
#: its amplitude (a fast ripple on a slow trend does not force intervals of its own period).
FAST_PHASE = 2.0

#: Function evaluations allowed in one search.
MAX_EVALS = 5_000_000

#: ``first_crossing`` results besides a time: no crossing, or the search gave up.
NONE = -1.0
STALLED = -2.0

__all__ = ["FAST_PHASE", "MAX_DEPTH", "MAX_EVALS", "MAX_ORDER", "NONE", "STALLED", "TOL",
           "amplitudes", "bound2", "crossing_after", "derivative", "evaluate", "first_crossing",
           "out_of_range", "refine", "scale"]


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
def amplitudes(ca, sb, n, amp):
    """``amp[k] = hypot(ca[k], sb[k])``: each sinusoid's amplitude (precomputed once for a
    layout searched many times)."""
    for k in range(n):
        amp[k] = math.hypot(ca[k], sb[k])


@njit(cache=True, nogil=True)
def bound2(poly, freq, ca, sb, n):
    """A bound on ``|f''|`` over all ``tau`` (the Taylor tests' order-2 case)."""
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
    return _out_of_range(poly, half, target, s, tol, tau_max)


@njit(cache=True, nogil=True)
def _out_of_range(poly, half, target, s, tol, tau_max):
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
def _order(rtot, wmax, L, tol):
    """Smallest Taylor order whose remainder on an interval of length ``L`` is below
    ``tol/100`` for terms of total amplitude ``rtot`` up to frequency ``wmax`` (``MAX_ORDER`` at
    most, which suffices for ``wmax L <= FAST_PHASE``)."""
    if rtot == 0.0 or wmax == 0.0:
        return 2
    x = wmax * L
    term = rtot * x * x * x / 6.0  # remainder of order 2: rtot x^3 / 3!
    for p in range(2, MAX_ORDER):
        if term <= 0.01 * tol:
            return p
        term *= x / (p + 2)
    return MAX_ORDER


@njit(cache=True, nogil=True)
def _taylor(freq, ca, sb, amp, n, a, p, d, wcut):
    """Scaled Taylor coefficients ``d[j] = g^(j)(a)/j!`` (``j <= p``) of ``g``, the sinusoids
    with ``freq <= wcut``; returns ``(rtot, wmax, rfast, dfast)``: their total amplitude and
    fastest frequency, and the other (fast) terms' total amplitude and rate amplitude (bounded,
    not expanded)."""
    for j in range(p + 1):
        d[j] = 0.0
    rtot = 0.0
    wmax = 0.0
    rfast = 0.0
    dfast = 0.0
    for k in range(n):
        w = freq[k]
        R = amp[k]
        if w > wcut:
            rfast += R
            dfast += w * R
            continue
        rtot += R
        wmax = max(wmax, w)
        c = math.cos(w * a)
        s = math.sin(w * a)
        t0 = ca[k] * c + sb[k] * s
        t1 = w * (sb[k] * c - ca[k] * s)
        d[0] += t0
        d[1] += t1
        w2 = w * w
        for j in range(2, p + 1, 2):
            t0 *= -w2 / ((j - 1) * j)
            d[j] += t0
            if j + 1 <= p:
                t1 *= -w2 / (j * (j + 1))
                d[j + 1] += t1
    return rtot, wmax, rfast, dfast


@njit(cache=True, nogil=True)
def _quad_bounds(poly, target, s, a, b):
    """Greatest ``s (q - target)`` and least ``s q'`` on ``[a, b]`` for the quadratic ``q``."""
    c0, c1, c2 = poly[0], poly[1], poly[2]
    qa = c0 + a * (c1 + c2 * a)
    qb = c0 + b * (c1 + c2 * b)
    hi = max(s * (qa - target), s * (qb - target))
    if c2 != 0.0:
        tv = -c1 / (2.0 * c2)
        if a < tv < b:
            hi = max(hi, s * (c0 + tv * (c1 + c2 * tv) - target))
    slope = min(s * (c1 + 2.0 * c2 * a), s * (c1 + 2.0 * c2 * b))
    return hi, slope


@njit(cache=True, nogil=True)
def _scan(poly, freq, ca, sb, amp, n, target, s, start, tau_max, ts, t0, tol, budget, d):
    """The first crossing after ``start`` (where ``s (f - target) < 0``); returns
    ``(tau or NONE or STALLED, evaluations used)``.

    Each interval of length ``L`` is tested on the quadratic's exact range, the Taylor expansion
    at its start of the sinusoids slow on it (``freq L <= FAST_PHASE``), whose remainder is
    bounded by ``rtot (wmax L)^(p+1)/(p+1)!``, and the fast ones' amplitudes.  It is free
    of crossings when the upper bound stays below ``tol``, monotone when the derivative's lower
    bound is positive; otherwise it is halved.  Chunks grow while they pass whole and shrink
    when they split.
    """
    rall = 0.0
    for k in range(n):
        rall += amp[k]
    min_w = 1e-15 * (t0 + tau_max) + 1e-300
    stack_a = np.empty(MAX_DEPTH + 2)
    stack_b = np.empty(MAX_DEPTH + 2)
    evals = 0
    lo = start
    L = ts
    while lo < tau_max:
        hi = min(tau_max, lo + L)
        depth = 1
        stack_a[0], stack_b[0] = lo, hi
        whole = True
        while depth > 0:
            if evals > budget:
                return STALLED, evals
            depth -= 1
            a, b = stack_a[depth], stack_b[depth]
            w = b - a
            wcut = FAST_PHASE / w
            p = _order(rall, wcut, w, tol)
            rtot, wmax, rfast, dfast = _taylor(freq, ca, sb, amp, n, a, p, d, wcut)
            evals += 1
            x = wmax * w
            xp = x ** p
            eps = rtot * xp * x * _INV_FACT[p + 1]
            eps1 = rtot * wmax * xp * _INV_FACT[p]
            # two bounds, the better one kept: the quadratic's exact range plus the sinusoids'
            # expansion, or one expansion of their sum (whose slopes may cancel).  An
            # expansion's variation s d1 tau + sum |d_j| tau^j is convex on [0, L], so its
            # greatest value is at an end: a function moving away is not split needlessly.
            qhi, qslope = _quad_bounds(poly, target, s, a, b)
            q0 = poly[0] + a * (poly[1] + poly[2] * a)
            q1 = poly[1] + 2.0 * poly[2] * a
            var = s * d[1] * w
            var_all = s * (d[1] + q1) * w + abs(d[2] + poly[2]) * w * w
            curv = 0.0
            pw = w
            for j in range(2, p + 1):
                pw *= w
                var += abs(d[j]) * pw
                if j >= 3:
                    var_all += abs(d[j]) * pw
                curv += j * abs(d[j]) * pw / w
            curv_all = curv - 2.0 * (abs(d[2]) - abs(d[2] + poly[2])) * w
            upper = min(qhi + s * d[0] + max(0.0, var),
                        s * (q0 + d[0] - target) + max(0.0, var_all)) + eps + rfast
            slope = max(qslope + s * d[1] - curv, s * (q1 + d[1]) - curv_all) - eps1 - dfast
            # no crossing deeper than tol: a graze within round-off is not an event
            if upper < tol:
                continue
            if slope > 0.0:
                hb = s * (evaluate(poly, freq, ca, sb, n, b)[0] - target)
                evals += 1
                if hb >= 0.0:
                    return refine(poly, freq, ca, sb, n, target, s, a, b, t0), evals
                continue
            if w <= min_w or depth >= MAX_DEPTH:
                hb = s * (evaluate(poly, freq, ca, sb, n, b)[0] - target)
                evals += 1
                if hb >= 0.0:
                    return b, evals
                continue
            m = 0.5 * (a + b)
            stack_a[depth], stack_b[depth] = m, b
            stack_a[depth + 1], stack_b[depth + 1] = a, m
            depth += 2
            whole = False
        lo = hi
        L = 2.0 * L if whole else max(0.5 * L, min_w)
    return NONE, evals


@njit(cache=True, nogil=True)
def _search(poly, freq, ca, sb, amp, n, target, s, start, tau_max, ts, t0, tol, budget, d):
    half = 0.0
    for k in range(n):
        half += amp[k]
    if _out_of_range(poly, half, target, s, tol, tau_max):
        return NONE, 0
    return _scan(poly, freq, ca, sb, amp, n, target, s, start, tau_max, ts, t0, tol, budget, d)


@njit(cache=True, nogil=True)
def first_crossing(poly, freq, ca, sb, n, target, s, tau_max, ts, t0, extra, armed):
    """First ``tau`` in ``(0, tau_max]`` where ``s (f(tau) - target)`` crosses from < 0 to
    >= 0; ``NONE`` if there is none, ``STALLED`` if the search gave up (see the module
    docstring).  ``ts`` is the scanning chunk (a quarter period of the fastest term, or the
    whole window if there is none); ``t0`` the absolute time of ``tau = 0``; ``extra`` is added
    to the function's ``scale`` (the size of terms that cancelled in forming the layout, whose
    round-off the tolerance must cover).  ``armed`` skips the check for a start at or past the
    target (a search resumed where an earlier one, already armed, stopped)."""
    amp = np.empty(max(n, 1))
    amplitudes(ca, sb, n, amp)
    tol = TOL * (scale(poly, freq, ca, sb, n, target, ts) + extra)
    d = np.empty(MAX_ORDER + 1)
    start = 0.0
    used = np.int64(0)
    budget = np.int64(MAX_EVALS)  # an int64, not the literal: one compiled _search
    if not armed and s * (evaluate(poly, freq, ca, sb, n, 0.0)[0] - target) >= -tol:
        # at or past the target: first find where it is clearly on the near side (2 tol)
        near = target - 2.0 * s * tol
        start, used = _search(poly, freq, ca, sb, amp, n, near, -s, 0.0, tau_max, ts, t0, tol,
                              budget, d)
        if start < 0.0:
            return start
    tau, _ = _search(poly, freq, ca, sb, amp, n, target, s, start, tau_max, ts, t0, tol,
                     budget - used, d)
    return tau


@njit(cache=True, nogil=True)
def crossing_after(poly, freq, ca, sb, amp, n, target, s, tau_from, tau_max, ts, t0, tol, d):
    """``first_crossing`` on ``(tau_from, tau_max]`` for a search already armed at ``tau_from``
    (a window searched in pieces), with the amplitudes ``amp`` and the tolerance ``tol`` given;
    ``d`` is scratch of ``MAX_ORDER + 1``.  Returns ``(tau, evaluations)``."""
    return _search(poly, freq, ca, sb, amp, n, target, s, tau_from, tau_max, ts, t0, tol,
                   np.int64(MAX_EVALS), d)
