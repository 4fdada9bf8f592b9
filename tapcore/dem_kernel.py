"""The DEM's velocity-Verlet kernel (eqs. 2-7): one bounded chunk of one floor segment, in place.

``advance`` integrates steps ``j0+1 .. j1`` of a segment of ``n`` steps of length ``h`` with
kick-drift-kick velocity Verlet, forces from law A or law B (``tapcore.contact``).  It picks one
of two layouts, which give the same trajectory bit for bit (same floating-point operations in
the same order for every sphere and contact):

- ``_advance_fused``, for law B and for law-A columns of fewer than ``VECTOR_MIN_N`` spheres:
  one scalar pass per step (the drift of sphere ``i + 1``, the force of pair ``(i, i + 1)``,
  the kick of sphere ``i``), every branch taken where it arises.
- ``_advance_vector``, for law-A columns of ``VECTOR_MIN_N`` spheres or more: one branch-free
  pass per step over contiguous arrays, which SIMD-vectorises: the second half-kick of sphere
  ``i``, the next step's first half-kick and drift, then the force of pair ``(i-1, i)`` (the
  previous sphere's new position is carried, a first-order recurrence that LLVM vectorises).
  The rare work (a contact that opens with a history, enters the penalty region or sets a new
  largest overlap) is flagged by an "or" in that pass and done by a scalar pass over that step
  only (``_pair_rare``); the floor contact is scalar.  The full-step velocities and
  accelerations are only formed where they are needed (samples, impact-buffer flushes, the
  end of a call).

Work beyond the plain scheme, kept off the per-contact path: the floor contact (floor work,
impacts) is scalar, once per step; law A's dissipation is not summed per step but read from the
contacts' histories, ``D = dissipated_closed + sum loss a_max^2`` (``loss = K1 (1 - K1/K2)/2``,
the area between the ``K1`` and ``K2`` lines up to ``a_max``), with ``dissipated_closed``
collecting what a history held when it ended (and the penalty's work); the energy balance is
evaluated at the samples only.  No fastmath: the NaN checks and the bitwise continuation need
IEEE arithmetic.

This module is over 400 lines because the two layouts must stay side by side to stay equal.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from ._numba_startup import defer_blas_probe
from .contact import (
    LAW_WB,
    RESIDUAL_LOWER,
    bilinear,
    elastic_energy,
    penalty,
    unload_ratio,
    wb_force,
    wb_history,
)
from .floor import step_floor

defer_blas_probe()

#: Law-A columns from this many spheres on use the vector layout (measured crossover: the
#: scalar pass is ~20% faster at N = 1-2, even at 4, 2x slower at 20).
VECTOR_MIN_N = 4



class KernelParams(NamedTuple):
    """Everything the kernel needs of the column, by name (SI units)."""

    m: float                # mass of one body
    g: float                # gravity
    r: float                # radius: the floor contact's reach
    d: float                # diameter: a pair contact's reach
    K1: float               # loading stiffness (law A and B)
    K2_floor: float         # law A unloading stiffness, floor and pairs
    K2_pair: float
    kappa_floor: float      # law B constants, floor and pairs
    eps_floor: float
    kappa_pair: float
    eps_pair: float
    a: float                # tap amplitude
    omega: float            # 2 pi f
    penalty_onset: float    # s_p: the penalty starts at overlap s_p r (floor), s_p d (pairs)
    v_band: float           # law B's dead band, m/s
    law: int                # contact.LAW_WB or contact.LAW_BILINEAR
    penalty: int            # 1: penalty F on
    residual: int           # RESIDUAL_KEEP or RESIDUAL_LOWER


#: The kernel's accumulators over one run (one record; fields updated in place).
ACCUM_DTYPE = np.dtype([
    ("floor_force", np.float64),        # last floor force (floor-work trapezoid)
    ("dissipated_closed", np.float64),  # D less the loss still held in open histories
    ("floor_work", np.float64),         # W = int F_floor v0 dt
    ("floor_work_abs", np.float64),     # int |F_floor v0| dt (the residual's scale)
    ("max_overlap", np.float64),        # largest overlap of any contact
    ("energy0", np.float64),            # E, D and W at the run's start
    ("dissipated0", np.float64),
    ("floor_work0", np.float64),
    ("residual_max", np.float64),       # max |E - E0 + D - W| over the samples
])


def new_accumulators() -> np.ndarray:
    return np.zeros(1, dtype=ACCUM_DTYPE)


# ----------------------------------------------------------------------------- small helpers
@njit(cache=True, nogil=True)
def history_loss(a_max, prm):
    """``sum loss a_max^2``: law A's dissipation still held in the open histories (0 for B)."""
    if prm.law != LAW_WB:
        return 0.0
    lp = 0.5 * prm.K1 * unload_ratio(prm.K1, prm.K2_pair)
    s = 0.0
    for i in range(1, a_max.shape[0]):
        s += a_max[i] * a_max[i]
    return 0.5 * prm.K1 * unload_ratio(prm.K1, prm.K2_floor) * a_max[0] * a_max[0] + lp * s


