"""Initial states on the map's period-1 orbits ``v = m omega T`` (physics.md, "Impact map").

From rest the dissipative map never reaches these orbits, which coexist with locked and chaotic
sets; seeding next to them reveals the windows.  The period-1 orbit takes off at phase
``theta*`` (``cos theta* = m omega T (1 - e)/gamma``, ``theta*`` in ``(0, pi/2)``) with
``V = g_b v/(2 omega)`` and flies ``m T``; ``period1_state`` places the body where that flight is
at the first tap start after take-off (high-bounce approximation: take-off from floor level).

Gravity ``g_b`` and the map parameter: ``g`` and ``params.gamma`` for the DEM (its mass centre
falls under ``g``), ``g/N`` and ``params.gamma_N`` for the reduced model and the hard ball.
The DEM column is placed as a rigid, uncompressed stack (spacing ``d``) with sphere 1 on the
orbit, so it lands like the ball.
"""

from __future__ import annotations

import math

import numpy as np

from .. import checks
from ..params import ColumnParams
from . import _models


def period1_takeoff(model: str, params: ColumnParams, m: int = 1) -> tuple[float, float]:
    """``(theta*, V)`` of the period-1 orbit ``m`` for ``model`` (``ValueError`` if none)."""
    _models.check_model(model)
    m = checks.integer("m", m, 1)
    kind = "gamma" if model in ("dem", "map") else "gamma_N"
    gamma, e, omega_T = _models.map_args(params, kind)
    c = m * omega_T * (1.0 - e)
    if not (0.0 <= c < gamma):
        raise ValueError(f"no period-1 orbit m = {m}: {kind} = {gamma:.6g} must exceed "
                         f"c_m = m omega_T (1 - e) = {c:.6g}")
    g_b = params.g if kind == "gamma" else params.g / params.N
    return math.acos(c / gamma), g_b * m * omega_T / (2.0 * params.omega)


def period1_state(model: str, params: ColumnParams, m: int = 1):
    """A ``state=`` for ``model`` on the period-1 orbit ``m``, at the tap start ``k = 0``."""
    if model not in _models.SIMULATED:
        raise ValueError(f"model = {model!r}: period1_state is for {_models.SIMULATED}; "
                         "the map takes the integer seed m directly")
    theta, V = period1_takeoff(model, params, m)
    g_b = params.g if model == "dem" else params.g / params.N
    s = (params.omega_T - theta) / params.omega  # flight time to the next tap start
    Y, W = params.r + V * s - 0.5 * g_b * s * s, V - g_b * s
    if model == "dem":
        from ..dem import dem_state
        N = params.N
        return dem_state(params, Y + params.d * np.arange(N), np.full(N, W), 0, np.zeros(N))
    if model == "reduced":  # the default (exact) integrator's state, in flight
        from ..reduced_exact import FREE, ReducedExactState
        return ReducedExactState(k=0, t=0.0, Y=Y, V=W, mode=FREE, a_max=0.0,
                                 params=params.values())
    from ..hard_ball import HardBallState
    return HardBallState(k=0, t=0.0, Y=Y, V=W, stuck=False, gravity="g/N",
                         params=params.values())


def period1_seed(model: str, m: int = 1):
    """A seed for ``orbit_diagram(seeds=[...])``: ``params -> period1_state(model, params, m)``."""
    def seed(params):
        return period1_state(model, params, m)
    seed.__name__ = f"period1_m{m}"
    return seed
