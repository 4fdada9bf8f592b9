"""The column closure's two restitutions, measured on the DEM (``tapcore.closures``).

- ``column_restitution``: ``e_kick``, the compact column's restitution as a whole, from one
  collision of the DEM's column with a still floor (no gravity, no tap).
- ``landing_restitution``: ``e_land``, calibrated on one DEM tap at ``CALIBRATION``, a drive that
  is none of the paper's figures and not on the shipped atlas.

Both depend on the column (``N``, ``d``, ``rho``, ``K1``, ``e_p``, ``e_f``, ``g``, the law, the
penalty), never on the drive, and are computed once per column.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from .balls import Ball, block_ball
from .dem import dem_state, simulate_dem
from .errors import SimulationError
from .params import ColumnParams
from .reduced_exact import simulate_reduced_exact

#: The calibrating DEM tap of ``e_land`` (with the column's own properties).
CALIBRATION = {"a_over_d": 0.6, "f": 12.0, "tau_r": 0.4}

#: Bounds of the landing restitution searched by the calibration.
E_LAND_RANGE = (0.02, 0.95)


def _column_key(params: ColumnParams) -> tuple:
    return (params.N, params.d, params.rho, params.K1, params.e_p, params.e_f, params.g,
            params.contact_law, params.penalty)


def column_restitution(params: ColumnParams) -> float:
    """Restitution of the compact column as a whole: the DEM's ``N`` spheres, touching with no
    overlap, all at ``-v`` onto a still floor with no gravity; ``e_kick = V_out/v`` once the floor
    contact has ended.  Every law here is piecewise linear, so this does not depend on ``v``."""
    return _column_restitution(*_column_key(params))


#: Windows tried for the column's rebound, in wave round trips ``2 N sqrt(m/K1)``: at small ``e``
#: sphere 1 clears its residual overlap slowly (``e = 0.05``, N = 20: after about 30).
REBOUND_WINDOWS = (2, 8, 32)


@lru_cache(maxsize=64)
def _column_restitution(N, d, rho, K1, e_p, e_f, g, law, penalty) -> float:
    p = ColumnParams(N=N, d=d, rho=rho, K1=K1, e_p=e_p, e_f=e_f, g=g * 1e-9, a_over_d=0.0,
                     f=1e3, contact_law=law, penalty=penalty)
    v = math.sqrt(g * d)
    y = p.r + 1e-9 * d + p.d * np.arange(N)
    for trips in REBOUND_WINDOWS:
        p.tau_r = trips * 2.0 * N * math.sqrt(p.m / K1)
        res = simulate_dem(p, 1, record=(),
                           state=dem_state(p, y, np.full(N, -v), 0, np.zeros(N)))
        if res.floor_impacts.size and res.final_state.y[0] - p.r > 0.0:
            return float(res.tap_samples["w"][-1] / v)
    raise SimulationError(f"the column closure's e_kick: the compact column of N = {N} "
                          f"(e_p = {e_p:g}, e_f = {e_f:g}) is still on the floor {p.T:.3g} s "
                          f"after its impact ({REBOUND_WINDOWS[-1]} wave round trips)")


#: The landing restitutions computed in this process, by column (``_column_key``).
_LANDING: dict[tuple, float] = {}


def landing_restitution(params: ColumnParams) -> float:
    """The landing restitution ``e_land`` that makes the ``"column"`` ball's ``ybar(t)`` closest
    (least squares over the tap) to the DEM's on one tap at ``CALIBRATION`` with this column."""
    key = _column_key(params)
    if key not in _LANDING:
        _LANDING[key] = _landing_restitution(*key)
    return _LANDING[key]


def calibrated(params: ColumnParams) -> bool:
    """Whether this process has the column's restitutions: then ``closures.ball(params,
    "column")`` runs no DEM."""
    return _column_key(params) in _LANDING


def _landing_restitution(N, d, rho, K1, e_p, e_f, g, law, penalty) -> float:
    try:
        p = ColumnParams(N=N, d=d, rho=rho, K1=K1, e_p=e_p, e_f=e_f, g=g, contact_law=law,
                         penalty=penalty, **CALIBRATION)
    except ValueError as err:
        raise ValueError(f"the column closure calibrates on one DEM tap at {CALIBRATION}, and "
                         f"this column cannot run it: {err}") from None
    dem = simulate_dem(p, 1, record=("ybar",), record_dt=_record_dt(p))
    ybar_eq = float(dem.ybar[0])
    e_kick = column_restitution(p)

    def misfit(e_land):
        b = block_ball(p, "column", e_kick, e_land, ybar_eq)
        z = _ball_run(p, b, dem.t)
        return float(np.sqrt(np.mean((z - dem.ybar) ** 2)) / p.d)

    return _golden(misfit, *E_LAND_RANGE)


def _record_dt(p: ColumnParams) -> float:
    return p.T / 2000.0


def _ball_run(p: ColumnParams, b: Ball, t: np.ndarray) -> np.ndarray:
    run = simulate_reduced_exact(p, 1, record=("ybar",), record_dt=_record_dt(p) / 4, closure=b)
    return np.interp(t, run.t, run.ybar)


def _golden(fn, lo, hi, tol=1e-4) -> float:
    """Minimum of ``fn`` on ``[lo, hi]`` by golden-section search, after a coarse scan that
    picks the bracket (the misfit need not be unimodal over the whole range)."""
    xs = np.linspace(lo, hi, 24)
    fs = [fn(x) for x in xs]
    i = int(np.argmin(fs))
    a, b = xs[max(i - 1, 0)], xs[min(i + 1, xs.size - 1)]
    r = (math.sqrt(5.0) - 1.0) / 2.0
    c, d = b - r * (b - a), a + r * (b - a)
    fc, fd = fn(c), fn(d)
    while b - a > tol:
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - r * (b - a)
            fc = fn(c)
        else:
            a, c, fc = c, d, fd
            d = a + r * (b - a)
            fd = fn(d)
    return float(0.5 * (a + b))


__all__ = ["CALIBRATION", "column_restitution", "landing_restitution"]