@njit(cache=True, nogil=True)
def energy(y, v, a_max, y0, prm):
    """Kinetic + gravitational + recoverable elastic energy of the column."""
    N = y.shape[0]
    m, g = prm.m, prm.g
    E = 0.0
    for i in range(N):
        E += m * (0.5 * v[i] * v[i] + g * y[i])
    E += elastic_energy(prm.r - (y[0] - y0), a_max[0], prm.law, prm.K1, prm.K2_floor,
                        prm.kappa_floor, prm.eps_floor)
    for i in range(N - 1):
        E += elastic_energy(prm.d - (y[i + 1] - y[i]), a_max[i + 1], prm.law, prm.K1,
                            prm.K2_pair, prm.kappa_pair, prm.eps_pair)
    return E


@njit(cache=True, nogil=True)
def _static_force(a, a_max, prm, K2, kappa):
    if prm.law == LAW_WB:
        if a <= 0.0:
            return 0.0
        return wb_force(a, a_max, prm.K1, K2, unload_ratio(prm.K1, K2))[0]
    return kappa * a if a > 0.0 else 0.0


@njit(cache=True, nogil=True)
def static_accelerations(y, a_max, y0, prm, acc):
    """Accelerations at zero relative velocities (no penalty); returns the floor force."""
    N = y.shape[0]
    m, g = prm.m, prm.g
    f_floor = _static_force(prm.r - (y[0] - y0), a_max[0], prm, prm.K2_floor, prm.kappa_floor)
    fb = f_floor
    for i in range(1, N):
        F = _static_force(prm.d - (y[i] - y[i - 1]), a_max[i], prm, prm.K2_pair, prm.kappa_pair)
        acc[i - 1] = (fb - F) / m - g
        fb = F
    acc[N - 1] = fb / m - g
    return f_floor


@njit(cache=True, nogil=True)
def mean(y):
    """``ybar`` (one summation order for samples and tap samples alike)."""
    s = 0.0
    for i in range(y.shape[0]):
        s += y[i]
    return s / y.shape[0]


@njit(cache=True, nogil=True, inline="always")
def _contact(a, a_old, a_max, prm, K2, kappa, eps, L, k_branch, m_eff, h):
    """One contact's force, scalar: the law, then the penalty beyond its onset ``s_p L``.

    Returns ``(F, a_max, dD_closed, status, omega_loc h)``; ``a - a_old`` gives the approach
    sign.  Law A's loading loss is not returned (it is read from ``a_max``); law B's is.
    """
    band = prm.v_band * h
    if prm.law == LAW_WB:
        res = unload_ratio(prm.K1, K2)
        F, new_max = wb_force(a, a_max, prm.K1, K2, res)
        a_max, dD = wb_history(a, new_max, K2, res, 0.5 * prm.K1 * res, prm.residual)
    else:
        F, dD = bilinear(a, a_old, a - a_old, band, kappa, eps)
    if a > prm.penalty_onset * L:
        F, dP, st, wh = penalty(F, a, a - a_old, band, L, prm.penalty_onset, k_branch, m_eff, h,
                                prm.penalty)
        return F, a_max, dD + dP, st, wh
    return F, a_max, dD, 0, 0.0


