"""The DEM's ``integrator`` option: ``"verlet"`` (velocity Verlet, ``tapcore.dem``), ``"exact"``
(closed forms between located events, ``tapcore.dem_exact``) or ``"auto"``, the default: the
exact integrator where it is the faster, Verlet elsewhere.

``auto`` compares the cost of one tap in Verlet sphere-steps: Verlet's own count (``N`` times
the steps of a tap at ``dt_default``) and the exact integrator's, ``EXACT_COST`` (measured in
one run of ``benchmarks/bench_dem.py`` at the paper's Fig. 1 parameters, as the exact run's time
over Verlet's time per sphere-step).  Fig. 1 is the costliest case measured: its upper spheres
rattle through the whole rest window (12600 events per tap at ``N = 20``, against 2000-4000 at
Figs. 2 and 4), so the choice errs towards Verlet.  Verlet's cost grows as ``sqrt(K1)``, the
exact integrator's more slowly, as its rattling events multiply (measured at Fig. 1: ``N = 8``,
2380 events per tap at the default ``K1``, 4700 at ``1e7``; ``N = 12``, 4100, 7600 and 9400 at
``1e8``), bounded above by ``(K1/K1_ref)^K1_SLOPE``: a stiff column goes exact at somewhat
larger ``N``.  ``auto`` picks exact only where it is
at least ``MARGIN`` times cheaper, and only where the exact integrator applies: law A with the
``"keep"`` residual rule and no step given (a ``dt`` means Verlet).
"""

from __future__ import annotations

import math

import numpy as np

from . import checks, presets

#: The integrators, the default first.
INTEGRATORS = ("auto", "verlet", "exact")

#: The exact integrator's cost per tap at Fig. 1 (``f = 15 Hz``, ``a/d = 0.5``, ``tau_r = 0.4 s``,
#: ``K1 = 2.8e5 N/m``), in Verlet sphere-steps, by ``N`` (log-log interpolated; beyond the last
#: point it grows as its last slope, ``N^3.7``).
EXACT_COST = {1: 2.6e4, 2: 5.3e4, 3: 1.6e5, 4: 3.9e5, 6: 8.7e5, 8: 2.6e6, 10: 5.9e6,
              12: 1.1e7, 16: 8.8e7, 20: 2.0e8}

#: ``EXACT_COST``'s stiffness, and the exponent of its growth with ``K1`` (the upper envelope
#: of the ``N = 8`` and ``N = 12`` costs measured at ``K1 = 1e7`` and ``1e8``).
K1_REF, K1_SLOPE = 2.8e5, 1.0 / 3.0

#: How much cheaper the exact integrator must be for ``auto`` to pick it.
MARGIN = 2.0

__all__ = ["EXACT_COST", "INTEGRATORS", "K1_REF", "K1_SLOPE", "MARGIN", "choose", "exact_cost", "verlet_cost"]


def exact_cost(N: int, K1: float = K1_REF) -> float:
    """``EXACT_COST`` at ``N`` and ``K1`` (sphere-steps per tap)."""
    return _table_cost(N) * max(1.0, K1 / K1_REF) ** K1_SLOPE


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
    v, e = verlet_cost(params), exact_cost(params.N, params.K1)
    if e * MARGIN <= v:
        return "exact", (f"auto: exact is ~{v / e:.1g}x cheaper here (Verlet {v:.2g} "
                         f"sphere-steps per tap, exact ~{e:.2g} at Fig. 1)")
    return "verlet", (f"auto: Verlet is cheaper or close here ({v:.2g} sphere-steps per tap, "
                      f"exact ~{e:.2g} at Fig. 1)")
