"""The discrete element model of the tapped column, eqs. 1-7.

``N`` spheres on a floor moving as eq. 1, forces from law A (Walton-Braun) or law B (bilinear,
eqs. 3-4) with the penalty F (see ``tapcore.contact``), integrated by velocity Verlet.

Choices (``docs/physics.md``, "Contact law A", "Contact law B", "The penalty F", "Time step and
presets"):

- Velocity Verlet, kick-drift-kick, second order.  Law B's approach/separate sign, and the
  penalty's "approaching", come from the overlap change over the step, i.e. the half-step relative
  velocity.
- Steps never cross the floor's velocity jumps: tap ``k`` is a pulse segment ``[kT, kT + pi/omega]``
  of ``n1 = ceil((pi/omega)/dt)`` equal steps and a rest segment ``[kT + pi/omega, (k+1)T]`` of
  ``n2 = ceil(tau_r/dt)`` equal steps (none when ``tau_r = 0``).  Times are ``kT + offset + j h``,
  never accumulated, so tap samples fall on step boundaries and a run continued from
  ``final_state`` equals one long run bit for bit.  ``stats["dt"]`` is the largest step used.
- One numba kernel (``_advance``) integrates a bounded chunk of one segment in place; Python loops
  over taps, segments and chunks, flushes the floor-impact buffer when it fills and checks for
  NaN after every chunk.  Nothing per step is stored.
- Start (the paper's linear solve): ``a_0 = N m g / k``, ``a_i = (N - i) m g / k`` with ``k = K1``
  (law A, on its loading branch: ``a_max = a``) or ``kappa`` (law B), velocities zero.
- Energy balance: ``E = sum(m v^2/2 + m g y) + recoverable elastic energy``, ``D`` the energy
  dissipated by the laws and the penalty (accumulated step by step), ``W`` the floor's work
  ``int F_floor v0 dt`` (trapezoid on step boundaries); ``residual = E(t) - E(0) + D - W``.
  Measured (tests/test_dem.py): second order in ``dt`` for law A, forced or not; first order for
  law B, whose force jumps at every turning point, so long law-B columns need a smaller ``dt``
  than ``dt_default`` (N = 200, one tap at ``dt_default`` = 0.02 ``dt_stable``, shortened by
  ``EPS_REF/eps`` for law B: residual 1e-2 of the floor work at e = 0.95, 5e-2 at e = 0.8).
- Law B's zero-velocity dead band is ``DEAD_BAND sqrt(g d)`` (see ``tapcore.contact``).

A kernel module over 400 lines: the numba kernel (``_advance`` and its helpers) and the Python
that drives it (the parameter vector, the state, the chunked loop over segments) share one
layout of the kernel's vectors, which must change together; the driving that every model shares
is ``tapcore.driver``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np
from numba import njit

from . import config
from .contact import (
    LAW_BILINEAR,
    LAW_WB,
    PASSED_THROUGH,
    PENALTY_OMEGA_H,
    bilinear,
    elastic_energy,
    penalty,
    walton_braun,
)
from .driver import (
    TapState,
    check_dt,
    check_state,
    default_record_dt,
    energy_stats,
    floor_impacts,
    iterate,
    simulate,
    tap_samples,
)
from .driver import result as driver_result
from .errors import SimulationError
from .floor import step_floor, tap_segments
from .params import ColumnParams
from .result import Result

#: Law B's zero-velocity dead band, as a fraction of ``sqrt(g d)`` (~3e-10 m/s at the defaults:
#: a thousand times the rounding noise of a resting column, 1e-9 of a typical impact speed).
DEAD_BAND = 1e-9

#: Sphere-steps per kernel call: ~30 ms of work, the granularity of NaN checks and cancellation.
CHUNK_SPHERE_STEPS = 5_000_000

#: Floor impacts buffered inside the kernel before Python flushes them.
IMPACT_BUFFER = 1024

__all__ = [
    "DEMState",
    "VerletColumn",
    "default_record_dt",
    "dem_column",
    "dem_state",
    "equilibrium",
    "iter_dem",
    "iterate_column",
    "make_state",
    "simulate_column",
    "simulate_dem",
    "verlet_column",
]

# Layout of the parameter vector P handed to the kernel.
_M, _G, _R, _D, _K1, _K2F, _K2P, _KAPF, _EPSF, _KAPP, _EPSP, _A, _OMEGA, _SP, _VDB = range(15)
# Layout of the scalar accumulators sc.
(_SC_FFLOOR, _SC_DISS, _SC_WORK, _SC_WABS, _SC_MAXA,
 _SC_E0, _SC_D0, _SC_W0, _SC_RESMAX) = range(9)
_NSC = 9


# ----------------------------------------------------------------------------- numba kernels
@njit(cache=True, nogil=True)
def _energy(y, v, a_max, y0, P, law):
    """Kinetic + gravitational + recoverable elastic energy of the column."""
    N = y.shape[0]
    m, g, r, d = P[_M], P[_G], P[_R], P[_D]
    E = 0.0
    for i in range(N):
        E += m * (0.5 * v[i] * v[i] + g * y[i])
    E += elastic_energy(r - (y[0] - y0), a_max[0], law, P[_K1], P[_K2F], P[_KAPF], P[_EPSF])
    for i in range(N - 1):
        E += elastic_energy(d - (y[i + 1] - y[i]), a_max[i + 1], law, P[_K1], P[_K2P],
                            P[_KAPP], P[_EPSP])
    return E


@njit(cache=True, nogil=True)
def _static_accelerations(y, a_max, y0, P, law, acc):
    """Accelerations at zero relative velocities (no penalty); returns the floor force."""
    N = y.shape[0]
    m, g, r, d, K1 = P[_M], P[_G], P[_R], P[_D], P[_K1]
    f_floor = _static_force(r - (y[0] - y0), a_max[0], law, K1, P[_K2F], P[_KAPF])
    fb = f_floor
    for i in range(1, N):
        F = _static_force(d - (y[i] - y[i - 1]), a_max[i], law, K1, P[_K2P], P[_KAPP])
        acc[i - 1] = (fb - F) / m - g
        fb = F
    acc[N - 1] = fb / m - g
    return f_floor


@njit(cache=True, nogil=True)
def _static_force(a, a_max, law, K1, K2, kappa):
    if law == LAW_WB:
        return walton_braun(a, max(a_max, a), K1, K2)[0]
    return kappa * a if a > 0.0 else 0.0


@njit(cache=True, nogil=True)
def _mean(y):
    """``ybar`` (one summation order for samples and tap samples alike)."""
    s = 0.0
    for i in range(y.shape[0]):
        s += y[i]
    return s / y.shape[0]


@njit(cache=True, nogil=True, inline="always")
def _contact(a, a_old, a_max, law, K1, K2, kappa, eps, band, L, s_p, k_branch, m_eff, h, pen):
    """One contact's force: the law, then the penalty beyond its onset ``s_p L``.

    Returns ``(F, a_max, dD, status, omega_loc h)``; ``a - a_old`` gives the approach sign.
    """
    if law == LAW_WB:
        F, a_max, dD = walton_braun(a, a_max, K1, K2)
    else:
        F, dD = bilinear(a, a_old, a - a_old, band, kappa, eps)
    if a > s_p * L:
        F, dP, st, wh = penalty(F, a, a - a_old, band, L, s_p, k_branch, m_eff, h, pen)
        return F, a_max, dD + dP, st, wh
    return F, a_max, dD, 0, 0.0


@njit(cache=True, nogil=True)
def _sample(y, nrec, rec_t, rec_ybar, rec_pos, t):
    rec_t[nrec] = t
    rec_ybar[nrec] = _mean(y)
    if rec_pos.shape[0] > 0:
        rec_pos[nrec, :] = y


@njit(cache=True, nogil=True)
def _advance(y, v, acc, a_max, sc, P, law, pen, pulse, n, j0, j1, h, t0, u0, stride,
             rec_t, rec_ybar, rec_pos, nrec, imp, nimp, err):
    """Integrate steps ``j0+1 .. j1`` of one segment of ``n`` steps of length ``h``, in place.

    The segment starts at time ``t0`` (``u0 = t0 - kT``); the floor is a pulse if ``pulse``.
    Samples (t, ybar, positions if ``rec_pos`` has rows, energy residual) are taken when
    ``j % stride == 0`` or ``j == n``.  Returns ``(status, j, nrec, nimp)``: status 0 done,
    1 impact buffer full (resume at ``j``), 2 error (details in ``err``).

    One fused pass per step: the drift of sphere ``i + 1``, the force of pair ``(i, i + 1)``,
    then the kick of sphere ``i``, so each force is computed once and nothing is stored.
    (Separate vectorisable passes were 3x slower at N = 20 and only 1.3x faster at N = 2000.)
    """
    N = y.shape[0]
    m, g, r, d, K1 = P[_M], P[_G], P[_R], P[_D], P[_K1]
    K2f, K2p, kapf, epsf, kapp, epsp = P[_K2F], P[_K2P], P[_KAPF], P[_EPSF], P[_KAPP], P[_EPSP]
    amp, omega, s_p = P[_A], P[_OMEGA], P[_SP]
    band = P[_VDB] * h
    inv_m, hh, m_pair = 1.0 / m, 0.5 * h, 0.5 * m
    kbf = K2f if law == LAW_WB else K1  # the stiffest branch, for the penalty's stability
    kbp = K2p if law == LAW_WB else K1
    f_old, D, W, Wabs, amx = sc[_SC_FFLOOR], sc[_SC_DISS], sc[_SC_WORK], sc[_SC_WABS], sc[_SC_MAXA]
    y0o, v0o = step_floor(pulse, j0, n, h, amp, omega)
    status = 0
    j = j0
    while j < j1:
        j += 1
        y0n, v0n = step_floor(pulse, j, n, h, amp, omega)
        yo = y[0]
        vh = v[0] + hh * acc[0]
        yn = yo + h * vh
        af_n = r - (yn - y0n)
        af_o = r - (yo - y0o)
        F, a_max[0], dD, st, wh = _contact(af_n, af_o, a_max[0], law, K1, K2f, kapf, epsf, band,
                                           r, s_p, kbf, m, h, pen)
        if st != 0:
            err[0], err[1], err[2], err[3] = st, 0, t0 + j * h, wh
            status = 2
            break
        D += dD
        amx = max(amx, af_n)
        f_floor = F
        fb = F  # force on sphere i from below
        for i in range(N - 1):
            yo2 = y[i + 1]
            vh2 = v[i + 1] + hh * acc[i + 1]
            yn2 = yo2 + h * vh2
            an = d - (yn2 - yn)
            F, a_max[i + 1], dD, st, wh = _contact(an, d - (yo2 - yo), a_max[i + 1], law, K1, K2p,
                                                   kapp, epsp, band, d, s_p, kbp, m_pair, h, pen)
            if st != 0:
                err[0], err[1], err[2], err[3] = st, i + 1, t0 + j * h, wh
                status = 2
                break
            D += dD
            amx = max(amx, an)
            ai = (fb - F) * inv_m - g
            acc[i] = ai
            v[i] = vh + hh * ai
            y[i] = yn
            fb, yo, yn, vh = F, yo2, yn2, vh2
        if status == 2:
            break
        ai = fb * inv_m - g
        acc[N - 1] = ai
        v[N - 1] = vh + hh * ai
        y[N - 1] = yn
        dW = hh * (f_old * v0o + f_floor * v0n)  # floor work, trapezoid
        W += dW
        Wabs += abs(dW)
        f_old, y0o, v0o = f_floor, y0n, v0n
        if af_o > 0.0 and af_n <= 0.0:  # sphere 1 leaves the floor
            frac = af_o / (af_o - af_n)
            imp[nimp, 0] = t0 + (j - 1 + frac) * h
            imp[nimp, 1] = omega * (u0 + (j - 1 + frac) * h)
            imp[nimp, 2] = v[0]
            nimp += 1
        if j % stride == 0 or j == n:
            if rec_t.shape[0] > 0:
                _sample(y, nrec, rec_t, rec_ybar, rec_pos, t0 + j * h)
                nrec += 1
            res = _energy(y, v, a_max, y0n, P, law) - sc[_SC_E0] + (D - sc[_SC_D0]) \
                - (W - sc[_SC_W0])
            sc[_SC_RESMAX] = max(sc[_SC_RESMAX], abs(res))
        if nimp == imp.shape[0]:
            status = 1
            break
    sc[_SC_FFLOOR], sc[_SC_DISS], sc[_SC_WORK], sc[_SC_WABS], sc[_SC_MAXA] = f_old, D, W, Wabs, amx
    return status, j, nrec, nimp


# ----------------------------------------------------------------------------- state and set-up
@dataclass(kw_only=True)
class DEMState(TapState):
    """The state at a tap start ``t = k T``: what ``state=`` accepts to continue exactly.

    ``a_max[0]`` is the floor contact's history, ``a_max[i]`` that of the pair ``(i, i+1)``
    (spheres counted from 1); ``acc`` the accelerations of the last force evaluation (Verlet's
    first half-kick uses them); ``f_floor`` the last floor force (for the floor-work trapezoid).
    ``model`` is ``"dem"``, or ``"reduced"`` for the reduced model's Verlet ball.
    """

    y: np.ndarray
    v: np.ndarray
    acc: np.ndarray
    a_max: np.ndarray
    f_floor: float

    def copy(self) -> DEMState:
        return replace(self, y=self.y.copy(), v=self.v.copy(), acc=self.acc.copy(),
                       a_max=self.a_max.copy(), params=dict(self.params))


@dataclass
class VerletColumn:
    """A column for the Verlet kernel: the DEM's ``N`` spheres, or the reduced model's one ball.

    ``P`` is the kernel's parameter vector, ``law`` its contact-law code, ``n`` the number of
    bodies; ``ybar_scale`` multiplies the mean centre in the results (the reduced model reports
    ``z = N Y``); ``start`` is the ``(y, v)`` a fresh run starts from; ``extra`` goes to its
    results.
    """

    name: str
    params: ColumnParams
    P: np.ndarray
    law: int
    n: int
    dt_stable: float
    dt_default: float
    start: tuple
    ybar_scale: float = 1.0
    extra: dict = field(default_factory=dict)


def verlet_column(params: ColumnParams, *, name: str, mass: float, gravity: float, n: int,
                  dt_stable: float, dt_default: float, start, ybar_scale=1.0,
                  extra=None) -> VerletColumn:
    """``n`` bodies of ``mass`` under ``gravity`` on the floor spring (and, for ``n > 1``, the
    pair springs) of ``params``."""
    return VerletColumn(name, params, _param_vector(params, mass, gravity), _law_code(params), n,
                        dt_stable, dt_default, start, ybar_scale, dict(extra or {}))


def dem_column(params: ColumnParams) -> VerletColumn:
    """The DEM's column: ``N`` spheres of mass ``m`` under ``g``, from ``equilibrium``."""
    return verlet_column(params, name="dem", mass=params.m, gravity=params.g, n=params.N,
                         dt_stable=params.dt_stable, dt_default=params.dt_default,
                         start=equilibrium(params))


