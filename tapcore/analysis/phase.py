"""The phase map Lambda of eq. 16: ``tau_{n+1} = Lambda(tau_n)``.

``tau_n`` are the successive times at which the mass centre passes a fixed height *going down*
(the analogue of the ball's landings), and the phase is ``tau_n mod T`` (s).  The paper fixes
the height at the ball's radius ``r``, its rest height, where a resting or chattering ball would
cross it endlessly; so the documented equivalent here is one step above rest:

- hard ball and reduced model (``ybar = z = N Y``, ``Y`` the ball's centre): ``Y`` passing
  ``Y_rest + r/2``, i.e. ``z`` passing ``z_rest + N r/2``;
- DEM: ``ybar`` passing ``ybar_rest + r/2`` (its static equilibrium mean centre plus a quarter
  diameter: far above the settled column's elastic jitter, ~1e-4 d, and below a tap's lift,
  ~4 d at the paper's Fig. 1);
- the map: the impact phases ``theta_n / omega`` themselves (its ball lands at floor level).

``height=`` overrides the default (in metres, the same variable as ``Result.ybar``).
Crossing times are interpolated linearly between recorded samples.

A fixed point of Lambda is a phase with ``|tau_{n+1} - tau_n| mod T <= tol T``; a fixed point of
Lambda^2 that Lambda does not fix has ``|tau_{n+2} - tau_n| mod T <= tol T``.  Each is reported
once per cluster (phases within ``tol T`` of each other).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..models import Model, as_model, model_of
from . import common

#: Fixed-point tolerance as a fraction of the tap period ``T``.
TOL = 1e-3


@dataclass(frozen=True)
class PhaseMap:
    """``tau`` (s), ``phase = tau mod T`` (s), the return map ``pairs = (phase_n, phase_{n+1})``,
    the fixed points of Lambda (``fixed1``) and the 2-cycles of Lambda^2 not fixed by Lambda
    (``fixed2``, rows ``(phase_a, phase_b)``), at the crossing ``height`` (m)."""

    model: str
    tau: np.ndarray
    phase: np.ndarray
    pairs: np.ndarray
    fixed1: np.ndarray
    fixed2: np.ndarray
    T: float
    height: float
    tol: float


def default_height(m: Model) -> float:
    """The crossing height of the module docstring (m, in ``Result.ybar``'s variable)."""
    return m.rest_height() + m.ybar_scale * 0.5 * m.params.r


def downward_crossings(t, y, height) -> np.ndarray:
    """Times at which ``y(t)`` passes ``height`` going down (linear interpolation)."""
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    above = y > height
    i = np.flatnonzero(above[:-1] & ~above[1:])
    frac = (y[i] - height) / (y[i] - y[i + 1])
    return t[i] + frac * (t[i + 1] - t[i])


def phase_map(source, params=None, *, taps=50, transient=0, height=None, record_dt=None,
              tol=TOL, state=None, **options) -> PhaseMap:
    """Lambda of eq. 16 from a ``Result`` with ``t``/``ybar`` recorded, or from a model run.

    ``source`` is a ``Result``, a model name (with its ``options``) or a model value; a model is
    run at ``params`` (default ``ColumnParams()``) for ``transient`` taps and then ``taps``
    recorded taps (``record_dt`` as the model's).  The map uses its orbit from the physical
    start and ``taps`` iterates after ``transient``.
    """
    if isinstance(source, (str, Model)):
        m = as_model(source, params, **options)
        if not m.simulated:
            return _map_phase_map(m, taps, transient, tol)
        res = common.simulate_after(m, taps, transient=transient, state=state,
                                    record=("ybar",), record_dt=record_dt)
    else:
        res = source
        m = model_of(res, params)
    if res.t is None or res.ybar is None:
        raise ValueError("phase_map needs a Result with t and ybar recorded (record=('ybar',))")
    h = default_height(m) if height is None else float(height)
    tau = downward_crossings(res.t, res.ybar, h)
    return _from_times(m.name, tau, m.params.T, h, tol)


def _map_phase_map(m, n, transient, tol):
    theta, _v = m.orbit(transient + n)
    tau = theta[transient:] / m.params.omega  # already reduced mod omega T
    return _from_times("map", tau, m.params.T, float("nan"), tol)


def _from_times(model, tau, T, height, tol):
    phase = np.mod(tau, T)
    pairs = np.stack([phase[:-1], phase[1:]], axis=1) if phase.size > 1 else np.zeros((0, 2))
    fixed1 = _clusters(phase[:-1][_close(phase[1:], phase[:-1], T, tol)], T, tol)
    f1_near = lambda x: fixed1.size and np.min(_circ(x - fixed1, T)) <= tol * T
    two = _close(phase[2:], phase[:-2], T, tol) if phase.size > 2 else np.zeros(0, bool)
    cand = [(a, b) for a, b, ok in zip(phase[:-2], phase[1:-1], two) if ok and not f1_near(a)
            and _circ(b - a, T) > tol * T]
    fixed2 = _cycle_clusters(cand, T, tol)
    return PhaseMap(model, tau, phase, pairs, fixed1, fixed2, T, height, tol)


def _circ(x, T):
    """Distance on the circle of circumference ``T``."""
    x = np.mod(x, T)
    return np.minimum(x, T - x)


def _close(a, b, T, tol):
    return _circ(a - b, T) <= tol * T


def _clusters(x, T, tol) -> np.ndarray:
    """One representative (the mean) per cluster of phases within ``tol T``."""
    out = []
    for p in np.sort(x):
        if out and _circ(p - out[-1][-1], T) <= tol * T:
            out[-1].append(p)
        else:
            out.append([p])
    return np.array([np.mean(c) for c in out])


def _cycle_clusters(cand, T, tol) -> np.ndarray:
    """Distinct 2-cycles ``(a, b)`` with ``a < b`` (a cycle and its shift are the same)."""
    out = []
    for a, b in cand:
        a, b = min(a, b), max(a, b)
        if not any(_circ(a - c[0], T) <= tol * T and _circ(b - c[1], T) <= tol * T
                   for c in out):
            out.append((a, b))
    return np.array(out).reshape(-1, 2)