@njit(cache=True, nogil=True)
def _sample(y, nrec, rec_t, rec_ybar, rec_pos, t):
    rec_t[nrec] = t
    rec_ybar[nrec] = mean(y)
    if rec_pos.shape[0] > 0:
        rec_pos[nrec, :] = y


@njit(cache=True, nogil=True, inline="always")
def _residual(y, v, a_max, y0, prm, closed, W, rec):
    """``E - E0 + D - W`` with ``D = closed + history_loss``."""
    return energy(y, v, a_max, y0, prm) - rec.energy0 \
        + (closed + history_loss(a_max, prm) - rec.dissipated0) - (W - rec.floor_work0)


@njit(cache=True, nogil=True, inline="always")
def _stiff_branches(prm):
    """The stiffest branch at the floor and between pairs (the penalty's stability check)."""
    if prm.law == LAW_WB:
        return prm.K2_floor, prm.K2_pair
    return prm.K1, prm.K1


# ----------------------------------------------------------------------------- the entry point
@njit(cache=True, nogil=True)
def advance(y, v, acc, a_max, accum, prm, pulse, n, j0, j1, h, t0, u0, stride,
            rec_t, rec_ybar, rec_pos, nrec, imp, nimp, err):
    """Integrate steps ``j0+1 .. j1`` of one segment of ``n`` steps of length ``h``, in place.

    The segment starts at time ``t0`` (``u0 = t0 - kT``); the floor is a pulse if ``pulse``.
    Samples (t, ybar, positions if ``rec_pos`` has rows; the energy residual always) are taken
    when ``j % stride == 0`` or ``j == n``.  ``accum`` is a one-record ``ACCUM_DTYPE`` array.
    Floor impacts go to ``imp`` rows ``(t, phase, v)``.  Returns ``(status, j, nrec, nimp)``:
    status 0 done, 1 impact buffer full (resume at ``j``), 2 error (``err``: kind, contact,
    t, omega_loc h).
    """
    if prm.law == LAW_WB and y.shape[0] >= VECTOR_MIN_N:
        return _advance_vector(y, v, acc, a_max, accum, prm, pulse, n, j0, j1, h, t0, u0,
                               stride, rec_t, rec_ybar, rec_pos, nrec, imp, nimp, err)
    return _advance_fused(y, v, acc, a_max, accum, prm, pulse, n, j0, j1, h, t0, u0, stride,
                          rec_t, rec_ybar, rec_pos, nrec, imp, nimp, err)


