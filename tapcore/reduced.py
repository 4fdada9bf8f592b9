"""The reduced mass-centre model, eqs. 8-11 (``docs/physics.md``, "The reduced mass-centre
model").

``closure`` (``CLOSURES``, ``tapcore.closures``; derivation in docs/closures.md) says how
``y_1`` follows from ``ybar`` and so which ball eq. 8 becomes; ``"paper"`` (eq. 10) is the
default and is what the rest of this docstring describes.  Each closure's ball is run by both
integrators, except that Verlet (the DEM kernel, one restitution per contact) refuses a ball with
two (``"column"``).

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

import math

from . import presets
from .closures import ball, check_closure
from .dem import VerletColumn, iterate_column, simulate_column, verlet_column
from .options import CLOSURES, INTEGRATORS, reduced_integrator
from .params import ColumnParams, check_params
from .reduced_exact import (
    ReducedExactState,
    check_closure_of,
    iter_reduced_exact,
    simulate_reduced_exact,
)

__all__ = ["CLOSURES", "INTEGRATORS", "iter_reduced", "reduced_model", "simulate_reduced"]


def reduced_model(params: ColumnParams, closure="paper") -> VerletColumn:
    """The Verlet set-up of the ball of ``closure`` (eq. 10's by default: mass ``N^2 m``,
    gravity ``g/N``, starting at the DEM's equilibrium mass centre ``Y = ybar_eq/N`` at rest,
    eq. 11); ``extra["offset"]`` is added to ``ybar`` after the kernel's scaling."""
    b = ball(params, closure)
    if not b.one_restitution:
        raise ValueError(f"closure = {b.closure!r} gives its contact two restitutions (kick "
                         f"{b.e_kick:.4g}, landing {b.e_land:.4g}); integrator='verlet' runs the "
                         f"DEM kernel, whose floor contact has one: use integrator='exact'")
    # the Verlet closures (paper, block) keep the floor spring of params (K1, e_f)
    if b.closure == "paper":
        dt_stable = presets.dt_stable(params, "reduced")
        dt_default = presets.dt_default(params, "reduced")
    else:
        dt_stable = 2.0 * math.sqrt(b.mass / params.stiffest()[0])
        dt_default = presets.INTERACTIVE * dt_stable
    return verlet_column(params, name="reduced", mass=b.mass, gravity=b.gravity, n=1,
                         dt_stable=dt_stable, dt_default=dt_default, start=([b.Y0], [0.0]),
                         ybar_scale=b.scale, extra={"integrator": "verlet", "offset": b.offset,
                                                    "closure": b.closure})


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
                     record_dt=None, state=None, integrator=None, closure="paper"):
    """Run eqs. 10-11 for ``taps`` whole taps; a ``Result`` with ``model="reduced"``.

    ``ybar`` and ``tap_samples`` hold ``z`` and ``dz/dt``.  ``integrator`` (see ``_resolve``):
    ``"exact"`` (``tapcore.reduced_exact``, piecewise closed forms between located events; the
    default) or ``"verlet"`` (the DEM kernel with one ball: same conventions as
    ``tapcore.dem.simulate_dem``, ``dt`` checked against the reduced model's own limit
    ``reduced_model(params).dt_stable``).  A ``final_state`` continues its own integrator.
    ``closure``: one of ``CLOSURES`` (``ValueError`` otherwise); ``ybar`` is the closure's map
    from the ball to the mass centre, ``stats["closure"]`` names it.
    """
    check_params(params)
    check_closure(closure)
    if _resolve(integrator, dt, state) == "exact":
        return simulate_reduced_exact(params, taps, record=record, record_dt=record_dt,
                                      state=state, closure=ball(params, closure))
    check_closure_of(state, closure)
    column = reduced_model(params, closure)
    return _shifted(column, simulate_column(column, taps, dt=dt, record=record,
                                            record_dt=record_dt, state=state))


def iter_reduced(params: ColumnParams, taps=None, *, dt=None, record=("ybar",), record_dt=None,
                 state=None, integrator=None, closure="paper"):
    """Yield one ``Result`` per tap of the reduced model (see ``tapcore.dem.iter_dem``)."""
    check_params(params)
    check_closure(closure)
    if _resolve(integrator, dt, state) == "exact":
        return iter_reduced_exact(params, taps, record=record, record_dt=record_dt, state=state,
                                  closure=ball(params, closure))
    check_closure_of(state, closure)
    column = reduced_model(params, closure)
    return (_shifted(column, res) for res in
            iterate_column(column, taps, dt=dt, record=record, record_dt=record_dt,
                           state=state))


def _shifted(column: VerletColumn, res):
    """The Verlet result with the closure's ``ybar`` offset added (the kernel only scales)."""
    off = column.extra["offset"]
    if off:
        res.tap_samples["ybar"] += off
        if res.ybar is not None:
            res.ybar = res.ybar + off
    res.stats["closure"] = res.final_state.closure = column.extra["closure"]
    return res
