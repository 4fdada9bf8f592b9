"""Lyapunov exponents: ``lyapunov(model, params, ...)``.

- The map (eqs. 13-14): both exponents per iterate from products of its Jacobian
  ``[[1, 1], [gamma W', e + gamma W']]`` with Gram-Schmidt QR re-orthonormalisation every
  iterate; ``l1 + l2 = ln e`` on orbits that never rest.
- The hard ball, the reduced model and the DEM: the largest exponent of the tap-to-tap map
  (per tap), by Benettin's method.  A reference and a perturbed trajectory are run one tap at a
  time through the models' ``state=`` continuation; their distance is measured in the scaled
  coordinates of ``Model.coords`` (positions over ``d``, velocities over ``sqrt(g d)``) and
  the perturbed state is pulled back to distance ``delta0`` after every tap.  The DEM on its
  exact integrator can pull it back ``pieces`` times a tap instead (``benettin``): a pull-back
  once a tap measures at most ``ln(size/delta0)`` per tap, below the column's infinitesimal
  exponents at N = 20.

- The DEM with ``method="tangent"``: the tap map's exponents from its tangent dynamics, which
  the exact integrator (``tapcore.dem_exact``) propagates with the closed forms between events
  (law A's force is continuous, so no event jumps; ``a_max`` set at a turn takes the overlap's
  perturbation).  The map's state is the positions, the velocities and each contact's
  ``a_max``, scaled as ``Model.coords`` (``a_max`` over ``d``); ``k`` vectors are propagated a
  tap at a time and re-orthonormalised by QR, the logs of ``R``'s diagonal giving the ``k``
  largest exponents (the spectrum, up to ``3 N``, for ``N <= MAX_SPECTRUM_N``).  No separation
  and no step, so no ripple.  It is the infinitesimal exponent, which Benettin's with 100
  ``pieces`` a tap reproduces at N = 20 (to 1.5% at separations 1e-9 and 1e-7, 7% at 1e-4, along
  the same orbit): where the column lands in a cascade of collisions (thousands a tap at
  N = 20) it is far above the finite-size exponent at ``DELTA0``, and positive even where the tap
  samples rest, within a set of tap states smaller than ``DELTA0`` (docs/physics.md, "The exact
  integrators").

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

#: The methods of the simulated models' exponents.
METHODS = ("benettin", "tangent")

#: The longest column whose whole spectrum (``k > 1``) the tangent method computes.
MAX_SPECTRUM_N = 40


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
             state=None, delta0=None, seed=0, method="benettin", k=1, pieces=1,
             **options) -> LyapunovResult:
    """Lyapunov exponent(s) of ``model`` (a name with its ``options``, or a model value) at
    ``params`` (see the module docstring).

    The map: ``n`` iterates after ``transient`` from ``(theta0, v0)`` (``v0=None``: the physical
    start ``(0, gamma)``); ``gamma`` overrides ``params.gamma``/``gamma_N`` (``gamma_kind``).
    Simulated models: ``n`` taps after ``transient`` taps from ``state`` (``None``: at rest);
    ``method="benettin"`` with separation ``delta0`` (default ``DELTA0[model]``) in a random
    direction (``seed``), pulled back ``pieces`` times a tap (``benettin``), or for the DEM
    ``method="tangent"``, the ``k`` largest exponents (``tangent``).
    """
    m = as_model(model, params, **options)
    checks.choice("method", method, METHODS)
    if not m.simulated:
        return map_lyapunov(*m.map_args(gamma), N_MAP if n is None else n,
                            TRANSIENT_MAP if transient is None else transient, theta0, v0)
    n = N_SIM if n is None else n
    transient = TRANSIENT_SIM if transient is None else transient
    seed = checks.integer("seed", seed, 0)
    if method == "tangent":
        return tangent(m, n=n, transient=transient, state=state, k=k, seed=seed, pieces=pieces)
    return benettin(m, n=n, transient=transient, state=state, delta0=delta0, seed=seed,
                    pieces=pieces)


def map_lyapunov(gamma, e, omega_T, n=N_MAP, transient=TRANSIENT_MAP, theta0=0.0, v0=None):
    """Both exponents of the impact map with their running estimates (``running`` is ``(n, 2)``)."""
    from ..impact_map import _prepare
    from ._map_kernels import lyapunov_running

    n, transient = checks.integer("n", n, 1), checks.integer("transient", transient, 0)
    if v0 is None:  # the physical start (0, gamma), here from any theta0
        v0 = checks.number("gamma", gamma, 0)
    g, e, omega_T, theta0, v0 = (float(x[0]) for x in
                                 _prepare(gamma, e, omega_T, theta0, v0)[:5])
    running = np.empty((n, 2))
    k = lyapunov_running(theta0, v0, g, e, omega_T, transient, running)
    if k >= 0:
        reason = (f"locked: the orbit relaunches from rest at iterate {transient + k + 1} "
                  "(zero Jacobian), so both exponents are -inf")
        return LyapunovResult("map", (-math.inf, -math.inf), running, "iterate", True, reason)
    return LyapunovResult("map", (float(running[-1, 0]), float(running[-1, 1])), running,
                          "iterate", False, "")


def benettin(model, params=None, n=N_SIM, transient=TRANSIENT_SIM, state=None, delta0=None,
             seed=0, align=ALIGN, pieces=1, **options) -> LyapunovResult:
    """Largest exponent of the tap-to-tap map of a simulated model, per tap (Benettin).

    ``model`` is a name with its ``options`` or a model value.  The first ``align`` taps'
    renormalisations turn the random initial separation towards the most unstable direction
    and are not averaged; ``running`` covers the ``n`` taps after them.

    ``pieces > 1`` (the DEM, exact integrator): the separation is pulled back ``pieces`` times a
    tap (``ExactTrajectory``), in the tangent's ``3 N`` coordinates (with ``a_max``), and a tap's
    log growth is the sum over its pieces.  Pulled back once a tap, a separation can grow by at
    most its distance to the attractor's size, ``ln(size/delta0)`` (~20 at ``delta0 = 1e-9``),
    which the column's exponents (30-140 per tap at N = 20) exceed; a piece grows by their
    ``1/pieces``.
    """
    m = as_model(model, params, **options)
    if m.name not in DELTA0:
        raise ValueError(f"model = {m.name!r}: Benettin is for {tuple(DELTA0)}")
    delta0 = DELTA0[m.name] if delta0 is None else delta0
    n, transient = checks.integer("n", n, 1), checks.integer("transient", transient, 0)
    align = checks.integer("align", align, 0)
    pieces = checks.integer("pieces", pieces, 1)
    delta0 = checks.number("delta0", delta0, 0, 1, lo_open=True)
    if pieces > 1:
        m = _exact_dem(m, "pieces > 1")
    ref = m.simulate(max(transient, 1), state=state).final_state
    if pieces > 1:
        return _benettin_pieces(m, ref, n, align, delta0, seed, pieces)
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


def _benettin_pieces(m, ref, n, align, delta0, seed, pieces):
    from ..dem_exact import ExactTrajectory

    a, b = ExactTrajectory(m.params, ref, pieces), ExactTrajectory(m.params, ref, pieces)
    u = np.random.default_rng(seed).standard_normal(a.state.size)
    b.state = a.state + delta0 * u / np.linalg.norm(u)
    logs = np.zeros(align + n)
    for k in range(align + n):
        for j in range(len(a.pieces)):
            a.advance(j)
            b.advance(j)
            x = a.state
            dx = b.state - x
            dist = float(np.linalg.norm(dx))
            if dist == 0.0:
                return _locked(m.name, logs[align:k], n, k)
            logs[k] += math.log(dist / delta0)
            b.state = x + dx * (delta0 / dist)
    running = np.cumsum(logs[align:]) / np.arange(1, n + 1)
    return LyapunovResult(m.name, (float(running[-1]),), running, "tap", False, "")


def _exact_dem(m, what):
    """``m``, a DEM model, on its exact integrator (``ValueError`` for another model or
    Verlet)."""
    if m.name != "dem":
        raise ValueError(f"{what} is for model 'dem', not {m.name!r}")
    if m.options["integrator"] == "verlet":
        raise ValueError(f"{what} needs the exact integrator (integrator = 'exact' or "
                         "'auto'), not Verlet's steps")
    return m.with_options(integrator="exact")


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
    """The result of an orbit whose every perturbation vanished at tap ``k``; ``logs`` are the
    taps' logs before it, ``(taps,)`` or ``(taps, width)`` for ``width`` exponents."""
    logs = logs[:, None] if logs.ndim == 1 else logs
    running = np.full((n, logs.shape[1]), -np.inf)
    running[:len(logs)] = np.cumsum(logs, axis=0) / np.arange(1, len(logs) + 1)[:, None]
    reason = (f"locked: the perturbed and reference trajectories coincide after tap {k + 1} "
              "(the orbit comes to rest and is relaunched), so the exponent is -inf")
    return LyapunovResult(model, (-math.inf,) * logs.shape[1],
                          running[:, 0] if logs.shape[1] == 1 else running, "tap", True, reason)