@njit(cache=True, nogil=True)
def _advance_fused(y, v, acc, a_max, accum, prm, pulse, n, j0, j1, h, t0, u0, stride,
                   rec_t, rec_ybar, rec_pos, nrec, imp, nimp, err):
    """One pass per step (see the module docstring); same contract as ``advance``."""
    N = y.shape[0]
    m, g, r, d = prm.m, prm.g, prm.r, prm.d
    inv_m, hh, m_pair = 1.0 / m, 0.5 * h, 0.5 * m
    kbf, kbp = _stiff_branches(prm)
    rec = accum[0]
    f_old, closed, W, Wabs, amx = (rec.floor_force, rec.dissipated_closed, rec.floor_work,
                                   rec.floor_work_abs, rec.max_overlap)
    y0o, v0o = step_floor(pulse, j0, n, h, prm.a, prm.omega)
    status = 0
    j = j0
    while j < j1:
        j += 1
        y0n, v0n = step_floor(pulse, j, n, h, prm.a, prm.omega)
        yo = y[0]
        vh = v[0] + hh * acc[0]
        yn = yo + h * vh
        af_n = r - (yn - y0n)
        af_o = r - (yo - y0o)
        F, a_max[0], dD, st, wh = _contact(af_n, af_o, a_max[0], prm, prm.K2_floor,
                                           prm.kappa_floor, prm.eps_floor, r, kbf, m, h)
        if st != 0:
            err[0], err[1], err[2], err[3] = st, 0, t0 + j * h, wh
            status = 2
            break
        closed += dD
        amx = max(amx, af_n)
        f_floor = F
        fb = F  # force on sphere i from below
        for i in range(N - 1):
            yo2 = y[i + 1]
            vh2 = v[i + 1] + hh * acc[i + 1]
            yn2 = yo2 + h * vh2
            an = d - (yn2 - yn)
            F, a_max[i + 1], dD, st, wh = _contact(an, d - (yo2 - yo), a_max[i + 1], prm,
                                                   prm.K2_pair, prm.kappa_pair, prm.eps_pair, d,
                                                   kbp, m_pair, h)
            if st != 0:
                err[0], err[1], err[2], err[3] = st, i + 1, t0 + j * h, wh
                status = 2
                break
            closed += dD
            amx = max(amx, an)
            ai = (fb - F) * inv_m - g
            acc[i] = ai
            v[i] = vh + hh * ai
            y[i] = yn
            fb, yo, yn, vh = F, yo2, yn2, vh2
        if status == 2:
            break
        ai = (fb - 0.0) * inv_m - g
        acc[N - 1] = ai
        v[N - 1] = vh + hh * ai
        y[N - 1] = yn
        dW = hh * (f_old * v0o + f_floor * v0n)  # floor work, trapezoid
        W += dW
        Wabs += abs(dW)
        f_old, y0o, v0o = f_floor, y0n, v0n
        if af_o > 0.0 and af_n <= 0.0:  # sphere 1 leaves the floor
            nimp = _impact(imp, nimp, af_o, af_n, t0, u0, j, h, prm.omega, v[0])
        if j % stride == 0 or j == n:
            if rec_t.shape[0] > 0:
                _sample(y, nrec, rec_t, rec_ybar, rec_pos, t0 + j * h)
                nrec += 1
            res = _residual(y, v, a_max, y0n, prm, closed, W, rec)
            rec.residual_max = max(rec.residual_max, abs(res))
        if nimp == imp.shape[0]:
            status = 1
            break
    rec.floor_force, rec.dissipated_closed, rec.floor_work = f_old, closed, W
    rec.floor_work_abs, rec.max_overlap = Wabs, amx
    return status, j, nrec, nimp


@njit(cache=True, nogil=True, inline="always")
def _impact(imp, nimp, af_o, af_n, t0, u0, j, h, omega, v1):
    """Record sphere 1 leaving the floor inside step ``j`` (linear interpolation)."""
    frac = af_o / (af_o - af_n)
    imp[nimp, 0] = t0 + (j - 1 + frac) * h
    imp[nimp, 1] = omega * (u0 + (j - 1 + frac) * h)
    imp[nimp, 2] = v1
    return nimp + 1


# ----------------------------------------------------------------------------- one vector pass
@njit(cache=True, nogil=True, inline="always")
def _wb_pair(a, am, K1, K2, res, thr):
    """Law A at one pair, branch-free: ``(F, max(a, am), flag)``; the flag asks for the scalar
    pass: the contact opened with a history, or its overlap exceeds ``thr`` (a new largest
    overlap or the penalty's onset)."""
    nm = max(a, am)
    F = max(0.0, min(K1 * a, K2 * (a - nm * res)))
    return F, nm, (a > thr) | ((a <= 0.0) & (am > 0.0))


