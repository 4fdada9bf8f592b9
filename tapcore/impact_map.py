"""The impact map of the high-bounce approximation (eqs. 13-14), made usable.

State right after an impact: phase ``theta = omega t`` (kept reduced mod ``omega T``) and take-off
velocity ``v = 2 omega V / g``.  One iterate (eq. 13)::

    theta' = theta + v  (mod omega T),    v' = e v + gamma W(theta'),
    W(s) = cos(s)  on [0, pi],  0 on (pi, omega T)                     (eq. 14)

The printed map lacks three rules, which this module adds (``docs/physics.md``, "Impact map"):

* Rest (kind 1).  After an impact in the rest window the floor is still, so the following
  impacts have velocities ``v e^k`` and accumulate at ``theta + v/(1 - e)``.  If that point falls
  before the next tap start the ball comes to rest there; the infinite chatter is summed, not
  iterated, and the next iterate is the relaunch at the tap start, ``(0, gamma)``: the floor jumps
  to ``a omega`` and gives the resting ball ``(1 + e) a omega``.  With ``e = 1`` it never rests.
* Ride to the tap end (kind 2).  If ``v' <= 0`` (``W < 0``: the floor falls faster than the
  ball, where the high-bounce approximation breaks) the ball is on the floor.  It rides the floor
  down to the tap end, where the floor stops at ``-a omega`` and throws it up with ``e a omega``:
  the next iterate is ``(pi, e gamma/(1 + e))``.  The same rule applies when a chatter inside the
  pulse drives ``v'`` below ``V_RIDE``: for ``gamma < (1 - sqrt e)^2`` the iterates otherwise
  converge to the pulse's apex ``(pi/2, 0)`` and never leave.
* Both relaunches forget the state: their Jacobian is zero, the orbit locks (superstable).
  With these rules most orbits from the physical start lock onto a relaunch cycle; chaotic
  orbits that never rest exist (e.g. seeded near the period-1 orbit just past its
  period-doubling) but tend to end on a ride (kind 2) once ``v`` gets small.

Cost: every impact is one iterate.  With ``e = 1`` the ball never rests, so a tiny ``gamma``
takes about ``(omega T - pi)/v`` iterates per tap in the rest window (they are real impacts).

Jacobian of an ordinary impact: ``[[1, 1], [gamma W'(theta'), e + gamma W'(theta')]]`` with
``W' = -sin`` inside the pulse and ``0`` in the rest window; its determinant is ``e``, so the two
Lyapunov exponents sum to ``ln e`` per iterate on orbits that never come to rest.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from . import checks
from .errors import SimulationError

#: Iterate kinds returned by ``map_step``.
ORDINARY, RELAUNCH_TAP_START, RELAUNCH_TAP_END = 0, 1, 2

#: Flights shorter than this (in phase) inside the pulse count as riding the floor (kind 2).
#: At 15 Hz it is a flight of 1e-8 s.  Reaching it from the apex trap costs about
#: ``(1 - e)/gamma * ln(gamma/V_RIDE)`` iterates per tap: slow at tiny gamma, but it ends.
V_RIDE = 1e-6

#: Default number of iterates dropped before the Lyapunov exponents are averaged.
LYAPUNOV_TRANSIENT = 1000


@njit(cache=True, nogil=True)
def reduce_phase(s, omega_T):
    """``s mod omega_T`` in ``[0, omega_T)``, guarded against the rounding of ``floor``."""
    u = s - omega_T * math.floor(s / omega_T)
    if u >= omega_T:
        u -= omega_T
    u = max(u, 0.0)
    return u


@njit(cache=True, nogil=True)
def W(s, omega_T):
    """Floor-velocity profile of eq. 14 at phase ``s`` (any real ``s``)."""
    u = reduce_phase(s, omega_T)
    if u <= math.pi:
        return math.cos(u)
    return 0.0


@njit(cache=True, nogil=True)
def W_prime(s, omega_T):
    """``dW/ds``: ``-sin`` inside the pulse ``(0, pi)``, ``0`` in the rest window."""
    u = reduce_phase(s, omega_T)
    if 0.0 < u < math.pi:
        return -math.sin(u)
    return 0.0


@njit(cache=True, nogil=True)
def map_step(theta, v, gamma, e, omega_T):
    """One iterate of eq. 13 with the rest and ride rules: ``(theta', v', kind)``.

    ``theta`` is in ``[0, omega_T)``; kind 0 = ordinary impact, 1 = relaunch at the tap start
    after coming to rest, 2 = relaunch at the tap end after riding the floor down.
    """
    if theta >= math.pi and e < 1.0 and theta + v / (1.0 - e) < omega_T:
        return 0.0, gamma, RELAUNCH_TAP_START
    # Reducing every iterate keeps theta accurate however many periods have passed.
    s = reduce_phase(theta + v, omega_T)
    if s <= math.pi:
        v_next = e * v + gamma * math.cos(s)
        if v_next <= V_RIDE:
            return reduce_phase(math.pi, omega_T), e * gamma / (1.0 + e), RELAUNCH_TAP_END
        return s, v_next, ORDINARY
    return s, e * v, ORDINARY


@njit(cache=True, nogil=True)
def _orbit_into(theta, v, gamma, e, omega_T, out_theta, out_v):
    for k in range(out_theta.shape[0]):
        theta, v, _ = map_step(theta, v, gamma, e, omega_T)
        out_theta[k] = theta
        out_v[k] = v


@njit(cache=True, nogil=True)
def _orbit_block4(i, theta0, v0, gamma, e, omega_T, out_theta, out_v):
    """Rows ``i .. i+3`` interleaved: one orbit is a chain of dependent latencies (``cos``,
    the division in ``reduce_phase``), four independent ones fill the pipeline (~3x faster)."""
    t0, t1, t2, t3 = theta0[i], theta0[i + 1], theta0[i + 2], theta0[i + 3]
    w0, w1, w2, w3 = v0[i], v0[i + 1], v0[i + 2], v0[i + 3]
    for k in range(out_theta.shape[1]):
        t0, w0, _ = map_step(t0, w0, gamma[i], e[i], omega_T[i])
        t1, w1, _ = map_step(t1, w1, gamma[i + 1], e[i + 1], omega_T[i + 1])
        t2, w2, _ = map_step(t2, w2, gamma[i + 2], e[i + 2], omega_T[i + 2])
        t3, w3, _ = map_step(t3, w3, gamma[i + 3], e[i + 3], omega_T[i + 3])
        out_theta[i, k], out_theta[i + 1, k] = t0, t1
        out_theta[i + 2, k], out_theta[i + 3, k] = t2, t3
        out_v[i, k], out_v[i + 1, k], out_v[i + 2, k], out_v[i + 3, k] = w0, w1, w2, w3


@njit(cache=True, nogil=True, parallel=True)
def _orbits(theta0, v0, gamma, e, omega_T, out_theta, out_v):
    nblocks = gamma.shape[0] // 4
    for b in prange(nblocks):
        _orbit_block4(4 * b, theta0, v0, gamma, e, omega_T, out_theta, out_v)
    for i in range(4 * nblocks, gamma.shape[0]):
        _orbit_into(theta0[i], v0[i], gamma[i], e[i], omega_T[i], out_theta[i], out_v[i])


@njit(cache=True, nogil=True)
def qr_step(a0, a1, b0, b1, k, e):
    """Apply the Jacobian ``[[1, 1], [k, e + k]]`` (``k = gamma W'``) to the orthonormal frame
    ``(a, b)``, re-orthonormalise it (Gram-Schmidt); return the frame and R's diagonal."""
    ja0, ja1 = a0 + a1, k * a0 + (e + k) * a1
    jb0, jb1 = b0 + b1, k * b0 + (e + k) * b1
    r11 = math.hypot(ja0, ja1)
    a0, a1 = ja0 / r11, ja1 / r11
    r12 = a0 * jb0 + a1 * jb1
    jb0 -= r12 * a0
    jb1 -= r12 * a1
    r22 = math.hypot(jb0, jb1)
    return a0, a1, jb0 / r22, jb1 / r22, r11, r22


@njit(cache=True, nogil=True)
def _lyapunov_one(theta, v, gamma, e, omega_T, n, transient):
    """Both exponents per iterate by Gram-Schmidt QR of the Jacobian products."""
    for _ in range(transient):
        theta, v, _ = map_step(theta, v, gamma, e, omega_T)
    # Columns (a, b) of Q: an orthonormal tangent frame.
    a0, a1, b0, b1 = 1.0, 0.0, 0.0, 1.0
    s1 = 0.0
    s2 = 0.0
    for _ in range(n):
        theta, v, kind = map_step(theta, v, gamma, e, omega_T)
        if kind != ORDINARY:
            return -np.inf, -np.inf
        k = gamma * W_prime(theta, omega_T)
        a0, a1, b0, b1, r11, r22 = qr_step(a0, a1, b0, b1, k, e)
        s1 += math.log(r11)
        s2 += math.log(r22)
    return s1 / n, s2 / n


@njit(cache=True, nogil=True, parallel=True)
def _lyapunovs(theta0, v0, gamma, e, omega_T, n, transient, out1, out2):
    for i in prange(gamma.shape[0]):
        out1[i], out2[i] = _lyapunov_one(theta0[i], v0[i], gamma[i], e[i], omega_T[i],
                                         n, transient)


def _check_array(name, arr, lo, hi, lo_open=False, hi_open=True):
    bad = ~np.isfinite(arr) | (arr <= lo if lo_open else arr < lo)
    if hi is not None:
        bad |= arr >= hi if hi_open else arr > hi
    if bad.any():
        raise ValueError(f"{name} = {checks.shown(arr[bad].flat[0])} is outside the allowed "
                         f"range {checks.allowed_range(lo, hi, lo_open, hi_open)}")


def _prepare(gamma, e, omega_T, theta0, v0):
    """Validate and broadcast the parameters; return flat float arrays and the batch shape."""
    arrays = [np.asarray(x, dtype=float) for x in (gamma, e, omega_T, theta0)]
    physical = v0 is None
    arrays.append(np.asarray(0.0 if physical else v0, dtype=float))
    try:
        b = np.broadcast_arrays(*arrays)
    except ValueError as exc:
        raise ValueError(f"gamma, e, omega_T, theta0, v0 do not broadcast: {exc}") from None
    shape = b[0].shape
    g, ee, wT, th, vv = (np.ascontiguousarray(x).ravel() for x in b)
    _check_array("gamma", g, 0.0, None)
    _check_array("e", ee, 0.0, 1.0, lo_open=True, hi_open=False)
    # tau_r = 0 gives omega_T = pi up to rounding (2 pi f * pi/omega can land an ulp below pi).
    wT = np.where(np.abs(wT - math.pi) <= 1e-12 * math.pi, np.maximum(wT, math.pi), wT)
    _check_array("omega_T", wT, math.pi, None)
    if physical:
        if np.any(th != 0.0):
            raise ValueError("theta0 must be 0 when v0 is None (the physical start is a ball "
                             "at rest on the floor at a tap start); give v0 to start elsewhere")
        vv = g.copy()
    _check_array("v0", vv, 0.0, None)
    bad = ~np.isfinite(th) | (th < 0.0) | (th >= wT)
    if bad.any():
        raise ValueError(f"theta0 = {checks.shown(th[bad][0])} is outside the allowed range "
                         "[0, omega_T)")
    return g, ee, wT, th, vv, shape


def impact_map_orbit(gamma, e, omega_T, n, theta0=0.0, v0=None):
    """``n`` iterates ``(theta, v)`` of the impact map (eqs. 13-14) after the start.

    Scalars give 1-D arrays of length ``n``; array-like ``gamma`` (with ``e``, ``omega_T``,
    ``theta0``, ``v0`` broadcast against it) gives arrays of shape ``(*gamma.shape, n)``, one row
    per parameter value, computed in parallel.  ``theta`` is in ``[0, omega_T)``.  ``v0=None`` is
    the physical start, at rest on the floor at a tap start: ``(theta, v) = (0, gamma)``.
    """
    n = checks.integer("n", n, 0)
    g, ee, wT, th, vv, shape = _prepare(gamma, e, omega_T, theta0, v0)
    out_theta = np.empty((g.size, n))
    out_v = np.empty((g.size, n))
    _orbits(th, vv, g, ee, wT, out_theta, out_v)
    if not np.isfinite(out_v).all():
        raise SimulationError("impact map overflowed: v is not finite (gamma too large)")
    return out_theta.reshape(shape + (n,)), out_v.reshape(shape + (n,))


def impact_map_jacobian(theta_next, gamma, e, omega_T):
    """Jacobian ``d(theta', v')/d(theta, v)`` of an ordinary impact landing at ``theta_next``.

    ``[[1, 1], [gamma W'(theta'), e + gamma W'(theta')]]``, determinant ``e``.  (A relaunch,
    kind 1 or 2 of ``map_step``, has the zero Jacobian instead.)
    """
    k = gamma * W_prime(float(theta_next), float(omega_T))
    return np.array([[1.0, 1.0], [k, e + k]])


def impact_map_lyapunov(gamma, e, omega_T, n, theta0=0.0, v0=None,
                        transient=LYAPUNOV_TRANSIENT):
    """Both Lyapunov exponents ``(l1, l2)`` per iterate over ``n`` iterates after ``transient``.

    Computed by QR (Gram-Schmidt) of the Jacobian products; ``l1 + l2 = ln e`` on orbits that
    never come to rest.  An orbit that relaunches in the window is locked (zero Jacobian): both
    exponents are ``-inf``, never NaN.  Vectorised over the parameters like ``impact_map_orbit``.
    """
    n = checks.integer("n", n, 1)
    transient = checks.integer("transient", transient, 0)
    g, ee, wT, th, vv, shape = _prepare(gamma, e, omega_T, theta0, v0)
    l1 = np.empty(g.size)
    l2 = np.empty(g.size)
    _lyapunovs(th, vv, g, ee, wT, n, transient, l1, l2)
    if np.isnan(l1).any() or np.isnan(l2).any():
        raise SimulationError("impact map Lyapunov exponents are NaN (gamma too large?)")
    if shape == ():
        return float(l1[0]), float(l2[0])
    return l1.reshape(shape), l2.reshape(shape)