def _law_code(params: ColumnParams) -> int:
    return LAW_WB if params.contact_law == "walton-braun" else LAW_BILINEAR


def kappa_eps(K1: float, e: float) -> tuple[float, float]:
    """Law B: ``kappa (1 + eps) = K1``, ``eps = (1 - e^2)/(1 + e^2)``."""
    eps = (1.0 - e * e) / (1.0 + e * e)
    return K1 / (1.0 + eps), eps


def _param_vector(params: ColumnParams, m: float, g: float) -> np.ndarray:
    kapf, epsf = kappa_eps(params.K1, params.e_f)
    kapp, epsp = kappa_eps(params.K1, params.e_p)
    P = np.zeros(15)
    P[[_M, _G, _R, _D, _K1, _K2F, _K2P]] = (m, g, params.r, params.d, params.K1,
                                            params.K2_floor, params.K2_pair)
    P[[_KAPF, _EPSF, _KAPP, _EPSP]] = kapf, epsf, kapp, epsp
    P[[_A, _OMEGA, _SP, _VDB]] = (params.a, params.omega, config.PENALTY_ONSET,
                                  DEAD_BAND * math.sqrt(params.g * params.d))
    return P


def _rest_stiffness(params: ColumnParams) -> tuple[float, float]:
    """Floor and pair stiffness at zero velocity: ``K1`` (law A's loading branch) or ``kappa``
    (law B)."""
    if params.contact_law == "walton-braun":
        return params.K1, params.K1
    return kappa_eps(params.K1, params.e_f)[0], kappa_eps(params.K1, params.e_p)[0]


