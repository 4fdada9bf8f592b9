"""Uniform dispatch over the four models, so that every analysis verb works on each of them.

- ``MODELS``: ``"map"`` (eqs. 13-14 with the rest-and-relaunch rule), ``"hard_ball"`` (the exact
  ball, gravity ``g/N`` so that its ``ybar`` compares with ``z``), ``"reduced"`` (eqs. 8-11) and
  ``"dem"`` (eqs. 1-7).
- ``PARAMS``: the swept parameters; ``"e"`` sets both ``e_p`` and ``e_f``; ``"gamma"`` is the map's
  own parameter and is only accepted for the map.
- The map reads ``(gamma, e, omega_T)`` from a ``ColumnParams``: ``e = e_f``, ``omega_T = omega T``
  and ``gamma = params.gamma`` (with ``g``) or ``params.gamma_N`` (with ``g/N``, the reduced
  model's own parameter) by ``gamma_kind``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from .. import checks
from ..params import ColumnParams

MODELS = ("map", "hard_ball", "reduced", "dem")
SIMULATED = ("hard_ball", "reduced", "dem")
PARAMS = ("gamma", "a_over_d", "f", "e", "tau_r", "N")
GAMMA_KINDS = ("gamma", "gamma_N")

#: A tap sample is "at rest" when ``|ybar - ybar_rest| <= REST_TOL_Y d`` and
#: ``|w| <= REST_TOL_W sqrt(g d)``.  A settled DEM column keeps elastic oscillations of about
#: ``N m g / K1 ~ 5e-5 d`` (the Walton-Braun law is elastic below ``alpha_max``), far below these.
REST_TOL_Y = 1e-3
REST_TOL_W = 0.05


def check_model(model: str) -> str:
    if model not in MODELS:
        raise ValueError(f"model = {model!r} is not one of {MODELS}")
    return model


def check_param(model: str, param: str) -> str:
    if param not in PARAMS:
        raise ValueError(f"param = {param!r} is not one of {PARAMS}")
    if param == "gamma" and model != "map":
        raise ValueError(f"param = 'gamma' is the impact map's own parameter; model = {model!r} "
                         "takes one of ('a_over_d', 'f', 'e', 'tau_r', 'N')")
    return param


def check_gamma_kind(gamma_kind: str) -> str:
    if gamma_kind not in GAMMA_KINDS:
        raise ValueError(f"gamma_kind = {gamma_kind!r} is not one of {GAMMA_KINDS}")
    return gamma_kind


def params_for(base: ColumnParams, param: str, value) -> ColumnParams:
    """``base`` with ``param`` set to ``value`` (``"e"`` sets ``e_p`` and ``e_f``).

    ``"gamma"`` leaves ``base`` unchanged (the map takes it directly, see ``map_args``).
    """
    if param == "gamma":
        return base
    if param == "e":
        return base.copy(e_p=float(value), e_f=float(value))
    if param == "N":
        return base.copy(N=checks.integer("N", value, 1))
    return base.copy(**{param: float(value)})


def map_args(params: ColumnParams, gamma_kind="gamma", gamma=None) -> tuple[float, float, float]:
    """``(gamma, e, omega_T)`` of the impact map for ``params`` (``gamma`` overrides)."""
    check_gamma_kind(gamma_kind)
    if gamma is None:
        gamma = params.gamma if gamma_kind == "gamma" else params.gamma_N
    return float(gamma), float(params.e_f), float(params.omega_T)


def map_table(base: ColumnParams, param: str, values, gamma_kind="gamma") -> np.ndarray:
    """``(len(values), 3)`` array of ``map_args`` over a sweep, vectorised.

    The sweep is validated by building ``ColumnParams`` at its two ends (every allowed range is
    an interval); the rows then follow ``ColumnParams``' own definitions of ``gamma``,
    ``gamma_N`` and ``omega_T`` without building one object per value.
    """
    check_gamma_kind(gamma_kind)
    values = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(values)):
        raise ValueError(f"{param} values contain NaN or inf")
    for v in (values.min(), values.max()):
        params_for(base, param, v)
    if param == "gamma":
        if values.min() < 0:
            raise ValueError(f"gamma = {values.min()!r} is outside the allowed range [0, inf)")
        return np.stack([values, np.full_like(values, base.e_f),
                         np.full_like(values, base.omega_T)], axis=1)
    p = {k: np.full_like(values, getattr(base, k)) for k in ("a_over_d", "f", "tau_r", "N")}
    p["e_f"] = np.full_like(values, base.e_f)
    p["e_f" if param == "e" else param] = values
    omega = 2.0 * np.pi * p["f"]
    omega_T = omega * (np.pi / omega + p["tau_r"])
    gamma = 2.0 * p["a_over_d"] * base.d * omega**2 * (1.0 + p["e_f"]) / base.g
    if gamma_kind == "gamma_N":
        gamma = gamma * p["N"]
    return np.stack([gamma, p["e_f"], omega_T], axis=1)


def simulate(model: str, params: ColumnParams, taps: int, *, state=None, record=(),
             record_dt=None, dt=None):
    """Run a simulated model for ``taps`` taps (a ``tapcore.result.Result``).

    ``dt`` (s) is the soft models' step (``None``: their default); the event-driven hard ball has
    none and refuses one.
    """
    if model == "dem":
        from ..dem import simulate_dem
        return simulate_dem(params, taps, dt=dt, record=record, record_dt=record_dt,
                            state=state)
    if model == "reduced":
        from ..reduced import simulate_reduced
        return simulate_reduced(params, taps, dt=dt, record=record, record_dt=record_dt,
                                state=state)
    if model == "hard_ball":
        if dt is not None:
            raise ValueError(f"dt = {dt!r}: the hard ball is event-driven and takes no step")
        from ..hard_ball import simulate_hard_ball
        return simulate_hard_ball(params, taps, gravity="g/N", record=record,
                                  record_dt=record_dt, state=state)
    raise ValueError(f"model = {model!r} is not a simulated model; one of {SIMULATED}")


def simulate_after(model: str, params: ColumnParams, taps: int, *, transient=0, state=None,
                   dt=None, **record):
    """``simulate`` for ``taps`` taps after ``transient`` unrecorded ones."""
    if transient:
        state = simulate(model, params, transient, state=state, dt=dt).final_state
    return simulate(model, params, taps, state=state, dt=dt, **record)


def rest_height(model: str, params: ColumnParams) -> float:
    """Mass-centre height (m) at rest on the floor at a tap start.

    DEM and reduced model: the static equilibrium's mean centre (eq. 9/11) on the loading branch,
    ``alpha_0 = N m g/K1``, ``alpha_i = (N - i) m g/K1``.  Hard ball (gravity ``g/N``):
    ``N r`` (its ``ybar`` is ``N`` times the centre height).  The map: ``r`` (the ball's centre).
    """
    if model == "hard_ball":
        return params.N * params.r
    if model == "map":
        return params.r
    N, w = params.N, params.m * params.g / params.K1
    overlaps = w * np.arange(N, 0, -1, dtype=float)  # alpha_0 .. alpha_{N-1}
    gaps = np.concatenate(([params.r], np.full(N - 1, params.d))) - overlaps
    return float(np.mean(np.cumsum(gaps)))


def rest_flags(model: str, params: ColumnParams, tap_samples) -> np.ndarray:
    """Boolean per tap sample: at rest on the floor (see ``REST_TOL_Y``, ``REST_TOL_W``)."""
    y_rest = rest_height(model, params)
    dy = np.abs(tap_samples["ybar"] - y_rest) / params.d
    dw = np.abs(tap_samples["w"]) / math.sqrt(params.g * params.d)
    return (dy <= REST_TOL_Y) & (dw <= REST_TOL_W)


# -- states in scaled coordinates (for Benettin's two trajectories) ---------------------------
def state_coords(model: str, params: ColumnParams, state) -> np.ndarray:
    """A tap-start state as one vector: positions over ``d``, then velocities over ``sqrt(g d)``.

    DEM: the ``N`` centres and velocities.  Reduced model: ``z = N Y`` and ``dz/dt`` (the ball's
    lab height ``Y`` is what its state holds).  Hard ball: its ``ybar`` and ``w`` equivalents.
    """
    scale = _coord_scale(model, params)
    y, v = _state_yv(model, state)
    return np.concatenate((np.atleast_1d(y) * scale / params.d,
                           np.atleast_1d(v) * scale / math.sqrt(params.g * params.d)))


def state_with_coords(model: str, params: ColumnParams, state, coords) -> object:
    """``state`` with its positions and velocities replaced by ``coords`` (``state_coords``'
    layout); the contact history is kept and the forces are re-evaluated for the new positions.
    """
    scale = _coord_scale(model, params)
    n = coords.size // 2
    y = coords[:n] * params.d / scale
    v = coords[n:] * math.sqrt(params.g * params.d) / scale
    if model == "dem":
        from ..dem import dem_state
        return dem_state(params, y, v, state.k, state.a_max)
    if model == "reduced":
        from ..reduced_exact import ReducedExactState
        if isinstance(state, ReducedExactState):  # its contact mode is re-derived at each segment
            return replace(state, Y=float(y[0]), V=float(v[0]), params=dict(state.params))
        from ..dem import make_state
        from ..reduced import reduced_model
        return make_state(reduced_model(params), y, v, state.k, state.a_max)
    # Hard ball: a ball put above the floor's rest height (y0 = 0 at a tap start) is in flight.
    Y = max(float(y[0]), params.r)
    return replace(state, Y=Y, V=float(v[0]), stuck=False, params=dict(state.params))


def _coord_scale(model, params):
    return float(params.N) if model in ("reduced", "hard_ball") else 1.0


def _state_yv(model, state):
    if hasattr(state, "y"):  # DEM, or the reduced model's Verlet state
        return state.y, state.v
    return state.Y, state.V  # hard ball, or the reduced model's exact state