def tangent(model, params=None, n=N_SIM, transient=TRANSIENT_SIM, state=None, k=1, seed=0,
            align=ALIGN, pieces=1, **options) -> LyapunovResult:
    """The ``k`` largest exponents per tap of the DEM's tap map from its tangent dynamics
    (module docstring), after ``transient`` taps from ``state``; ``running`` is ``(n, k)``
    (``(n,)`` for ``k = 1``).  The first ``align`` taps turn the random vectors (``seed``)
    towards the most unstable directions and are not averaged.  The DEM runs with its exact
    integrator (``integrator`` ``"auto"`` or ``"exact"``; ``"verlet"`` has no tangent).

    ``pieces > 1`` runs the taps in pieces as ``benettin(..., pieces=pieces)`` does: the same
    orbit, to round-off, as Benettin's from the same state and ``seed`` (a chaotic orbit run
    otherwise parts from it within taps, and short averages along two orbits differ)."""
    m = _exact_dem(as_model(model, params, **options), "method = 'tangent'")
    p = m.params
    dim = 3 * p.N
    n, transient = checks.integer("n", n, 1), checks.integer("transient", transient, 0)
    align = checks.integer("align", align, 0)
    k = checks.integer("k", k, 1)
    if k > dim:
        raise ValueError(f"k = {k} exceeds the dimension 3 N = {dim} of the tap map's state")
    if k > 1 and p.N > MAX_SPECTRUM_N:
        raise ValueError(f"k = {k}: the spectrum is computed for N <= {MAX_SPECTRUM_N} "
                         f"(N = {p.N}); use k = 1 for the largest exponent")
    pieces = checks.integer("pieces", pieces, 1)
    ref = m.simulate(transient, state=state).final_state if transient or state is None \
        else state
    q, _ = np.linalg.qr(np.random.default_rng(seed).standard_normal((dim, k)))
    step = _tangent_step(p, ref, pieces, q)
    logs = np.empty((align + n, k))
    for tap in range(align + n):
        q, r = np.linalg.qr(step(q))
        diag = np.abs(np.diag(r))
        if not np.any(diag > 0.0):
            return _locked("dem", logs[align:tap], n, tap)
        with np.errstate(divide="ignore"):  # a direction the tap map collapses: -inf
            logs[tap] = np.log(diag)
        q = q * np.where(np.diag(r) < 0.0, -1.0, 1.0)  # keep each vector's orientation
    running = np.cumsum(logs[align:], axis=0) / np.arange(1, n + 1)[:, None]
    order = np.argsort(-running[-1])
    running = running[:, order]
    return LyapunovResult("dem", tuple(float(x) for x in running[-1]),
                          running[:, 0] if k == 1 else running, "tap", False, "")


def _tangent_step(p, ref, pieces, q):
    """``step(q)``: the tangent vectors ``q`` (scaled as ``ExactTrajectory.state``) a tap on."""
    from ..dem_exact import ExactTrajectory

    run = ExactTrajectory(p, ref, pieces, vectors=q)

    def step(q):
        run.vectors = q
        run.advance_tap()
        return run.vectors
    return step
