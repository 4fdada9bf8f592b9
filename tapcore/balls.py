"""The balls of the reduced model's closures (``tapcore.closures``): what both integrators run.

A ``Ball`` is ``mass`` under ``gravity`` on a floor spring loading at ``k``, unloading with
``e_kick`` or ``e_land``, reported as ``ybar = scale Y + offset``.  ``paper_ball`` is eq. 10's;
``block_ball`` the rigid column's with given restitutions.  Kept apart from ``closures`` so the
exact integrator can run a ball without the calibrations that run it.
"""

from __future__ import annotations

from dataclasses import dataclass

from .dem import equilibrium
from .params import ColumnParams


@dataclass(frozen=True)
class Ball:
    """The ball of a closure: ``mass`` under ``gravity`` on a floor spring loading at ``k``,
    unloading with ``e_kick`` (contact present at a floor velocity jump) or ``e_land`` (contact
    begun in flight); reported as ``ybar = scale Y + offset``; starts at rest at ``Y0``
    (eq. 11: ``ybar`` is the DEM's equilibrium mass centre).  ``gamma`` is its map parameter."""

    closure: str
    mass: float
    gravity: float
    k: float
    e_kick: float
    e_land: float
    scale: float
    offset: float
    Y0: float
    gamma: float

    @property
    def one_restitution(self) -> bool:
        return self.e_kick == self.e_land


def paper_ball(params: ColumnParams) -> Ball:
    """Eq. 10: ``y_1 = ybar/N``, a ball of mass ``N^2 m`` under ``g/N`` on the floor spring
    (``K1``, ``e_f``), ``ybar = N Y``, starting at the DEM's equilibrium mass centre."""
    N = params.N
    ybar_eq = float(equilibrium(params)[0].mean())
    return Ball("paper", N * N * params.m, params.g / N, params.K1, params.e_f, params.e_f,
                float(N), 0.0, ybar_eq / N, params.gamma_N)


def block_ball(params: ColumnParams, closure: str, e_kick: float, e_land: float,
               ybar_eq=None) -> Ball:
    """The block closure's ball: mass ``N m`` under ``g`` on sphere 1's floor spring ``K1``,
    resting at its own equilibrium, which ``offset`` maps onto the DEM's mass centre
    ``ybar_eq`` (default: the DEM's ``equilibrium``)."""
    if ybar_eq is None:
        ybar_eq = float(equilibrium(params)[0].mean())
    M = params.N * params.m
    Y0 = params.r - M * params.g / _rest_stiffness(params, params.K1, e_kick)
    gamma = 2.0 * params.a * params.omega**2 * (1.0 + e_land) / params.g
    return Ball(closure, M, params.g, params.K1, e_kick, e_land, 1.0, ybar_eq - Y0, Y0, gamma)


def _rest_stiffness(params, k, e) -> float:
    """Law A rests on its loading line ``k``; law B on ``kappa = k/(1 + eps)`` (as the DEM)."""
    if params.contact_law == "walton-braun":
        return k
    return k / (1.0 + (1.0 - e * e) / (1.0 + e * e))


__all__ = ["Ball", "block_ball", "paper_ball"]
