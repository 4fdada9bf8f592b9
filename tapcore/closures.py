"""Closures of the reduced model: which ball eq. 8 becomes (derivation: docs/closures.md).

Summing eq. 2 over the spheres gives, exactly, ``N m ybar'' = F_floor(r - (y_1 - y_0)) - N m g``:
the floor and gravity are the only external forces.  A closure expresses ``y_1`` through
``ybar``, and so turns eq. 8 into one ball of centre ``Y`` on the floor spring:

- ``"paper"`` (eq. 10, the default): ``y_1 = ybar/N``.  With ``Y = z/N`` the ball has mass
  ``N^2 m``, gravity ``g/N``, the floor spring ``K1`` and restitution ``e_f``; ``ybar = N Y``.
  Its map parameter is ``gamma_N``.
- ``"block"``: ``y_1 = ybar - (N - 1) d/2``, the column as one rigid body: mass ``N m`` under
  ``g`` on sphere 1's floor spring (``K1``, ``e_f``); ``ybar = Y + c``, ``c`` placing the ball's
  equilibrium on the DEM's (the static compression, order ``N^2 m g/K1``).  Map parameter
  ``gamma``.
- ``"column"``: the block's ball with the column's two restitutions (the "inelastic bouncing
  ball" of Luding et al., Phys. Rev. E 49, 1634, 1994).  A contact present at a floor velocity
  jump (the tap start's kick, the tap end's stop) meets a compact column, which rebounds as a
  whole once a compression wave has crossed it and come back: ``e_kick`` is that column's
  restitution (``column_restitution``: one collision of the DEM's column with the floor, no
  gravity, no tap).  A contact begun in flight (a landing) meets the column dilated by the
  kick, which lands as a cascade of collisions: ``e_land`` is calibrated on one DEM tap at
  ``CALIBRATION``, a drive that is none of the paper's figures and not on the shipped atlas
  (``landing_restitution``).  Its map parameter is ``2 a omega^2 (1 + e_land)/g``.

``ball(params, closure)`` returns the ``Ball`` that both integrators of ``tapcore.reduced``
run.  The calibrations depend on the column (``N``, ``d``, ``rho``, ``K1``, ``e_p``, ``e_f``,
``g``, the law, the penalty), never on the drive (``a/d``, ``f``, ``tau_r``); each is computed
once per column and kept.
"""

from __future__ import annotations

from .balls import Ball, block_ball, paper_ball
from .calibration import CALIBRATION, calibrated, column_restitution, landing_restitution
from .options import CLOSURES
from .params import ColumnParams


def check_closure(closure) -> str:
    if closure not in CLOSURES:
        raise ValueError(f"closure = {closure!r} is not one of {CLOSURES}")
    return closure


def ball(params: ColumnParams, closure: str = "paper") -> Ball:
    """The ``Ball`` of ``closure`` for ``params`` (see the module docstring)."""
    check_closure(closure)
    if closure == "paper":
        return paper_ball(params)
    if closure == "block":
        return block_ball(params, "block", params.e_f, params.e_f)
    return block_ball(params, "column", column_restitution(params),
                      landing_restitution(params))


__all__ = ["CALIBRATION", "CLOSURES", "Ball", "ball", "calibrated", "check_closure",
           "column_restitution", "landing_restitution"]