def equilibrium(params: ColumnParams) -> tuple[np.ndarray, np.ndarray]:
    """The static start ``(y, v)`` (the paper's linear solve of eq. 2 at rest, floor at 0).

    ``a_0 = N m g / k_f``, ``a_i = (N - i) m g / k_p``; ``k = K1`` for law A, ``kappa`` for B
    (its stiffness at zero velocity).  Every model's rest height derives from it.
    """
    kf, kp = _rest_stiffness(params)
    N, w = params.N, params.m * params.g
    y = np.empty(N)
    y[0] = params.r - N * w / kf
    for i in range(1, N):
        y[i] = y[i - 1] + params.d - (N - i) * w / kp
    return y, np.zeros(N)


def _overlaps(column: VerletColumn, y: np.ndarray, y0: float = 0.0) -> np.ndarray:
    """Floor overlap then pair overlaps (index as ``DEMState.a_max``)."""
    P = column.P
    return np.concatenate(([P[_R] - (y[0] - y0)], P[_D] - np.diff(y)))


def make_state(column: VerletColumn, y, v, k: int = 0, a_max=None) -> DEMState:
    """A state at ``t = kT`` from positions and velocities; ``a_max`` defaults to the current
    overlaps (every closed contact on its loading branch)."""
    y = np.array(y, dtype=float).reshape(-1)
    v = np.array(v, dtype=float).reshape(-1)
    if y.shape != (column.n,) or v.shape != (column.n,):
        raise ValueError(f"state needs {column.n} positions and velocities, got {y.shape}, "
                         f"{v.shape}")
    if a_max is None:
        a_max = np.maximum(_overlaps(column, y), 0.0)
    a_max = np.array(a_max, dtype=float)
    acc = np.empty(column.n)
    f_floor = _static_accelerations(y, a_max, 0.0, column.P, column.law, acc)
    return DEMState(model=column.name, k=int(k), t=k * column.params.T, y=y, v=v, acc=acc,
                    a_max=a_max, f_floor=float(f_floor), params=column.params.values())