@njit(cache=True, nogil=True, inline="always")
def _kick_drift_forces(f, y, y_new, vh, a_max, inv_m, g, h, hh, d, K1, K2, res, thr):
    """One step's second half-kick (forces ``f`` of step ``j``, positions ``y_new``), the next
    step's first half-kick and drift, and its pair forces, in one pass: sphere ``i`` moves, then
    pair ``(i-1, i)`` is evaluated.  ``y`` receives step ``j``'s positions.  Returns 1 if a pair
    needs the scalar pass (``_pair_rare``).  Same operations as ``_kick`` then ``_drift``."""
    a0 = (f[0] - f[1]) * inv_m - g
    w = (vh[0] + hh * a0) + hh * a0
    vh[0] = w
    yprev = y_new[0]
    y[0] = yprev
    yprev = yprev + h * w
    y_new[0] = yprev
    hot = False
    for i in range(1, y.shape[0]):
        ai = (f[i] - f[i + 1]) * inv_m - g
        w = (vh[i] + hh * ai) + hh * ai
        vh[i] = w
        yi = y_new[i]
        y[i] = yi
        yn = yi + h * w
        y_new[i] = yn
        f[i], a_max[i], flag = _wb_pair(d - (yn - yprev), a_max[i], K1, K2, res, thr)
        hot |= flag
        yprev = yn
    return hot


@njit(cache=True, nogil=True)
def _drift_forces(f, y, y_new, v, acc, vh, a_max, h, hh, d, K1, K2, res, thr):
    """``_kick_drift_forces`` from the full-step state ``y, v, acc`` (same operations)."""
    w = v[0] + hh * acc[0]
    vh[0] = w
    yprev = y[0] + h * w
    y_new[0] = yprev
    hot = False
    for i in range(1, y.shape[0]):
        w = v[i] + hh * acc[i]
        vh[i] = w
        yn = y[i] + h * w
        y_new[i] = yn
        f[i], a_max[i], flag = _wb_pair(d - (yn - yprev), a_max[i], K1, K2, res, thr)
        hot |= flag
        yprev = yn
    return hot


@njit(cache=True, nogil=True)
def _kick(f, y, y_new, v, acc, vh, inv_m, g, hh):
    """Second half-kick: the full-step ``v``, ``acc`` and ``y`` of step ``j``."""
    for i in range(y.shape[0]):
        ai = (f[i] - f[i + 1]) * inv_m - g
        acc[i] = ai
        v[i] = vh[i] + hh * ai
        y[i] = y_new[i]


@njit(cache=True, nogil=True)
def _lower_pending(y_new, a_max, d, K2, res):
    """Rule "lower": True if a pair overlaps with no force on its ``K2`` line."""
    hot = False
    for k in range(1, y_new.shape[0]):
        a = d - (y_new[k] - y_new[k - 1])
        hot |= (a > 0.0) & (K2 * (a - a_max[k] * res) <= 0.0)
    return hot


@njit(cache=True, nogil=True)
def _pair_rare(new, old, a_max, f, prm, h, amx, err, t):
    """The scalar pass over the pairs of one flagged step: penalty, largest overlap, histories
    that end or are lowered.  Returns ``(dD_closed, amx, status)``."""
    d, K1, K2 = prm.d, prm.K1, prm.K2_pair
    res = unload_ratio(K1, K2)
    loss = 0.5 * K1 * res
    onset = prm.penalty_onset * d
    band = prm.v_band * h
    closed = 0.0
    for k in range(1, new.shape[0]):
        a = d - (new[k] - new[k - 1])
        if a > onset:
            a_old = d - (old[k] - old[k - 1])
            F, dP, st, wh = penalty(f[k], a, a - a_old, band, d, prm.penalty_onset, K2,
                                    0.5 * prm.m, h, prm.penalty)
            if st != 0:
                err[0], err[1], err[2], err[3] = st, k, t, wh
                return closed, amx, 2
            f[k] = F
            closed += dP
        amx = max(amx, a)
        a_max[k], dD = wb_history(a, a_max[k], K2, res, loss, prm.residual)
        closed += dD
    return closed, amx, 0


