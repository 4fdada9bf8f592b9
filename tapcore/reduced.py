"""The reduced mass-centre model, eqs. 8-11 (issue 2, part 3).

With ``z = ybar``, ``M = N m`` and ``z* = z/N - y0``, eq. 10 (with eq. 3's sign, physics.md) is
one ball of mass ``N M = N^2 m`` under gravity ``g/N`` on the moving floor, touching it through
the same floor spring as a sphere (``K1``, ``e_f``, the chosen law, the penalty) at height ``r``.
So it reuses the DEM kernel with ``N = 1``, ``m' = N^2 m``, ``g' = g/N``; the ball's lab height is
``Y = z* + y0 = z/N`` and the result reports ``ybar = z = N Y`` (and ``w = N dY/dt``).
``floor_impacts.v`` is the ball's lab velocity ``dY/dt`` (m/s), comparable with the hard ball
under ``g/N``; ``positions``, if recorded, is ``Y`` (``n x 1``).

Start (eq. 11): the DEM's equilibrium mass centre at rest, ``Y = ybar_eq/N``, with the floor
contact on its loading branch (``a_max`` = its initial overlap).  That start is not the ball's own
equilibrium (overlap ``N m g/K1``), so the ball first oscillates about it.

Its stiffest mode is the floor spring on mass ``N^2 m``: ``dt_stable = 2 sqrt(N^2 m / k)``,
``N`` times one sphere's on the floor, and ``dt_default = config.DT_FRACTION * dt_stable``.
"""

from __future__ import annotations

import math

from . import config
from .dem import _iterate, _law_code, _Model, _param_vector, _simulate, equilibrium
from .params import ColumnParams
from .reduced_exact import iter_reduced_exact, simulate_reduced_exact

#: ``"verlet"``: the DEM kernel with N = 1 (steps ``dt``); ``"exact"``: piecewise-exact closed
#: forms between located events (``tapcore.reduced_exact``; no step, ``dt`` is not used).
INTEGRATORS = ("verlet", "exact")


def reduced_model(params: ColumnParams) -> _Model:
    """The kernel set-up of eq. 10: one ball, mass ``N^2 m``, gravity ``g/N``."""
    N = params.N
    m_ball = N * N * params.m
    dt_stable = 2.0 * math.sqrt(m_ball / params.stiffest()[0])
    y_eq, _v_eq = equilibrium(params)
    start = ([y_eq.mean() / N], [0.0])
    return _Model("reduced", params, _param_vector(params, m_ball, params.g / N),
                  _law_code(params), 1, dt_stable, config.DT_FRACTION * dt_stable,
                  ybar_scale=float(N), extra={"start": start})


def _check_integrator(integrator):
    if integrator not in INTEGRATORS:
        raise ValueError(f"integrator = {integrator!r} is not one of {INTEGRATORS}")


def simulate_reduced(params: ColumnParams, taps: int, *, dt=None, record=("ybar",),
                     record_dt=None, state=None, integrator="verlet"):
    """Run eqs. 10-11 for ``taps`` whole taps; a ``Result`` with ``model="reduced"``.

    Same conventions as ``tapcore.dem.simulate_dem`` (segments, continuation, stats, errors);
    ``ybar`` and ``tap_samples`` hold ``z`` and ``dz/dt``.  ``dt`` is checked against the
    reduced model's own limit (``reduced_model(params).dt_stable``).  ``integrator="exact"``
    runs ``tapcore.reduced_exact.simulate_reduced_exact`` instead (no step: ``dt`` is not
    used; its ``final_state`` continues only an ``"exact"`` run).
    """
    _check_integrator(integrator)
    if integrator == "exact":
        return simulate_reduced_exact(params, taps, record=record, record_dt=record_dt,
                                      state=state)
    return _simulate(reduced_model(params), taps, dt, record, record_dt, state)


def iter_reduced(params: ColumnParams, taps=None, *, dt=None, record=("ybar",), record_dt=None,
                 state=None, integrator="verlet"):
    """Yield one ``Result`` per tap of the reduced model (see ``tapcore.dem.iter_dem``)."""
    _check_integrator(integrator)
    if integrator == "exact":
        return iter_reduced_exact(params, taps, record=record, record_dt=record_dt, state=state)
    return _iterate(reduced_model(params), taps, dt, record, record_dt, state)


__all__ = ["INTEGRATORS", "iter_reduced", "reduced_model", "simulate_reduced"]