def dem_state(params: ColumnParams, y, v, k: int = 0, a_max=None) -> DEMState:
    """A DEM state from positions and velocities at ``t = kT`` (e.g. to drop a column)."""
    return make_state(dem_column(params), y, v, k, a_max)


# ----------------------------------------------------------------------------- the run
def _start(column: VerletColumn, state) -> DEMState:
    """The state a run advances: the column's start, or a copy of ``state``."""
    if state is None:
        return make_state(column, *column.start)
    state = check_state(state, DEMState, column.name, f"a {column.name!r} result")
    if state.y.shape != (column.n,):
        raise ValueError(f"state has {state.y.shape[0]} spheres, the model {column.n}")
    if state.params != column.params.values():
        # Changed parameters: forces of the old ones no longer apply.
        state.f_floor = float(_static_accelerations(state.y, state.a_max, 0.0, column.P,
                                                    column.law, state.acc))
        state.params = column.params.values()
        state.t = state.k * column.params.T
    return state


def _segments(params: ColumnParams, dt: float) -> list[tuple]:
    """``(pulse, n, h, u0)`` of each segment of a tap: ``n`` equal steps of ``h <= dt``."""
    steps = [(pulse, max(1, math.ceil(length / dt)), u0, length)
             for pulse, u0, _, length in tap_segments(params)]
    return [(pulse, n, length / n, u0) for pulse, n, u0, length in steps]


