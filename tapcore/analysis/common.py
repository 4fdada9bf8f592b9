"""What every analysis verb shares: the swept parameters, the map's table over a sweep, the rest
flags of tap samples, and a run after a transient.  The models themselves are values of
``tapcore.models`` (``as_model`` turns a name and options into one).

- ``PARAMS``: the swept parameters; ``"e"`` sets both ``e_p`` and ``e_f`` (``ColumnParams``'
  alias); ``"gamma"`` is the map's own parameter and is only accepted for the map.
- "Rest": a tap sample within ``REST_TOL_Y d`` and ``REST_TOL_W sqrt(g d)`` of the model's
  rest state (``Model.rest_height``).
"""

from __future__ import annotations

import math

import numpy as np

from .. import checks
from ..models import Model, model
from ..params import ALIASES, ColumnParams

PARAMS = ("gamma", "a_over_d", "f", "e", "tau_r", "N")

#: A tap sample is "at rest" when ``|ybar - ybar_rest| <= REST_TOL_Y d`` and
#: ``|w| <= REST_TOL_W sqrt(g d)``.  A settled DEM column keeps elastic oscillations of about
#: ``N m g / K1 ~ 5e-5 d`` (the Walton-Braun law is elastic below ``alpha_max``), far below these.
REST_TOL_Y = 1e-3
REST_TOL_W = 0.05


def check_param(m: Model, param: str) -> str:
    checks.choice("param", param, PARAMS)
    if param == "gamma" and m.simulated:
        raise ValueError(f"param = 'gamma' is the impact map's own parameter; model = {m.name!r} "
                         "takes one of ('a_over_d', 'f', 'e', 'tau_r', 'N')")
    return param


def params_for(base: ColumnParams, param: str, value) -> ColumnParams:
    """``base`` with ``param`` set to ``value`` (``"e"`` sets ``e_p`` and ``e_f``).

    ``"gamma"`` leaves ``base`` unchanged (the map takes it directly, see ``map_table``).
    """
    if param == "gamma":
        return base
    if param == "N":
        return base.copy(N=checks.integer("N", value, 1))
    return base.copy(**{param: float(value)})


def map_table(base: ColumnParams, param: str, values, gamma_kind="gamma") -> np.ndarray:
    """``(len(values), 3)`` array of the map's ``(gamma, e, omega_T)`` over a sweep, vectorised.

    The sweep is validated by building ``ColumnParams`` at its two ends (every allowed range is
    an interval); the rows then follow ``ColumnParams``' own definitions of ``gamma``,
    ``gamma_N`` and ``omega_T`` without building one object per value.
    """
    checks.choice("gamma_kind", gamma_kind, model("map").OPTIONS["gamma_kind"])
    values = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{param} values contain NaN or inf")
    for v in (values.min(), values.max()):
        params_for(base, param, v)
    if param == "gamma":
        if values.min() < 0:
            raise ValueError(f"gamma = {checks.shown(values.min())} is outside the allowed range "
                             "[0, inf)")
        return np.stack([values, np.full_like(values, base.e_f),
                         np.full_like(values, base.omega_T)], axis=1)
    p = {k: np.full_like(values, getattr(base, k)) for k in ("a_over_d", "f", "tau_r", "N")}
    p["e_f"] = np.full_like(values, base.e_f)
    for name in ALIASES.get(param, (param,)):
        if name in p:  # the map reads e_f only
            p[name] = values
    omega = 2.0 * np.pi * p["f"]
    omega_T = omega * (np.pi / omega + p["tau_r"])
    gamma = 2.0 * p["a_over_d"] * base.d * omega**2 * (1.0 + p["e_f"]) / base.g
    if gamma_kind == "gamma_N":
        gamma = gamma * p["N"]
    return np.stack([gamma, p["e_f"], omega_T], axis=1)


def simulate_after(m: Model, taps: int, *, transient=0, state=None, **record):
    """``m.simulate`` for ``taps`` taps after ``transient`` unrecorded ones."""
    if transient:
        state = m.simulate(transient, state=state).final_state
    return m.simulate(taps, state=state, **record)


def rest_flags(m: Model, tap_samples) -> np.ndarray:
    """Boolean per tap sample of model ``m``: at rest on the floor (``REST_TOL_*``)."""
    p = m.params
    dy = np.abs(tap_samples["ybar"] - m.rest_height()) / p.d
    dw = np.abs(tap_samples["w"]) / math.sqrt(p.g * p.d)
    return (dy <= REST_TOL_Y) & (dw <= REST_TOL_W)
