"""Initial states on the map's period-1 orbits ``v = m omega T`` (``docs/physics.md``, "Impact
map").

From rest the dissipative map never reaches these orbits, which coexist with locked and chaotic
sets; seeding next to them reveals the windows.  The period-1 orbit takes off at phase
``theta*`` (``cos theta* = m omega T (1 - e)/gamma``, ``theta*`` in ``(0, pi/2)``) with
``V = g_b v/(2 omega)`` and flies ``m T``; ``period1_state`` places the body where that flight is
at the first tap start after take-off (high-bounce approximation: take-off from floor level).

Gravity ``g_b`` and the map parameter are the model's (``Model.gravity``, ``Model.gamma_kind``):
``g`` and ``params.gamma`` for the DEM (its mass centre falls under ``g``), ``g/N`` and
``params.gamma_N`` for the reduced model and the hard ball under ``g/N``.  The DEM column is
placed as a rigid, uncompressed stack (spacing ``d``) with sphere 1 on the orbit
(``Model.flight_state``), so it lands like the ball.
"""

from __future__ import annotations

import math

from .. import checks
from ..models import as_model
from ..params import ColumnParams


def period1_takeoff(model, params: ColumnParams | None = None, m: int = 1):
    """``(theta*, V)`` of the period-1 orbit ``m`` for ``model`` (a name or a model value;
    ``ValueError`` if there is none)."""
    mdl = as_model(model, params)
    m = checks.integer("m", m, 1)
    gamma, e, omega_T = as_model("map", mdl.params, gamma_kind=mdl.gamma_kind).map_args()
    c = m * omega_T * (1.0 - e)
    if not (0.0 <= c < gamma):
        raise ValueError(f"no period-1 orbit m = {m}: {mdl.gamma_kind} = {gamma:.6g} must "
                         f"exceed c_m = m omega_T (1 - e) = {c:.6g}")
    return math.acos(c / gamma), mdl.gravity * m * omega_T / (2.0 * mdl.params.omega)


def period1_state(model, params: ColumnParams | None = None, m: int = 1):
    """A ``state=`` for ``model`` (a name or a model value) on the period-1 orbit ``m``, at the
    tap start ``k = 0``."""
    mdl = as_model(model, params)
    if not mdl.simulated:
        raise ValueError(f"model = {mdl.name!r}: period1_state is for the simulated models; "
                         "the map takes the integer seed m directly")
    theta, V = period1_takeoff(mdl, None, m)
    p, g_b = mdl.params, mdl.gravity
    s = (p.omega_T - theta) / p.omega  # flight time to the next tap start
    return mdl.flight_state(p.r + V * s - 0.5 * g_b * s * s, V - g_b * s)


def period1_seed(model, m: int = 1):
    """A seed for ``orbit_diagram(seeds=[...])``: ``params -> period1_state(model, params, m)``."""
    def seed(params):
        return period1_state(model, params, m)
    seed.__name__ = f"period1_m{m}"
    return seed
