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

import math
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from .options import CLOSURES
from .params import ColumnParams

#: The calibrating DEM tap of ``e_land`` (with the column's own properties).
CALIBRATION = {"a_over_d": 0.6, "f": 12.0, "tau_r": 0.4}

#: Bounds of the landing restitution searched by the calibration.
E_LAND_RANGE = (0.02, 0.95)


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


def check_closure(closure) -> str:
    if closure not in CLOSURES:
        raise ValueError(f"closure = {closure!r} is not one of {CLOSURES}")
    return closure


def ball(params: ColumnParams, closure: str = "paper") -> Ball:
    """The ``Ball`` of ``closure`` for ``params`` (see the module docstring)."""
    check_closure(closure)
    from .dem import equilibrium

    N, m, g = params.N, params.m, params.g
    ybar_eq = float(equilibrium(params)[0].mean())
    if closure == "paper":
        return Ball("paper", N * N * m, g / N, params.K1, params.e_f, params.e_f, float(N), 0.0,
                    ybar_eq / N, params.gamma_N)
    if closure == "block":
        e_kick, e_land = params.e_f, params.e_f
    else:
        e_kick, e_land = column_restitution(params), landing_restitution(params)
    return _block_ball(params, closure, e_kick, e_land, ybar_eq)


def _block_ball(params, closure, e_kick, e_land, ybar_eq) -> Ball:
    """The block closure's ball: mass ``N m`` under ``g`` on sphere 1's floor spring ``K1``,
    resting at its own equilibrium, which ``offset`` maps onto the DEM's mass centre."""
    M = params.N * params.m
    Y0 = params.r - M * params.g / _rest_stiffness(params, params.K1, e_kick)
    gamma = 2.0 * params.a * params.omega**2 * (1.0 + e_land) / params.g
    return Ball(closure, M, params.g, params.K1, e_kick, e_land, 1.0, ybar_eq - Y0, Y0, gamma)


def _rest_stiffness(params, k, e) -> float:
    """Law A rests on its loading line ``k``; law B on ``kappa = k/(1 + eps)`` (as the DEM)."""
    if params.contact_law == "walton-braun":
        return k
    return k / (1.0 + (1.0 - e * e) / (1.0 + e * e))


def _column_key(params: ColumnParams) -> tuple:
    return (params.N, params.d, params.rho, params.K1, params.e_p, params.e_f, params.g,
            params.contact_law, params.penalty)


def column_restitution(params: ColumnParams) -> float:
    """Restitution of the compact column as a whole: the DEM's ``N`` spheres, touching with no
    overlap, all at ``-v`` onto a still floor with no gravity; ``e_kick = V_out/v`` once the floor
    contact has ended.  Every law here is piecewise linear, so this does not depend on ``v``."""
    return _column_restitution(*_column_key(params))


@lru_cache(maxsize=64)
def _column_restitution(N, d, rho, K1, e_p, e_f, g, law, penalty) -> float:
    from .dem import dem_state, simulate_dem

    p = ColumnParams(N=N, d=d, rho=rho, K1=K1, e_p=e_p, e_f=e_f, g=g * 1e-9, a_over_d=0.0,
                     f=1e3, contact_law=law, penalty=penalty)
    p.tau_r = 4.0 * N * math.sqrt(p.m / K1)  # twice the wave's round trip
    v = math.sqrt(g * d)
    gap = 1e-9 * d
    y = p.r + gap + p.d * np.arange(N)
    res = simulate_dem(p, 1, record=(), state=dem_state(p, y, np.full(N, -v), 0, np.zeros(N)))
    y_end = res.final_state.y
    if res.floor_impacts.size == 0 or y_end[0] - p.r <= 0.0:
        raise RuntimeError(f"column_restitution: the column of N = {N} is still on the floor "
                           f"after {p.T:.3g} s")
    return float(res.tap_samples["w"][-1] / v)


def landing_restitution(params: ColumnParams) -> float:
    """The landing restitution ``e_land`` that makes the ``"column"`` ball's ``ybar(t)`` closest
    (least squares over the tap) to the DEM's on one tap at ``CALIBRATION`` with this column."""
    return _landing_restitution(*_column_key(params))


@lru_cache(maxsize=64)
def _landing_restitution(N, d, rho, K1, e_p, e_f, g, law, penalty) -> float:
    from .dem import simulate_dem

    p = ColumnParams(N=N, d=d, rho=rho, K1=K1, e_p=e_p, e_f=e_f, g=g, contact_law=law,
                     penalty=penalty, **CALIBRATION)
    dem = simulate_dem(p, 1, record=("ybar",), record_dt=_record_dt(p))
    ybar_eq = float(dem.ybar[0])
    e_kick = column_restitution(p)

    def misfit(e_land):
        b = _block_ball(p, "column", e_kick, e_land, ybar_eq)
        z = _ball_run(p, b, dem.t)
        return float(np.sqrt(np.mean((z - dem.ybar) ** 2)) / p.d)

    return _golden(misfit, *E_LAND_RANGE)


def _record_dt(p: ColumnParams) -> float:
    return p.T / 2000.0


def _ball_run(p: ColumnParams, b: Ball, t: np.ndarray) -> np.ndarray:
    from .reduced_exact import simulate_reduced_exact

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


def with_restitutions(b: Ball, e_kick: float, e_land: float) -> Ball:
    """``b`` with other restitutions (for studies of the closure; the map parameter follows)."""
    gamma = b.gamma * (1.0 + e_land) / (1.0 + b.e_land)
    return replace(b, e_kick=e_kick, e_land=e_land, gamma=gamma)


__all__ = ["CALIBRATION", "CLOSURES", "Ball", "ball", "check_closure", "column_restitution",
       "landing_restitution", "with_restitutions"]
