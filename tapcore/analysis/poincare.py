"""The Poincare map S of eq. 15: ``(y_n, w_n)`` of the mass centre at the tap starts ``t = nT``.

Common units for every model, so that they overlay:

- ``y = (ybar - ybar_rest) / d``: height above the rest state (``Model.rest_height``) in sphere
  diameters, in ``ybar``'s variable, so the reduced model's ``z`` and the hard ball's ``N Y``
  compare with the DEM's mean centre;
- ``w = dybar/dt / sqrt(g d)``.

For the map (high-bounce approximation: the ball leaves the floor at height 0 with
``V = g v / (2 omega)``) the state at each tap start is rebuilt from the last impact before it,
``y = (V s - g s^2/2)/d``, ``w = (V - g s)/sqrt(g d)`` with ``s`` the time since that impact,
under the map's gravity: ``g`` for ``gamma_kind="gamma"``, ``g/N`` for ``"gamma_N"`` (then
multiplied by ``N`` like the reduced model's ``z``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..models import Model, as_model, model_of
from . import common


@dataclass(frozen=True)
class PoincareSection:
    """Points ``(y[n], w[n])`` at the tap starts ``k[n]`` (units in the module docstring)."""

    model: str
    k: np.ndarray
    y: np.ndarray
    w: np.ndarray
    rest: np.ndarray  # the sample is at rest (``common.rest_flags``; map: relaunch at a tap)

    @property
    def points(self) -> np.ndarray:
        return np.stack([self.y, self.w], axis=1)


def poincare(source, params=None, *, taps=100, transient=0, state=None,
             **options) -> PoincareSection:
    """S of eq. 15 from a ``Result``, or by running ``source`` (a model name with its
    ``options``, or a model value) at ``params`` for ``taps`` taps after ``transient``."""
    if isinstance(source, (str, Model)):
        m = as_model(source, params, **options)
        if not m.simulated:
            return _map_poincare(m, taps, transient)
        source = common.simulate_after(m, taps, transient=transient, state=state)
    else:
        m = model_of(source, params)
    p, ts = m.params, source.tap_samples
    y = (ts["ybar"] - m.rest_height()) / p.d
    w = ts["w"] / math.sqrt(p.g * p.d)
    return PoincareSection(m.name, ts["k"].copy(), y, w, common.rest_flags(m, ts))


def _map_poincare(m, taps, transient):
    params = m.params
    gamma, e, omega_T = m.map_args()
    scale, g = m.ybar_scale, m.gravity
    last_k = transient + taps
    n = 4 * last_k + 16
    while True:  # chatter can take many iterates per tap: grow until the last tap is passed
        U, v, kind = _map_events(gamma, e, omega_T, n)
        if U[-1] > last_k * omega_T or n > 1e8:
            break
        n *= 4
    ks = np.arange(transient + 1, last_k + 1)
    idx = np.searchsorted(U, ks * omega_T, side="left") - 1  # last event strictly before
    nxt = np.minimum(idx + 1, U.size - 1)
    rest = (kind[nxt] == 1) & np.isclose(U[nxt], ks * omega_T)
    s = (ks * omega_T - U[idx]) / params.omega
    V = g * v[idx] / (2.0 * params.omega)
    y = np.where(rest, 0.0, scale * (V * s - 0.5 * g * s * s) / params.d)
    w = np.where(rest, 0.0, scale * (V - g * s) / math.sqrt(params.g * params.d))
    return PoincareSection("map", ks, y, w, rest)


def _map_events(gamma, e, omega_T, n):
    """Unwrapped impact phases ``U`` (from the physical start at ``U = 0``), ``v`` and kinds.

    An ordinary impact advances the phase by the flight ``v``; a relaunch (kind 1) happens at the
    next tap start, a ride (kind 2) ends at this tap's end ``pi``.
    """
    from ._map_kernels import orbit_tails

    th, vv, kk = np.empty((1, n)), np.empty((1, n)), np.empty((1, n), dtype=np.int64)
    one = lambda x: np.array([float(x)])
    orbit_tails(one(0.0), one(gamma), one(gamma), one(e), one(omega_T), 0, th, vv, kk)
    theta = np.concatenate(([0.0], th[0]))
    v = np.concatenate(([gamma], vv[0]))
    kind = np.concatenate(([1], kk[0]))
    step = np.where(kind[1:] == 0, v[:-1],
                    np.where(kind[1:] == 1, omega_T - theta[:-1], np.pi - theta[:-1]))
    return np.concatenate(([0.0], np.cumsum(step))), v, kind
