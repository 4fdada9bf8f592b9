"""The DEM's ``integrator`` option: ``"verlet"`` (velocity Verlet, ``tapcore.dem``), ``"exact"``
(closed forms between located events, ``tapcore.dem_exact``) or ``"auto"``, the default: the
exact integrator where it is the faster, Verlet elsewhere.

``auto`` compares the cost of one tap in Verlet sphere-steps: Verlet's own count (``N`` times
the steps of a tap at ``dt_default``) and the exact integrator's, ``EXACT_COST`` (measured in
one run of ``benchmarks/bench_dem_exact.py`` at the paper's Fig. 1 parameters, as the exact
run's time over Verlet's time per sphere-step).  The exact integrator's cost is its events'.
Fig. 1 is the costliest of the paper's figures: its column lands from every tap's flight as a
cascade of collisions in all its contacts, ~12500 events per tap at ``N = 20`` (2000-4000 at
Figs. 2 and 4, whose columns never settle), so the choice errs towards Verlet there. Verlet's
cost grows as ``sqrt(K1)``, the exact integrator's more slowly, as the cascade's events multiply
(measured at Fig. 1: ``N = 8``, 2380 events per tap at the default ``K1``, 4700 at ``1e7``;
``N = 12``, 4100, 7600 and 9400 at ``1e8``), bounded above by ``(K1/K1_ref)^K1_SLOPE``: a stiff
column goes exact at somewhat larger ``N``.  The restitution changes the count most
(``RESTITUTION_FACTOR``): below ``e ~ 0.9`` the upper contacts bounce on their ``K2`` lines
through the rest window, their force vanishing and resuming inside the residual overlap (law A
is elastic below ``a_max``), up to 50 times the events at ``e = 0.95`` for a few spheres; a
nearly elastic column's cascade is shorter.  ``auto`` picks exact only where it is at least
``MARGIN`` times cheaper, and only where the exact integrator applies: law A with the ``"keep"``
residual rule and no step given (a ``dt`` means Verlet).
"""

from __future__ import annotations

import math

import numpy as np

from . import checks, presets
from .params import check_params

#: The integrators, the default first.
INTEGRATORS = ("auto", "verlet", "exact")

#: The exact integrator's cost per tap at Fig. 1 (``f = 15 Hz``, ``a/d = 0.5``, ``tau_r = 0.4 s``,
#: ``K1 = 2.8e5 N/m``), in Verlet sphere-steps, by ``N`` (the "exact (s-s)" column of one run of
#: ``benchmarks/bench_dem_exact.py``; log-log interpolated; beyond the last point it grows as
#: its last slope, ``N^3.8``).
EXACT_COST = {1: 2.6e4, 2: 8.3e4, 3: 2.4e5, 4: 3.7e5, 6: 9.9e5, 8: 5.8e6, 12: 1.6e7,
              16: 8.5e7, 20: 2.0e8}

#: ``EXACT_COST``'s stiffness, and the exponent of its growth with ``K1``: the upper envelope
#: of the ``N = 8`` and ``N = 12`` costs measured at ``K1 = 1e7`` and ``1e8`` in the same run
#: (their exponents over the table are 0.08-0.30).
K1_REF, K1_SLOPE = 2.8e5, 0.3

#: The exact integrator's cost at Fig. 1 relative to ``EXACT_COST`` (``e = 0.95``) at other
#: restitutions ``e`` of the pairs, by ``e`` and ``N``: the ratio of the two costs measured in one
#: run of ``benchmarks/bench_dem_exact.py --restitution-table`` (its last line).  Interpolated
#: linearly in ``e`` and in ``log N``, in the log of the factor; beyond the table, its edge.
RESTITUTION_FACTOR = {
    0.5: {1: 13.93, 2: 39.13, 3: 52.18, 4: 51.56, 6: 30.06, 8: 4.56, 12: 6.95},
    0.7: {1: 1.03, 2: 7.48, 3: 13.92, 4: 10.21, 6: 7.81, 8: 2.57, 12: 2.83},
    0.8: {1: 1.53, 2: 1.27, 3: 3.37, 4: 8.31, 6: 6.96, 8: 1.87, 12: 2.22},
    0.9: {1: 1.03, 2: 0.58, 3: 1.22, 4: 1.88, 6: 3.19, 8: 1.7, 12: 2.49},
    0.95: {1: 1.0, 2: 1.0, 3: 1.0, 4: 1.0, 6: 1.0, 8: 1.0, 12: 1.0},
    0.98: {1: 0.95, 2: 0.86, 3: 0.75, 4: 1.05, 6: 0.65, 8: 0.32, 12: 0.29},
    1.0: {1: 0.85, 2: 0.75, 3: 0.57, 4: 0.69, 6: 0.5, 8: 0.15, 12: 0.16}}

