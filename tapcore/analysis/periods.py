"""Period detection for orbit samples: ``classify``.

A sequence is *periodic* with period ``p`` when ``|x[n + p] - x[n]| <= tol`` for every ``n`` of
the samples given, for the smallest such ``p <= max_period``.  The tolerance is relative to the
sample scale: ``tol = rtol * scale + atol``, where ``scale`` defaults to ``max |x|`` (the size of
the samples, not their spread, so that a period-1 sequence with noise is still period 1).

A sequence with no such period is told apart by the Gottwald-Melbourne 0-1 test for chaos
(Gottwald & Melbourne, SIAM J. Appl. Dyn. Syst. 8, 129 (2009)): its statistic ``K`` is near 0 for
regular (quasi-periodic, or periodic beyond ``max_period``) motion and near 1 for chaotic motion;
``K > k_chaos`` means chaotic.  The test needs samples: a motion with a second frequency whose
period is comparable to the window grows ``p_c`` steadily across it and reads as chaos (measured:
a period of 25-125 samples gives ``K = 0.8-0.9`` on 60 samples and ``K ~ 0`` on 300).

*At rest between taps* is a periodic orbit that passes through rest once per period; the caller
says which samples are at rest (``rest=``, a boolean per sample): for the impact map a relaunch from
rest at a tap start, for the simulated models a tap sample equal to the rest state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numba import njit

KINDS = ("rest", "periodic", "quasi-periodic", "chaotic")

#: Relative tolerance of ``classify`` (fraction of the sample scale).
RTOL = 1e-4

#: Fewest samples ``classify`` takes: the 0-1 test correlates ``D_c(n)`` over ``n <= max(n/10,
#: 2)`` lags and needs a displacement beyond the last lag; a period 1 is then seen twice.
MIN_SAMPLES = 3


@dataclass(frozen=True)
class Classification:
    """What ``classify`` found: ``kind`` in ``KINDS``, ``period`` (0 unless periodic or rest)."""

    kind: str
    period: int
    tol: float
    scale: float
    K: float = float("nan")  # 0-1 test statistic; NaN when the sequence was periodic

    @property
    def code(self) -> int:
        """Index of ``kind`` in ``KINDS`` (for regime-map grids)."""
        return KINDS.index(self.kind)


def classify(samples, *, rtol=RTOL, atol=0.0, scale=None, max_period=32, rest=None,
             k_chaos=0.5, seed=0, chaos_samples=None) -> Classification:
    """Classify orbit samples (1-D, or ``(n, k)`` with ``k`` components compared together).

    ``tol = rtol * scale + atol`` with ``scale = max |samples|`` by default.  ``rest`` is an
    optional boolean per sample (True = at rest); a periodic orbit with a rest sample in its
    period is ``"rest"``.  Non-periodic sequences are split by the 0-1 test (``K > k_chaos``
    means chaotic; ``seed`` fixes its random frequencies so the answer is reproducible) on
    ``chaos_samples`` (default: the first component of ``samples``).
    """
    x = _as_2d(samples)
    n = x.shape[0]
    if n < MIN_SAMPLES:
        raise ValueError(f"samples has {n} points; classify needs at least {MIN_SAMPLES}")
    if not np.all(np.isfinite(x)):
        raise ValueError("samples contain NaN or inf; classify needs finite samples")
    if not (rtol >= 0 and atol >= 0):
        raise ValueError(f"rtol = {rtol!r}, atol = {atol!r} must be >= 0")
    scale = float(np.max(np.abs(x))) if scale is None else float(scale)
    tol = rtol * scale + atol
    p = _smallest_period(x, tol, max_period)
    if p:
        at_rest = rest is not None and bool(np.any(np.asarray(rest, dtype=bool)[-p:]))
        return Classification("rest" if at_rest else "periodic", p, tol, scale)
    K = zero_one_test(x[:, 0] if chaos_samples is None else chaos_samples, seed=seed)
    return Classification("chaotic" if K > k_chaos else "quasi-periodic", 0, tol, scale, K)


def classify_taps(model, params, tap_samples, **kw) -> Classification:
    """``classify`` of a simulated model's tap samples (the map S of eq. 15).

    ``model`` is a name or a model value.  Periods are read on ``ybar/d`` with rest flags from
    ``common.rest_flags``; the 0-1 test runs on ``w/sqrt(g d)``, whose mean is ~0: on ``ybar/d``
    the mean (~N/2) dominates the test's ``D_c`` and a ball in long ballistic flights reads as
    regular (measured: hard ball and reduced model at N = 20, a/d = 0.5 and 1.5: K ~ -0.1 on
    ybar, 0.96-0.99 on w, Benettin > 0).
    """
    from ..models import as_model
    from . import common

    m = as_model(model, params)
    return classify(tap_samples["ybar"] / m.params.d, rest=common.rest_flags(m, tap_samples),
                    chaos_samples=tap_samples["w"] / math.sqrt(m.params.g * m.params.d), **kw)


def _as_2d(samples) -> np.ndarray:
    x = np.asarray(samples, dtype=float)
    if x.ndim == 1:
        return x[:, None]
    if x.ndim == 2:
        return x
    raise ValueError(f"samples has shape {x.shape}; expected (n,) or (n, k)")


def _smallest_period(x, tol, max_period) -> int:
    """Smallest ``p`` with ``max |x[n+p] - x[n]| <= tol``, seen repeating at least twice."""
    n = x.shape[0]
    for p in range(1, min(max_period, n // 2) + 1):
        if np.max(np.abs(x[p:] - x[:-p])) <= tol:
            return p
    return 0


def zero_one_test(x, *, n_c=64, seed=0) -> float:
    """Gottwald-Melbourne 0-1 test statistic ``K`` (median over random frequencies ``c``).

    Uses the modified mean-square displacement ``D_c`` and the correlation of ``D_c(n)`` with
    ``n`` for ``n <= len(x)/10``.  ``K ~ 0``: regular motion, ``K ~ 1``: chaos.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < MIN_SAMPLES:
        raise ValueError(f"the 0-1 test needs a 1-D sequence of at least {MIN_SAMPLES} "
                         f"samples; got shape {x.shape}")
    return float(np.median(_zero_one_K(x, _frequencies(n_c, seed), max(x.size // 10, 2))))


@lru_cache(maxsize=8)
def _frequencies(n_c, seed):
    return np.random.default_rng(seed).uniform(np.pi / 5, 4 * np.pi / 5, n_c)


@njit(cache=True, nogil=True)
def _zero_one_K(x, c, n_cut):
    """``K_c`` for every frequency ``c`` (translation variables, ``D_c``, correlation with n)."""
    n = x.size
    mean2 = np.mean(x) ** 2
    lags = np.arange(1, n_cut + 1).astype(np.float64)
    dl = lags - lags.mean()
    K = np.zeros(c.size)
    p = np.empty(n)
    q = np.empty(n)
    D = np.empty(n_cut)
    for i in range(c.size):
        sp = 0.0
        sq = 0.0
        for j in range(n):
            sp += x[j] * math.cos((j + 1) * c[i])
            sq += x[j] * math.sin((j + 1) * c[i])
            p[j] = sp
            q[j] = sq
        for k in range(1, n_cut + 1):
            acc = 0.0
            for j in range(n - k):
                dp = p[j + k] - p[j]
                dq = q[j + k] - q[j]
                acc += dp * dp + dq * dq
            D[k - 1] = acc / (n - k) - mean2 * (1 - math.cos(k * c[i])) / (1 - math.cos(c[i]))
        dD = D - D.mean()
        norm = math.sqrt(np.sum(dl * dl) * np.sum(dD * dD))
        K[i] = np.sum(dl * dD) / norm if norm > 0 else 0.0
    return K