def _error_message(column: VerletColumn, err: np.ndarray, h: float) -> str:
    kind, contact, t, wh = int(err[0]), int(err[1]), err[2], err[3]
    where = "the floor contact of sphere 1" if contact == 0 else \
        f"the contact of spheres {contact} and {contact + 1}"
    if kind == PASSED_THROUGH:
        return (f"{column.name}: at t = {t:.9g} s a sphere passed through {where} (overlap "
                f"reached the centre distance); use the penalty (penalty=True), a gentler tap or "
                f"a smaller dt (now {h:.3g} s)")
    return (f"{column.name}: at t = {t:.9g} s the penalty at {where} made the step unstable "
            f"(omega_loc h = {wh:.3g} > {PENALTY_OMEGA_H}) with dt = {h:.3g} s. The step must be "
            f"below {h * PENALTY_OMEGA_H / wh:.3g} s for this overlap, and smaller still if the "
            f"overlap grows: this tap is too violent for these springs (raise K1, or tap "
            f"gently)")


class _Recorder:
    """The sample buffers of one run (sized for all its samples: nothing grows per step)."""

    def __init__(self, column, taps, segs, strides, record, state, fresh):
        per_tap = sum(n // s + (1 if n % s else 0) for (_, n, _, _), s in zip(segs, strides))
        nsamp = taps * per_tap + (1 if fresh else 0) if record else 0
        self.t, self.ybar = np.empty(nsamp), np.empty(nsamp)
        self.pos = np.empty((nsamp if "positions" in record else 0, column.n))
        self.n = 0
        if record and fresh:
            self.t[0], self.ybar[0] = state.t, _mean(state.y)
            if self.pos.shape[0]:
                self.pos[0] = state.y
            self.n = 1


def _run(column: VerletColumn, dt: float, taps: int, record: tuple, record_dt: float,
         state: DEMState, fresh: bool) -> Result:
    """Integrate ``taps`` whole taps, advancing ``state`` in place (the driver's ``run``)."""
    wall0 = time.perf_counter()
    p, P = column.params, column.P
    segs = _segments(p, dt) if taps > 0 else []
    strides = [max(1, int(record_dt / h)) for _, _, h, _ in segs]
    rec = _Recorder(column, taps, segs, strides, record, state, fresh)
    y, v, a_max = state.y, state.v, state.a_max
    sc = np.zeros(_NSC)
    E0 = _energy(y, v, a_max, 0.0, P, column.law)
    sc[[_SC_FFLOOR, _SC_DISS, _SC_WORK, _SC_E0, _SC_D0, _SC_W0]] = (
        state.f_floor, state.dissipated, state.floor_work, E0, state.dissipated,
        state.floor_work)
    sc[_SC_MAXA] = max(0.0, _overlaps(column, y).max())
    taps_out = [(state.k, state.t, _mean(y), _mean(v))] if fresh else []
    impacts, steps, res_end = [], 0, 0.0
    for _ in range(taps):
        for seg, stride in zip(segs, strides):
            _advance_segment(column, state, seg, stride, sc, rec, impacts)
            steps += seg[1]
            res_end = _energy(y, v, a_max, 0.0, P, column.law) - E0 \
                + (sc[_SC_DISS] - sc[_SC_D0]) - (sc[_SC_WORK] - sc[_SC_W0])
            sc[_SC_RESMAX] = max(sc[_SC_RESMAX], abs(res_end))
        state.k += 1
        state.t = state.k * p.T
        taps_out.append((state.k, state.t, _mean(y), _mean(v)))
    state.f_floor = float(sc[_SC_FFLOOR])
    state.dissipated, state.floor_work = float(sc[_SC_DISS]), float(sc[_SC_WORK])
    return _result(column, state, taps_out, impacts, record, rec, sc, steps, segs, res_end,
                   time.perf_counter() - wall0)


def _advance_segment(column, state, seg, stride, sc, rec, impacts) -> None:
    """One segment of the current tap, in chunks of ``CHUNK_SPHERE_STEPS``; NaN is checked and
    the impact buffer emptied after each."""
    pulse, n, h, u0 = seg
    y, v = state.y, state.v
    t0 = state.k * column.params.T + u0
    imp, err = np.empty((IMPACT_BUFFER, 3)), np.zeros(4)
    chunk = max(1, CHUNK_SPHERE_STEPS // column.n)
    pen = 1 if column.params.penalty else 0
    j, nimp = 0, 0
    while j < n:
        status, j, rec.n, nimp = _advance(
            y, v, state.acc, state.a_max, sc, column.P, column.law, pen, pulse, n, j,
            min(n, j + chunk), h, t0, u0, stride, rec.t, rec.ybar, rec.pos, rec.n, imp, nimp,
            err)
        if status == 2:
            raise SimulationError(_error_message(column, err, h))
        if not (np.isfinite(y).all() and np.isfinite(v).all()):
            raise SimulationError(f"{column.name}: NaN or inf in the state by t = "
                                  f"{t0 + j * h:.9g} s (tap {state.k}); check the parameters "
                                  f"and the start state")
        if nimp == IMPACT_BUFFER or (j == n and nimp):
            impacts.append(imp[:nimp].copy())
            nimp = 0


def _result(column, state, taps_out, impacts, record, rec, sc, steps, segs, res_end,
            wall) -> Result:
    p, s = column.params, column.ybar_scale
    k, t, ybar, w = zip(*taps_out) if taps_out else ((), (), (), ())
    samples = tap_samples(k, t, np.array(ybar) * s, np.array(w) * s)
    stats = {
        "steps": int(steps), "wall_s": wall, "dt": max((h for _, _, h, _ in segs), default=0.0),
        "max_overlap": float(sc[_SC_MAXA]) / p.d,
        **energy_stats(res_end, sc[_SC_DISS] - sc[_SC_D0], sc[_SC_WORK] - sc[_SC_W0],
                       float(sc[_SC_WABS]), p.N * p.m * p.g * p.d),
        "sphere_steps": int(steps) * column.n,
    }
    scale = stats["energy_scale"]
    stats["energy_residual_max"] = float(sc[_SC_RESMAX]) / scale
    stats["energy_residual_max_abs"] = float(sc[_SC_RESMAX])
    n = rec.n
    return driver_result(column.name, p, samples, floor_impacts(impacts), state, stats, record,
                         t=rec.t[:n], ybar=rec.ybar[:n] * s, positions=rec.pos[:n],
                         extra=column.extra)


# ----------------------------------------------------------------------------- public API
def simulate_column(column: VerletColumn, taps: int, *, dt=None, record=("ybar",),
                    record_dt=None, state=None) -> Result:
    """Run ``column`` for ``taps`` taps at step ``dt`` (``None``: its default)."""
    dt = check_dt(dt, column.dt_stable, column.dt_default)
    return simulate(partial(_run, column, dt), partial(_start, column), column.params, taps,
                    record, record_dt, state)


def iterate_column(column: VerletColumn, taps=None, *, dt=None, record=("ybar",),
                   record_dt=None, state=None):
    """One ``Result`` per tap of ``column`` (forever if ``taps`` is None)."""
    dt = check_dt(dt, column.dt_stable, column.dt_default)
    return iterate(partial(_run, column, dt), partial(_start, column), column.params, taps,
                   record, record_dt, state)


def simulate_dem(params: ColumnParams, taps: int, *, dt=None, record=("ybar",), record_dt=None,
                 state=None) -> Result:
    """Run the DEM for ``taps`` whole taps and return a ``Result`` (model ``"dem"``).

    ``dt=None`` uses ``params.dt_default``; a ``dt`` above ``params.dt_stable`` is a
    ``ValueError``.  ``record`` is a subset of ``("ybar", "positions")`` (``t`` comes with either);
    ``record_dt`` defaults to ``default_record_dt(params)``.  Without ``state`` the column starts
    at its static equilibrium (``equilibrium``) and the samples include ``t = 0``; a run continued
    from ``state`` (an earlier ``final_state``) holds only the samples after its start, so the
    two concatenate to the long run.  ``stats`` holds ``steps``, ``wall_s``, ``dt`` (largest step
    used), ``max_overlap`` (over ``d``), ``energy_residual`` (``|E - E0 + D - W|`` at the end
    over ``energy_scale``, the total absolute floor work or ``N m g d`` if none) and the absolute
    values.  ``floor_impacts.v`` is sphere 1's lab-frame velocity after the step that opened the
    floor contact.  Raises ``SimulationError`` on NaN, a sphere passing through, or an unstable
    penalty step.
    """
    return simulate_column(dem_column(params), taps, dt=dt, record=record, record_dt=record_dt,
                           state=state)


def iter_dem(params: ColumnParams, taps=None, *, dt=None, record=("ybar",), record_dt=None,
             state=None):
    """Yield one ``Result`` per tap (forever if ``taps`` is None); see ``simulate_dem``.

    Each chunk's ``final_state`` continues into the next, and the chunks concatenate to the one
    long run (only the first, when started fresh, holds the ``t = 0`` samples).
    """
    return iterate_column(dem_column(params), taps, dt=dt, record=record, record_dt=record_dt,
                          state=state)