#: How much cheaper the exact integrator must be for ``auto`` to pick it.
MARGIN = 2.0

__all__ = ["EXACT_COST", "INTEGRATORS", "K1_REF", "K1_SLOPE", "MARGIN", "RESTITUTION_FACTOR",
           "choose", "exact_cost", "restitution_factor", "verlet_cost"]


def exact_cost(N: int, K1: float = K1_REF, e: float = 0.95) -> float:
    """``EXACT_COST`` at ``N``, ``K1`` and the pairs' restitution ``e`` (sphere-steps per tap)."""
    return _table_cost(N) * max(1.0, K1 / K1_REF) ** K1_SLOPE * restitution_factor(N, e)


def restitution_factor(N: int, e: float) -> float:
    """``RESTITUTION_FACTOR`` at ``N`` and ``e``."""
    es = sorted(RESTITUTION_FACTOR)
    ns = np.log(sorted(RESTITUTION_FACTOR[es[0]]))
    rows = [np.log([RESTITUTION_FACTOR[x][n] for n in sorted(RESTITUTION_FACTOR[x])])
            for x in es]
    at_n = [np.interp(math.log(N), ns, row) for row in rows]
    return float(math.exp(np.interp(e, es, at_n)))


def _table_cost(N: int) -> float:
    n = np.array(sorted(EXACT_COST), dtype=float)
    c = np.log([EXACT_COST[k] for k in sorted(EXACT_COST)])
    x = math.log(N)
    if N <= n[-1]:
        return float(math.exp(np.interp(x, np.log(n), c)))
    slope = (c[-1] - c[-2]) / (math.log(n[-1]) - math.log(n[-2]))
    return float(math.exp(c[-1] + slope * (x - math.log(n[-1]))))


def verlet_cost(params) -> float:
    """Verlet's sphere-steps per tap at ``dt_default``."""
    dt = presets.dt_default(params, "dem")
    steps = math.ceil(params.pulse_duration / dt)
    if params.tau_r > 0:
        steps += math.ceil(params.tau_r / dt)
    return float(params.N * steps)


def choose(params, integrator=None, dt=None, residual="keep") -> tuple[str, str]:
    """``(integrator, reason)``: the integrator a DEM run uses, and why (for its ``stats``)."""
    check_params(params)
    integrator = checks.choice("integrator", "auto" if integrator is None else integrator,
                               INTEGRATORS)
    if integrator == "exact":
        if dt is not None:
            raise ValueError(f"dt = {dt!r}: the exact integrator takes no step; give "
                             "integrator='verlet' (or 'auto') to run with a step")
        if residual != "keep":
            raise ValueError(f"residual = {residual!r}: the exact integrator models law A's "
                             "'keep' rule only; use integrator='verlet'")
        return "exact", "asked for"
    if integrator == "verlet":
        return "verlet", "asked for"
    if dt is not None:
        return "verlet", "auto: a step dt was given"
    if params.contact_law != "walton-braun" or residual != "keep":
        return "verlet", "auto: the exact integrator models law A with residual 'keep' only"
    v, e = verlet_cost(params), exact_cost(params.N, params.K1, params.e_p)
    if e * MARGIN <= v:
        return "exact", (f"auto: exact is ~{v / e:.1g}x cheaper here (Verlet {v:.2g} "
                         f"sphere-steps per tap, exact ~{e:.2g} at Fig. 1)")
    return "verlet", (f"auto: Verlet is cheaper or close here ({v:.2g} sphere-steps per tap, "
                      f"exact ~{e:.2g} at Fig. 1)")
