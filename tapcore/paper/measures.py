"""Measures behind the verdicts: period classes, orderings, parting, transitions.

- Classes are ``tapcore.analysis.classify`` on tap samples (the map S of eq. 15), for the mass
  centre (``classify_taps``) and for each sphere (its ``y_i(kT)/d``, rest when within the
  analysis' rest tolerances of its own equilibrium, 0-1 test on ``v_i``).  Their codes index
  ``KINDS`` = rest, periodic, quasi-periodic, chaotic: an ordinal scale of irregularity.
- ``ordering``: the fraction of cell pairs of different classes whose order in a grouping
  (``gamma``, ``a/d``, ...) is the order of their classes (ties in the grouping count half):
  1 means one threshold per class boundary separates the cells, 0.5 is what a random grouping
  scores.
- ``parting``: the distance between the tap samples of two runs, tap by tap.
"""

from __future__ import annotations

import math

import numpy as np

from ..analysis import KINDS, classify
from ..analysis.common import REST_TOL_W, REST_TOL_Y
from ..params import ColumnParams

#: A difference of mass-centre heights below this is taken as not perceptible (in d): the
#: paper's figures plot the whole column, some 25 d tall.
PERCEPTIBLE = 0.1

IRREGULAR = ("quasi-periodic", "chaotic")


def sphere_classes(p: ColumnParams, y, v, y_eq) -> list:
    """The class of each sphere's tap samples ``y[:, i]`` (``v`` its velocities, ``y_eq`` the
    equilibrium it rests at)."""
    y, v = np.asarray(y) / p.d, np.asarray(v) / math.sqrt(p.g * p.d)
    rest = (np.abs(y - np.asarray(y_eq) / p.d) <= REST_TOL_Y) & (np.abs(v) <= REST_TOL_W)
    return [classify(y[:, i], rest=rest[:, i], chaos_samples=v[:, i]) for i in range(y.shape[1])]


def majority(kinds) -> str:
    """The most frequent class (ties: the more irregular)."""
    counts = {k: list(kinds).count(k) for k in KINDS}
    return max(KINDS, key=lambda k: (counts[k], KINDS.index(k)))


def regularity(kind: str) -> str:
    """``"regular"`` (rest, periodic) or ``"irregular"`` (quasi-periodic, chaotic)."""
    return "irregular" if kind in IRREGULAR else "regular"


def code(kind: str) -> int:
    return KINDS.index(kind)


def groupings(params: list[ColumnParams]) -> dict:
    """Candidate groupings of a set of cells: ``gamma`` (eq. 13), ``a/d``, ``Gamma = a omega^2/g``,
    the floor's peak speed ``a omega/sqrt(g d)``."""
    return {
        "gamma": [p.gamma for p in params],
        "a/d": [p.a_over_d for p in params],
        "Gamma": [p.a * p.omega**2 / p.g for p in params],
        "a omega/sqrt(g d)": [p.a * p.omega / math.sqrt(p.g * p.d) for p in params],
    }


def ordering(x, codes) -> dict:
    """``fraction`` of pairs of cells of different class ordered as their classes by ``x``
    (ties in ``x`` count half), the number of such ``pairs`` and of ``discordant`` ones."""
    x, c = np.asarray(x, float), np.asarray(codes, int)
    xi, xj = np.meshgrid(x, x, indexing="ij")
    ci, cj = np.meshgrid(c, c, indexing="ij")
    pairs = ci < cj
    n = int(pairs.sum())
    if n == 0:
        return {"fraction": None, "pairs": 0, "discordant": 0}
    good = np.where(xi < xj, 1.0, np.where(xi == xj, 0.5, 0.0))[pairs]
    return {"fraction": float(good.mean()), "pairs": n, "discordant": int((good == 0).sum())}


def monotone(codes) -> bool:
    """Whether a class sequence never steps back down the irregularity scale."""
    c = np.asarray(codes)
    return bool(np.all(np.diff(c) >= 0))


def transitions(kinds) -> list[int]:
    """Indices ``i`` where the class changes between points ``i`` and ``i + 1``."""
    return [i for i in range(len(kinds) - 1) if kinds[i] != kinds[i + 1]]


def parting(ybar_a, ybar_b, d: float, t_a=None, t_b=None) -> dict:
    """Distance of the tap samples of two runs, per tap (``sep``, in d), the first tap where it
    reaches ``PERCEPTIBLE`` and 1 d (None if never), its growth rate per tap (least squares of
    ``ln sep`` over the taps before it first reaches 1 d, on the samples above 1e-9 d; None
    with fewer than 3) and, given two recordings ``ybar(t)`` on one grid, ``max_t``: their
    largest distance."""
    n = min(len(ybar_a), len(ybar_b))
    sep = np.abs(np.asarray(ybar_a[:n]) - np.asarray(ybar_b[:n])) / d
    out = {"sep": sep.tolist(), "first_perceptible": _first(sep, PERCEPTIBLE),
           "first_1d": _first(sep, 1.0), "growth_per_tap": None, "max_tap": float(sep.max())}
    end = out["first_1d"] if out["first_1d"] is not None else n
    k = np.arange(n)[:end]
    s = sep[:end]
    live = s > 1e-9
    if live.sum() >= 3:
        out["growth_per_tap"] = float(np.polyfit(k[live], np.log(s[live]), 1)[0])
    if t_a is not None and t_b is not None:
        m = min(len(t_a), len(t_b))
        out["max_t"] = float(np.max(np.abs(np.asarray(t_a[:m]) - np.asarray(t_b[:m]))) / d)
    return out


def _first(sep, level):
    hit = np.nonzero(sep >= level)[0]
    return int(hit[0]) if hit.size else None


def windows(values, kinds, periods, want=("periodic", "rest")) -> list[dict]:
    """Runs of consecutive ``values`` whose class is in ``want``: ``[{"from", "to", "periods"}]``."""
    out, cur = [], None
    for v, k, p in zip(values, kinds, periods):
        if k in want:
            if cur is None:
                cur = {"from": float(v), "to": float(v), "periods": set()}
            cur["to"] = float(v)
            cur["periods"].add(int(p))
        elif cur is not None:
            out.append(cur)
            cur = None
    if cur is not None:
        out.append(cur)
    for w in out:
        w["periods"] = sorted(w["periods"])
    return out
