"""The reduced mass-centre model, eqs. 8-11 (``docs/physics.md``, "The reduced mass-centre
model").

With ``z = ybar``, ``M = N m`` and ``z* = z/N - y0``, eq. 10 (with eq. 3's sign) is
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
``N`` times one sphere's on the floor, and ``dt_default`` the same fraction of it as the DEM's
(``tapcore.presets``).
That default step is coarse for ``z`` (the ball's error times ``N``), so the default integrator is
the exact one (``tapcore.reduced_exact``); a ``dt`` selects Verlet.
"""

from __future__ import annotations

from . import presets
from .dem import VerletColumn, equilibrium, iterate_column, simulate_column, verlet_column
from .options import INTEGRATORS, reduced_integrator
from .params import ColumnParams
from .reduced_exact import ReducedExactState, iter_reduced_exact, simulate_reduced_exact

__all__ = ["INTEGRATORS", "iter_reduced", "reduced_model", "simulate_reduced"]


def reduced_model(params: ColumnParams) -> VerletColumn:
    """The Verlet set-up of eq. 10: one ball, mass ``N^2 m``, gravity ``g/N``, starting at the
    DEM's equilibrium mass centre ``Y = ybar_eq/N`` at rest (eq. 11)."""
    N = params.N
    y_eq, _v_eq = equilibrium(params)
    return verlet_column(params, name="reduced", mass=N * N * params.m, gravity=params.g / N,
                         n=1, dt_stable=presets.dt_stable(params, "reduced"),
                         dt_default=presets.dt_default(params, "reduced"),
                         start=([y_eq.mean() / N], [0.0]), ybar_scale=float(N),
                         extra={"integrator": "verlet"})


def _resolve(integrator, dt, state):
    """The integrator to run: the one asked for, else the one ``state`` came from, else
    ``"exact"`` unless a step ``dt`` is given (a step means the stepped Verlet integrator).

    The exact integrator is the default: at the Verlet default step the reduced ball's
    ``z = N Y`` carries ``N`` times the ball's error (1e-2 to 3e-1 d over a tap in the accuracy
    report), while the exact one costs ~0.1 ms a tap at any ``K1``.
    """
    if integrator is None and state is not None:
        integrator = "exact" if isinstance(state, ReducedExactState) else "verlet"
    return reduced_integrator(integrator, dt)


def simulate_reduced(params: ColumnParams, taps: int, *, dt=None, record=("ybar",),
                     record_dt=None, state=None, integrator=None):
    """Run eqs. 10-11 for ``taps`` whole taps; a ``Result`` with ``model="reduced"``.

    ``ybar`` and ``tap_samples`` hold ``z`` and ``dz/dt``.  ``integrator`` (see ``_resolve``):
    ``"exact"`` (``tapcore.reduced_exact``, piecewise closed forms between located events; the
    default) or ``"verlet"`` (the DEM kernel with one ball: same conventions as
    ``tapcore.dem.simulate_dem``, ``dt`` checked against the reduced model's own limit
    ``reduced_model(params).dt_stable``).  A ``final_state`` continues its own integrator.
    """
    if _resolve(integrator, dt, state) == "exact":
        return simulate_reduced_exact(params, taps, record=record, record_dt=record_dt,
                                      state=state)
    return simulate_column(reduced_model(params), taps, dt=dt, record=record,
                           record_dt=record_dt, state=state)


def iter_reduced(params: ColumnParams, taps=None, *, dt=None, record=("ybar",), record_dt=None,
                 state=None, integrator=None):
    """Yield one ``Result`` per tap of the reduced model (see ``tapcore.dem.iter_dem``)."""
    if _resolve(integrator, dt, state) == "exact":
        return iter_reduced_exact(params, taps, record=record, record_dt=record_dt, state=state)
    return iterate_column(reduced_model(params), taps, dt=dt, record=record,
                          record_dt=record_dt, state=state)
