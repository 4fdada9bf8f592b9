"""Lyapunov exponents: ``lyapunov(model, params, ...)``.

- The map (eqs. 13-14): both exponents per iterate from products of its Jacobian
  ``[[1, 1], [gamma W', e + gamma W']]`` with Gram-Schmidt QR re-orthonormalisation every
  iterate; ``l1 + l2 = ln e`` on orbits that never rest.
- The hard ball, the reduced model and the DEM: the largest exponent of the tap-to-tap map
  (per tap), by Benettin's method.  A reference and a perturbed trajectory are run one tap at a
  time through the models' ``state=`` continuation; their distance is measured in the scaled
  coordinates of ``Model.coords`` (positions over ``d``, velocities over ``sqrt(g d)``) and
  the perturbed state is pulled back to distance ``delta0`` after every tap.

A locked orbit (relaunched from rest, so that every tap forgets the state) has exponent
``-inf``: for the map a relaunch (zero Jacobian), for the simulated models two trajectories that
become identical.  The result then says so in ``reason``; it is never NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import checks
from ..models import as_model

#: Defaults: map iterates / simulated taps, and their transients.
N_MAP, TRANSIENT_MAP = 20000, 1000
N_SIM, TRANSIENT_SIM = 100, 20

#: Benettin's separation in the scaled coordinates (a fraction of ``d`` / ``sqrt(g d)``), per
#: model.  The exact hard ball takes an infinitesimal one.  The soft models (reduced, DEM) need
#: one above their integrator's ripple: at the default step an impact's restitution error,
#: ~(h/t_c)^2 ~ 1e-3, depends on where the contact starts within a step, so the tap map has a
#: steep numerical ripple of period ~h V (~1e-3 d).  Measured on the reduced model's period-1
#: orbit (N=1, f=10 Hz, a/d=0.16): dY'/dY ~ 700 per tap and a Benettin estimate of +5.4 per
#: tap for every delta0 <= 1e-5, against a physical -0.026.  A finite delta0 = 0.03 averages
#: over the ripple (a finite-size exponent); see the tests for its sign agreement with
#: ``classify``.
DELTA0 = {"hard_ball": 1e-7, "reduced": 0.03, "dem": 0.03}

#: Benettin renormalisations not averaged while the separation aligns (the DEM's first tap from
#: a random direction excites the column's internal modes: ~ +5 at Fig. 1, then ~ -0.3 per tap).
ALIGN = 1


@dataclass(frozen=True)
class LyapunovResult:
    """Exponents (largest first) and the running estimate of each after every iterate/tap.

    ``per`` is ``"iterate"`` (map) or ``"tap"``; ``running[k]`` is the estimate after ``k + 1``.
    ``locked`` orbits have ``-inf`` exponents and a ``reason``.  ``drift`` is the change of the
    largest running estimate over the second half of the run, a convergence measure.
    """

    model: str
    exponents: tuple
    running: np.ndarray
    per: str
    locked: bool
    reason: str

    @property
    def largest(self) -> float:
        return self.exponents[0]

    @property
    def drift(self) -> float:
        r = self.running[:, 0] if self.running.ndim == 2 else self.running
        if self.locked:
            return 0.0
        return float(abs(r[-1] - r[len(r) // 2]))


def lyapunov(model, params=None, *, n=None, transient=None, gamma=None, theta0=0.0, v0=None,
             state=None, delta0=None, seed=0, **options) -> LyapunovResult:
    """Lyapunov exponent(s) of ``model`` (a name with its ``options``, or a model value) at
    ``params`` (see the module docstring).

    The map: ``n`` iterates after ``transient`` from ``(theta0, v0)`` (``v0=None``: the physical
    start ``(0, gamma)``); ``gamma`` overrides ``params.gamma``/``gamma_N`` (``gamma_kind``).
    Simulated models: ``n`` taps after ``transient`` taps from ``state`` (``None``: at rest),
    separation ``delta0`` (default ``DELTA0[model]``) in a random direction (``seed``).
    """
    m = as_model(model, params, **options)
    if not m.simulated:
        return map_lyapunov(*m.map_args(gamma), N_MAP if n is None else n,
                            TRANSIENT_MAP if transient is None else transient, theta0, v0)
    return benettin(m, n=N_SIM if n is None else n,
                    transient=TRANSIENT_SIM if transient is None else transient, state=state,
                    delta0=delta0, seed=seed)


def map_lyapunov(gamma, e, omega_T, n=N_MAP, transient=TRANSIENT_MAP, theta0=0.0, v0=None):
    """Both exponents of the impact map with their running estimates (``running`` is ``(n, 2)``)."""
    from ._map_kernels import lyapunov_running

    n, transient = checks.integer("n", n, 1), checks.integer("transient", transient, 0)
    if not (gamma >= 0 and 0 < e <= 1 and omega_T >= math.pi * (1 - 1e-12)):  # tau_r = 0 rounds
        raise ValueError(f"(gamma, e, omega_T) = ({gamma}, {e}, {omega_T}) outside "
                         "gamma >= 0, e in (0, 1], omega_T >= pi")
    v0 = gamma if v0 is None else v0
    running = np.empty((n, 2))
    k = lyapunov_running(float(theta0), float(v0), float(gamma), float(e), float(omega_T),
                         transient, running)
    if k >= 0:
        reason = (f"locked: the orbit relaunches from rest at iterate {transient + k + 1} "
                  "(zero Jacobian), so both exponents are -inf")
        return LyapunovResult("map", (-math.inf, -math.inf), running, "iterate", True, reason)
    return LyapunovResult("map", (float(running[-1, 0]), float(running[-1, 1])), running,
                          "iterate", False, "")


def benettin(model, params=None, n=N_SIM, transient=TRANSIENT_SIM, state=None, delta0=None,
             seed=0, align=ALIGN, **options) -> LyapunovResult:
    """Largest exponent of the tap-to-tap map of a simulated model, per tap (Benettin).

    ``model`` is a name with its ``options`` or a model value.  The first ``align``
    renormalisations turn the random initial separation towards the most unstable direction
    and are not averaged; ``running`` covers the ``n`` taps after them.
    """
    m = as_model(model, params, **options)
    if m.name not in DELTA0:
        raise ValueError(f"model = {m.name!r}: Benettin is for {tuple(DELTA0)}")
    delta0 = DELTA0[m.name] if delta0 is None else delta0
    n, transient = checks.integer("n", n, 1), checks.integer("transient", transient, 0)
    align = checks.integer("align", align, 0)
    if not (0 < delta0 <= 1.0):
        raise ValueError(f"delta0 = {delta0!r} is outside the allowed range (0, 1]")
    ref = m.simulate(max(transient, 1), state=state).final_state
    x_ref = m.coords(ref)
    u = np.random.default_rng(seed).standard_normal(x_ref.size)
    pert = m.with_coords(ref, x_ref + delta0 * u / np.linalg.norm(u))
    logs = np.empty(align + n)
    for k in range(align + n):
        ref, pert, dist = _tap_pair(m, ref, pert, delta0)
        if dist == 0.0:
            return _locked(m.name, logs[align:k], n, k)
        logs[k] = math.log(dist / delta0)
    running = np.cumsum(logs[align:]) / np.arange(1, n + 1)
    return LyapunovResult(m.name, (float(running[-1]),), running, "tap", False, "")


def _tap_pair(m, ref, pert, delta0):
    """Advance both trajectories one tap; return them (the perturbed one pulled back to
    ``delta0``) and their distance before the pull-back."""
    ref = m.simulate(1, state=ref).final_state
    pert = m.simulate(1, state=pert).final_state
    x_ref = m.coords(ref)
    dx = m.coords(pert) - x_ref
    dist = float(np.linalg.norm(dx))
    if dist > 0.0:
        pert = m.with_coords(pert, x_ref + dx * (delta0 / dist))
    return ref, pert, dist


def _locked(model, logs, n, k):
    running = np.full(n, -np.inf)
    running[:logs.size] = np.cumsum(logs) / np.arange(1, logs.size + 1)
    reason = (f"locked: the perturbed and reference trajectories coincide after tap {k + 1} "
              "(the orbit comes to rest and is relaunched), so the exponent is -inf")
    return LyapunovResult(model, (-math.inf,), running, "tap", True, reason)