@njit(cache=True, nogil=True)
def _advance_vector(y, v, acc, a_max, accum, prm, pulse, n, j0, j1, h, t0, u0, stride,
                    rec_t, rec_ybar, rec_pos, nrec, imp, nimp, err):
    """One vectorised pass per step over contiguous arrays (law A; see the module docstring);
    same contract as ``advance``."""
    N = y.shape[0]
    m, g, r, d, K1 = prm.m, prm.g, prm.r, prm.d, prm.K1
    K2f, K2p = prm.K2_floor, prm.K2_pair
    resp = unload_ratio(K1, K2p)
    inv_m, hh = 1.0 / m, 0.5 * h
    onset = prm.penalty_onset * d
    lower = prm.residual == RESIDUAL_LOWER
    rec = accum[0]
    f_old, closed, W, Wabs, amx = (rec.floor_force, rec.dissipated_closed, rec.floor_work,
                                   rec.floor_work_abs, rec.max_overlap)
    f = np.zeros(N + 1)  # contact forces: f[0] the floor, f[k] pair (k, k+1), f[N] = 0
    vh = np.empty(N)
    y_new = np.empty(N)  # the step's new positions; ``y`` holds the last step's
    y0o, v0o = step_floor(pulse, j0, n, h, prm.a, prm.omega)
    status = 0
    j = j0
    next_sample = min(n, (j0 // stride + 1) * stride)  # no division per step
    hot = False
    if j < j1:
        hot = _drift_forces(f, y, y_new, v, acc, vh, a_max, h, hh, d, K1, K2p, resp,
                            min(onset, amx))
    while j < j1:
        j += 1
        y0n, v0n = step_floor(pulse, j, n, h, prm.a, prm.omega)
        af_n = r - (y_new[0] - y0n)
        af_o = r - (y[0] - y0o)
        F, a_max[0], dD, st, wh = _contact(af_n, af_o, a_max[0], prm, K2f, prm.kappa_floor,
                                           prm.eps_floor, r, K2f, m, h)
        if st != 0:
            err[0], err[1], err[2], err[3] = st, 0, t0 + j * h, wh
            status = 2
            break
        closed += dD
        amx = max(amx, af_n)
        f[0] = F
        if lower:
            hot |= _lower_pending(y_new, a_max, d, K2p, resp)
        if hot:
            dD, amx, status = _pair_rare(y_new, y, a_max, f, prm, h, amx, err, t0 + j * h)
            closed += dD
            if status == 2:
                break
        dW = hh * (f_old * v0o + F * v0n)  # floor work, trapezoid
        W += dW
        Wabs += abs(dW)
        f_old, y0o, v0o = F, y0n, v0n
        if af_o > 0.0 and af_n <= 0.0:  # sphere 1 leaves the floor
            v1 = vh[0] + hh * ((f[0] - f[1]) * inv_m - g)
            nimp = _impact(imp, nimp, af_o, af_n, t0, u0, j, h, prm.omega, v1)
        thr = min(onset, amx)
        if j == j1 or j == next_sample or nimp == imp.shape[0]:
            _kick(f, y, y_new, v, acc, vh, inv_m, g, hh)
            if j == next_sample:
                next_sample = min(n, j + stride)
                if rec_t.shape[0] > 0:
                    _sample(y, nrec, rec_t, rec_ybar, rec_pos, t0 + j * h)
                    nrec += 1
                res = _residual(y, v, a_max, y0n, prm, closed, W, rec)
                rec.residual_max = max(rec.residual_max, abs(res))
            if nimp == imp.shape[0]:
                status = 1
                break
            if j < j1:
                hot = _drift_forces(f, y, y_new, v, acc, vh, a_max, h, hh, d, K1, K2p, resp,
                                    thr)
        else:
            hot = _kick_drift_forces(f, y, y_new, vh, a_max, inv_m, g, h, hh, d, K1, K2p, resp,
                                     thr)
    rec.floor_force, rec.dissipated_closed, rec.floor_work = f_old, closed, W
    rec.floor_work_abs, rec.max_overlap = Wabs, amx
    return status, j, nrec, nimp
