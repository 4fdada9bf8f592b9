"""The reduced model (eqs. 10-11) integrated piecewise exactly: no time step (``docs/physics.md``,
"The exact integrators").

Eq. 10 is one ball (mass ``Mb = N^2 m``, gravity ``gb = g/N``) on the floor spring; the other
closures of ``tapcore.closures`` give other balls (mass, gravity, spring).  In the overlap
``x = r - (Y - y0)`` it reads ``x'' = y0''(t) + gb - F/Mb``, and ``F`` is piecewise linear in
``x``: zero in flight, ``k (x - x_o)`` on a branch of the contact law.  Between events
``y0'' = -a omega^2 sin(omega u)`` (pulse) or ``0`` (rest), so each piece has a closed form::

    flight:  x = c0 + c1 tau + gb tau^2/2 + a sin(omega u)                  (P = a in the pulse)
    spring:  x = x_o + gb/w^2 + P sin(omega u) + A cos(w tau) + B sin(w tau),
             w^2 = k/Mb,  P = -a omega^2/(w^2 - omega^2)

The events that end a piece are located as roots of these closed forms by ``tapcore.roots``
(first crossing, with bounds that no crossing between samples escapes, then safeguarded Newton
to round-off).  They are exactly the kinks that cost velocity Verlet an order:

- law A (Walton-Braun): contact onset ``x = 0``; loading -> unloading at ``x' = 0`` (``a_max``
  set, the loss ``(1 - K1/K2) K1 (a_max^2 - a_old^2)/2`` booked); the force reaching zero at
  ``x = a_res``; reloading at ``x = a_res`` (K2 line) and at ``x = a_max`` (K1 line); the contact
  opening at ``x = 0``, where ``a_max`` is forgotten (the rule of ``tapcore.contact``);
- law B (bilinear): onset, the approach/separation switch at ``x' = 0``, opening.  At a turning
  point where neither branch moves the ball away (``K1 x > Mb (y0'' + gb) > K1 e^2 x``) the
  ball sticks at that overlap and rides with the floor (Filippov sliding) until the floor's
  acceleration frees it; velocity Verlet reaches the same state through its dead band.
- the floor's velocity jumps (tap start and end): segment boundaries, as in the DEM.

A closure may give the ball two restitutions: ``e_kick`` for a contact present at a floor
velocity jump and ``e_land`` for a contact begun in flight (``tapcore.closures``, "column").  The
label is put into use on the loading line only (``_relabel``), so the force never jumps.

The penalty region (overlap above ``config.PENALTY_ONSET r`` while approaching, penalty on) has
no closed form: there the approach is integrated by classical RK4 at 1/50 of the local period
(its fourth-order error is far below the report's smallest error), the turning point located by
bisection on the step length.  Reaching ``x = r`` (the ball through the floor) raises
``SimulationError``.  Floor work is integrated by 8-point Gauss-Legendre on
sub-intervals of ``0.5/max(w, omega)`` (error far below round-off), so ``energy_residual`` checks
the closed forms independently.  Cost: a handful of events per bounce, whatever the stiffness.

A kernel module over 400 lines: the closed-form pieces, the event functions of each contact
mode, their transitions, the penalty region's RK4 and the floor-work quadrature are one numba
kernel (``_segment``) over one piece layout and the ball's constants.
"""

from __future__ import annotations

import math
import time
from collections import namedtuple
from dataclasses import dataclass
from functools import partial

import numpy as np
from numba import njit

from . import balls, config, roots
from .driver import (
    TapState,
    check_state,
    energy_stats,
    floor_impacts,
    iterate,
    simulate,
    tap_samples,
)
from .driver import result as driver_result
from .errors import SimulationError
from .floor import segment_floor, tap_segments
from .params import ColumnParams
from .result import Result

# Piece modes.  Law A: FREE (no history), LOAD (K1 line), UNLOAD (K2 line), FREE_H (inside the
# residual overlap, no force, a_max kept).  Law B: FREE, LOAD = approach (K1), UNLOAD =
# separation (K1 e^2), STUCK.
FREE, LOAD, UNLOAD, FREE_H, STUCK, PEN = 0, 1, 2, 3, 4, 5
MODE_NAMES = ("free", "load", "unload", "free-residual", "stuck", "penalty")

#: The ball's constants (the kernels' ``ball``): the closure's mass and gravity (eq. 10's:
#: ``N^2 m``, ``g/N``), radius, the floor spring's loading ``K1``, unloading ``K2`` (law A) and
#: separating ``K_sep`` (law B: ``K1 e^2``) stiffnesses of a kick (a contact present at a floor
#: velocity jump) and ``K2_land``, ``K_sep_land`` of a landing (a contact begun in flight), the
#: law's code, the tap's ``a`` and ``omega``, the overlap ``x_limit`` where a piece must stop
#: (the penalty onset, or ``r``), the penalty switch and its onset ``s_p``.  All floats, so numba
#: types it as one tuple of doubles.
Ball = namedtuple("Ball", ["mass", "gravity", "r", "K1", "K2", "K_sep", "K2_land", "K_sep_land",
                           "law", "a", "omega", "x_limit", "penalty", "s_p"])
_LAW_WB, _LAW_B = 0, 1

#: ``ball_state`` (the kernels' mutable state): lab height ``Y``, velocity ``V``, contact mode,
#: ``a_max``, the stuck overlap ``x_stuck``, the unloading stiffnesses in use (``K2``, ``K_sep``:
#: the kick's or the landing's) and the contact's restitution label in use and pending (``KICK``
#: or ``LAND``, see ``_relabel``).
_Y, _V, _MODE, _AMAX, _XS, _K2, _KSEP, _LABEL, _PEND = range(9)
LAND, KICK = 0, 1
#: ``tally`` (what a run accumulates): floor work, its absolute value, dissipated energy, the
#: largest overlap, the number of pieces.
_W, _WABS, _DISS, _XMAX, _NPIECE = range(5)

# Kernel status codes.
_OK, _FULL, _LIMIT, _STALL = 0, 1, 2, 3

#: Events allowed in one segment before the run is declared stalled (a law-B ball settling on
#: the floor needs ~w tau_r/pi; this is 1e4 times that at the defaults).
MAX_PIECES_PER_SEGMENT = 2_000_000

_GL_X = np.array([-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                  -0.1834346424956498, 0.1834346424956498, 0.5255324099163290,
                  0.7966664774136267, 0.9602898564975363])
_GL_W = np.array([0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                  0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                  0.2223810344533745, 0.1012285362903763])


# ----------------------------------------------------------------------------- closed forms
@njit(cache=True, nogil=True)
def _spring(mode, ball_state, ball):
    """``(k, x_o)`` of the branch of ``mode`` (``k = 0`` in flight or stuck)."""
    if mode == LOAD:
        return ball.K1, 0.0
    if mode == UNLOAD:
        if ball.law == _LAW_WB:
            return ball_state[_K2], ball_state[_AMAX] * (1.0 - ball.K1 / ball_state[_K2])
        return ball_state[_KSEP], 0.0
    return 0.0, 0.0


@njit(cache=True, nogil=True)
def _piece(mode, x, xd, u_s, pulse, ball_state, ball, pc):
    """Fill ``pc = [c0, c1, c2, P, A, B, w, u_s, a_p]`` for a piece starting at ``(x, x')``."""
    a_p = ball.a if pulse else 0.0
    om, gb = ball.omega, ball.gravity
    k, xo = _spring(mode, ball_state, ball)
    c0 = c1 = c2 = P = A = B = w = 0.0
    if mode == STUCK:
        c0 = x
    elif k == 0.0:
        c0 = x - a_p * math.sin(om * u_s)
        c1 = xd - a_p * om * math.cos(om * u_s)
        c2 = 0.5 * gb
        P = a_p
    else:
        w = math.sqrt(k / ball.mass)
        P = -a_p * om * om / (w * w - om * om)
        c0 = xo + gb / (w * w)
        A = x - c0 - P * math.sin(om * u_s)
        B = (xd - P * om * math.cos(om * u_s)) / w
    pc[0], pc[1], pc[2], pc[3], pc[4], pc[5], pc[6], pc[7], pc[8] = c0, c1, c2, P, A, B, w, u_s, a_p


@njit(cache=True, nogil=True)
def _x(pc, tau, om):
    """``(x, x', x'')`` of the piece at ``tau`` after its start."""
    c0, c1, c2, P, A, B, w, u_s = pc[0], pc[1], pc[2], pc[3], pc[4], pc[5], pc[6], pc[7]
    s = om * (u_s + tau)
    sn, cs = math.sin(s), math.cos(s)
    wc, ws = math.cos(w * tau), math.sin(w * tau)
    x = c0 + tau * (c1 + c2 * tau) + P * sn + A * wc + B * ws
    xd = c1 + 2.0 * c2 * tau + P * om * cs + w * (B * wc - A * ws)
    xdd = 2.0 * c2 - P * om * om * sn - w * w * (A * wc + B * ws)
    return x, xd, xdd


@njit(cache=True, nogil=True)
def _layout(pc, kind, target, om, lay):
    """The event function of ``kind`` in ``tapcore.roots``' layout (``lay`` rows: poly,
    freq, ca, sb, scratch); returns ``(n, target)``.  Kind 0 is ``x - target``, 1 is ``x'``,
    2 the stuck ball's free acceleration ``y0'' + target`` (target ``= gb - k x_s/Mb``)."""
    poly, freq, ca, sb = lay[0], lay[1], lay[2], lay[3]
    n = 0
    if kind == 2:
        poly[0] = poly[1] = poly[2] = 0.0
        amp = -pc[8] * om * om
        freq[0], ca[0], sb[0] = om, amp * math.sin(om * pc[7]), amp * math.cos(om * pc[7])
        return 1, -target
    poly[0], poly[1], poly[2] = pc[0], pc[1], pc[2]
    if pc[6] > 0.0:
        freq[n], ca[n], sb[n] = pc[6], pc[4], pc[5]
        n += 1
    if pc[3] != 0.0:
        freq[n], ca[n], sb[n] = om, pc[3] * math.sin(om * pc[7]), pc[3] * math.cos(om * pc[7])
        n += 1
    if kind == 1:
        scratch = lay[4]
        roots.derivative(poly, freq, ca, sb, n, scratch, ca, sb)
        poly[0], poly[1], poly[2] = scratch[0], scratch[1], scratch[2]
    return n, target


@njit(cache=True, nogil=True)
def _first_crossing(pc, kind, target, s, tau_max, ts, om, lay):
    """First ``tau`` in ``(0, tau_max]`` where event ``kind`` crosses (``tapcore.roots``)."""
    n, target = _layout(pc, kind, target, om, lay)
    return roots.first_crossing(lay[0], lay[1], lay[2], lay[3], n, target, s, tau_max, ts,
                                pc[7], 0.0, False)


# ----------------------------------------------------------------------------- the kernel
@njit(cache=True, nogil=True)
def _events(mode, ball_state, ball, ev_kind, ev_target, ev_s):
    """The event functions that can end a piece of ``mode``; returns their number."""
    wb = ball.law == _LAW_WB
    if mode == FREE:
        ev_kind[0], ev_target[0], ev_s[0] = 0, 0.0, 1.0
        return 1
    if mode == LOAD:
        ev_kind[0], ev_target[0], ev_s[0] = 1, 0.0, -1.0
        ev_kind[1], ev_target[1], ev_s[1] = 0, ball.x_limit, 1.0
        return 2
    if mode == UNLOAD and wb:
        a_res = ball_state[_AMAX] * (1.0 - ball.K1 / ball_state[_K2])
        ev_kind[0], ev_target[0], ev_s[0] = 0, ball_state[_AMAX], 1.0
        ev_kind[1], ev_target[1], ev_s[1] = 0, a_res, -1.0
        return 2
    if mode == UNLOAD:
        ev_kind[0], ev_target[0], ev_s[0] = 0, 0.0, -1.0
        ev_kind[1], ev_target[1], ev_s[1] = 1, 0.0, 1.0
        return 2
    if mode == FREE_H:
        ev_kind[0], ev_target[0], ev_s[0] = 0, ball_state[_AMAX] * (1.0 - ball.K1 / ball_state[_K2]), 1.0
        ev_kind[1], ev_target[1], ev_s[1] = 0, 0.0, -1.0
        return 2
    xs = ball_state[_XS]
    ev_kind[0], ev_target[0], ev_s[0] = 2, ball.gravity - ball.K1 * xs / ball.mass, 1.0
    ev_kind[1], ev_target[1], ev_s[1] = 2, ball.gravity - ball_state[_KSEP] * xs / ball.mass, -1.0
    return 2


@njit(cache=True, nogil=True)
def _turn_b(x, acc0, ball_state, ball, leaving_load):
    """Law B at ``x' = 0``: the branch that moves the ball away, or STUCK if neither does."""
    q_load = acc0 + ball.gravity - ball.K1 * x / ball.mass
    q_sep = acc0 + ball.gravity - ball_state[_KSEP] * x / ball.mass
    if leaving_load:
        return UNLOAD if q_sep < 0.0 else STUCK
    return LOAD if q_load > 0.0 else STUCK


@njit(cache=True, nogil=True)
def _classify(x, xd, acc0, ball_state, ball):
    """The mode of a state met at a segment start (or a fresh start)."""
    if x <= 0.0:
        ball_state[_AMAX] = 0.0
        return FREE
    if ball.law == _LAW_WB:
        a_max = ball_state[_AMAX]
        if x < a_max * (1.0 - ball.K1 / ball_state[_K2]):
            return FREE_H
        if x < a_max or xd < 0.0:
            return UNLOAD
        if xd > 0.0 or acc0 + ball.gravity - ball.K1 * x / ball.mass > 0.0:
            return _loading(x, ball)
        ball_state[_AMAX] = x
        return UNLOAD
    if xd > 0.0:
        return _loading(x, ball)
    if xd < 0.0:
        return UNLOAD
    mode = _turn_b(x, acc0, ball_state, ball, True)
    if mode == STUCK:
        mode = _turn_b(x, acc0, ball_state, ball, False)
    return _loading(x, ball) if mode == LOAD else mode


@njit(cache=True, nogil=True)
def _force(mode, x, acc0, ball_state, ball):
    if mode == STUCK:
        return ball.mass * (acc0 + ball.gravity)
    k, xo = _spring(mode, ball_state, ball)
    return k * (x - xo)


@njit(cache=True, nogil=True)
def _work(pc, mode, tau_end, pulse, ball_state, ball):
    """Floor work ``int F v0 dt`` over the piece (Gauss-Legendre), and its absolute value."""
    if not pulse or mode == FREE or mode == FREE_H or tau_end <= 0.0:
        return 0.0, 0.0
    om, a = ball.omega, ball.a
    n = math.ceil(tau_end * max(pc[6], om) / 0.5)
    hw = 0.5 * tau_end / n
    W = 0.0
    Wabs = 0.0
    for i in range(n):
        mid = (2 * i + 1) * hw
        part = 0.0
        for q in range(8):
            tau = mid + hw * _GL_X[q]
            x = _x(pc, tau, om)[0]
            _, v0, acc0 = segment_floor(True, pc[7] + tau, a, om)
            part += _GL_W[q] * _force(mode, x, acc0, ball_state, ball) * v0
        W += hw * part
        Wabs += abs(hw * part)
    return W, Wabs


@njit(cache=True, nogil=True)
def _dissipate(mode, x_start, x_end, ball_state, ball):
    """Loss on a loading piece: law A the area between the K1 and K2 lines, law B
    ``kappa eps (x_end^2 - x_start^2)``."""
    if mode != LOAD:
        return 0.0
    K1 = ball.K1
    if ball.law == _LAW_WB:
        return 0.5 * (1.0 - K1 / ball_state[_K2]) * K1 * (x_end * x_end - x_start * x_start)
    return 0.5 * (K1 - ball_state[_KSEP]) * (x_end * x_end - x_start * x_start)


@njit(cache=True, nogil=True)
def _elastic(mode, x, ball_state, ball):
    """Recoverable elastic energy of the contact at overlap ``x`` in ``mode``."""
    if x <= 0.0 or mode == FREE or mode == FREE_H:
        return 0.0
    if ball.law == _LAW_B:
        return 0.5 * ball_state[_KSEP] * x * x
    K2 = ball_state[_K2]
    a_max = max(ball_state[_AMAX], x) if mode == LOAD or mode == PEN else ball_state[_AMAX]
    xr = x - a_max * (1.0 - ball.K1 / K2)
    return 0.5 * K2 * xr * xr if xr > 0.0 else 0.0


@njit(cache=True, nogil=True)
def _relabel(mode, x, ball_state, ball, tally):
    """Put the pending restitution (kick or landing) into use, on the loading line only.

    There the unloading line through ``(a_max, K1 a_max)`` is not drawn yet, so the force stays
    continuous; the loss booked for the loading so far (the area between the K1 line and the old
    unloading line) changes by the change of the recoverable energy, which is booked with it.
    On an unloading line, or stuck, the label waits for the next loading.
    """
    if ball_state[_LABEL] == ball_state[_PEND] or not (mode == LOAD or mode == PEN):
        return
    old = _elastic(mode, x, ball_state, ball)
    kick = ball_state[_PEND] == KICK
    ball_state[_K2] = ball.K2 if kick else ball.K2_land
    ball_state[_KSEP] = ball.K_sep if kick else ball.K_sep_land
    ball_state[_LABEL] = ball_state[_PEND]
    tally[_DISS] += old - _elastic(mode, x, ball_state, ball)


@njit(cache=True, nogil=True)
def _loading(x, ball):
    """LOAD, or PEN once the overlap is past the penalty onset (penalty on)."""
    return PEN if ball.penalty > 0.0 and x >= ball.s_p * ball.r else LOAD


@njit(cache=True, nogil=True)
def _pen_rhs(x, xd, u, pulse, ball):
    """Eq. 10 with the penalty of ``tapcore.contact`` (approach on the K1 line): ``x''``, the
    penalty's extra power (dissipated) and the floor's power."""
    r, sp, K1 = ball.r, ball.s_p, ball.K1
    _, v0, acc0 = segment_floor(pulse, u, ball.a, ball.omega)
    s = x / r
    z = (s - sp) / (1.0 - s) if s > sp else 0.0
    F = K1 * x * (1.0 + z * z)
    return acc0 + ball.gravity - F / ball.mass, K1 * x * z * z * xd, F * v0


@njit(cache=True, nogil=True)
def _rk4(x, xd, D, W, u, h, pulse, ball):
    """One classical Runge-Kutta step of ``(x, x', D, W)``."""
    a1, d1, w1 = _pen_rhs(x, xd, u, pulse, ball)
    x2, v2 = x + 0.5 * h * xd, xd + 0.5 * h * a1
    a2, d2, w2 = _pen_rhs(x2, v2, u + 0.5 * h, pulse, ball)
    x3, v3 = x + 0.5 * h * v2, xd + 0.5 * h * a2
    a3, d3, w3 = _pen_rhs(x3, v3, u + 0.5 * h, pulse, ball)
    x4, v4 = x + h * v3, xd + h * a3
    a4, d4, w4 = _pen_rhs(x4, v4, u + h, pulse, ball)
    return (x + h * (xd + 2.0 * v2 + 2.0 * v3 + v4) / 6.0,
            xd + h * (a1 + 2.0 * a2 + 2.0 * a3 + a4) / 6.0,
            D + h * (d1 + 2.0 * d2 + 2.0 * d3 + d4) / 6.0,
            W + h * (w1 + 2.0 * w2 + 2.0 * w3 + w4) / 6.0)


@njit(cache=True, nogil=True)
def _pen_step(x, u, pulse, ball):
    """RK4 step inside the penalty region: 1/50 of the local period (and of the pulse's)."""
    r, sp, K1 = ball.r, ball.s_p, ball.K1
    s = min(x / r, 1.0 - 1e-12)
    z = max(s - sp, 0.0) / (1.0 - s)
    k_loc = K1 * (1.0 + z * z) + K1 * x * 2.0 * z * (1.0 - sp) / ((1.0 - s) ** 2 * r)
    h = 0.02 / math.sqrt(k_loc / ball.mass)
    if pulse:
        h = min(h, 0.02 / ball.omega)
    return h


@njit(cache=True, nogil=True)
def _pen_piece(ball_state, ball, tally, pulse, u, u_end, x, xd, rec_u, rec_Y, jr):
    """Integrate the approach inside the penalty region (RK4, no closed form) until ``x' = 0``
    (located by bisection on the step length) or ``u_end``.  Returns ``(status, u, x, x', jr,
    turned)``."""
    r, a, om = ball.r, ball.a, ball.omega
    D = 0.0
    W = 0.0
    x0 = x
    for _ in range(10_000_000):
        h = min(_pen_step(x, u, pulse, ball), u_end - u)
        x1, v1, D1, W1 = _rk4(x, xd, D, W, u, h, pulse, ball)
        turned = v1 <= 0.0
        if turned:
            lo, hi = 0.0, h
            for _ in range(100):
                mid = 0.5 * (lo + hi)
                if _rk4(x, xd, D, W, u, mid, pulse, ball)[1] <= 0.0:
                    hi = mid
                else:
                    lo = mid
                if hi - lo <= 4e-16 * (u + h):
                    break
            h = hi
            x1, v1, D1, W1 = _rk4(x, xd, D, W, u, h, pulse, ball)
        if x1 >= r or not math.isfinite(x1):
            return _LIMIT, u + h, x1, v1, jr, False
        while jr < rec_u.shape[0] and rec_u[jr] <= u + h:
            xr = _rk4(x, xd, D, W, u, rec_u[jr] - u, pulse, ball)[0]
            rec_Y[jr] = r + segment_floor(pulse, rec_u[jr], a, om)[0] - xr
            jr += 1
        x, xd, D, W, u = x1, v1, D1, W1, u + h
        if turned or u >= u_end:
            break
    tally[_DISS] += D + _dissipate(LOAD, x0, x, ball_state, ball)
    tally[_W] += W
    tally[_WABS] += abs(W)
    tally[_NPIECE] += 1.0
    tally[_XMAX] = max(tally[_XMAX], x)
    ball_state[_AMAX] = max(ball_state[_AMAX], x)
    return _OK, u, x, xd, jr, turned


@njit(cache=True, nogil=True)
def _segment(ball_state, ball, tally, pulse, u_from, u_end, fresh, t_base, rec_u, rec_Y, jr,
             imp, nimp):
    """Advance ``ball_state`` from tap time ``u_from`` to ``u_end`` within one segment.

    Samples ``rec_Y[j] = Y(rec_u[j])`` for ``rec_u`` in ``(u, u_end]`` from index ``jr``;
    floor contacts that open go to ``imp``.  Returns ``(status, u, jr, nimp)``; status
    ``_FULL`` means ``imp`` is full: call again from ``u`` with ``fresh=False``.
    """
    r, om, a = ball.r, ball.omega, ball.a
    pc = np.empty(9)
    ev_kind = np.empty(2, np.int64)
    ev_target = np.empty(2)
    ev_s = np.empty(2)
    lay = np.empty((5, 3))
    u = u_from
    y0, v0, acc0 = segment_floor(pulse, u, a, om)
    x, xd = r - (ball_state[_Y] - y0), v0 - ball_state[_V]
    mode = int(ball_state[_MODE])
    if fresh:
        mode = _classify(x, xd, acc0, ball_state, ball)
        if mode == STUCK:
            ball_state[_XS] = x
        if x > 0.0 and ball.a > 0.0:  # a contact meets the floor's velocity jump: a kick
            ball_state[_PEND] = KICK
            _relabel(mode, x, ball_state, ball, tally)
    for _ in range(MAX_PIECES_PER_SEGMENT):
        if mode == PEN:
            status, u, x, xd, jr, turned = _pen_piece(ball_state, ball, tally, pulse, u, u_end,
                                                      x, xd, rec_u, rec_Y, jr)
            y0, v0, acc0 = segment_floor(pulse, u, a, om)
            ball_state[_Y], ball_state[_V] = r + y0 - x, v0 - xd
            if status != _OK or not turned:
                ball_state[_MODE] = mode
                return status, u, jr, nimp
            mode, status = _transition(LOAD, 0, x, acc0, ball_state, ball)
            ball_state[_MODE] = mode
            continue
        _piece(mode, x, xd, u, pulse, ball_state, ball, pc)
        w = pc[6]
        fast = max(w, om if pulse else 0.0)
        ts = 0.25 / fast if fast > 0.0 else u_end - u
        tau_max = u_end - u
        ne = _events(mode, ball_state, ball, ev_kind, ev_target, ev_s)
        # search every event over a growing horizon, so that one that never fires is not
        # scanned across the whole segment before one that fires soon
        horizon = min(tau_max, 64.0 * ts)
        while True:
            tau, which = horizon, -1
            for i in range(ne):
                ti = _first_crossing(pc, ev_kind[i], ev_target[i], ev_s[i], tau, ts, om, lay)
                if ti == roots.STALLED:
                    ball_state[_MODE] = mode
                    return _STALL, u, jr, nimp
                if ti >= 0.0 and (which < 0 or ti < tau):
                    tau, which = ti, i
            if which >= 0 or horizon >= tau_max:
                break
            horizon = min(tau_max, 8.0 * horizon)
        x1, xd1, _ = _x(pc, tau, om)
        u1 = u + tau if which >= 0 else u_end
        while jr < rec_u.shape[0] and rec_u[jr] <= u1:
            xr = _x(pc, rec_u[jr] - u, om)[0]
            rec_Y[jr] = r + segment_floor(pulse, rec_u[jr], a, om)[0] - xr
            jr += 1
        dW, dWabs = _work(pc, mode, tau, pulse, ball_state, ball)
        tally[_W] += dW
        tally[_WABS] += dWabs
        tally[_NPIECE] += 1.0
        if mode == LOAD:
            x_from = x if ball.law == _LAW_B else ball_state[_AMAX]
            tally[_DISS] += _dissipate(mode, x_from, x1, ball_state, ball)
            if ball.law == _LAW_WB:
                ball_state[_AMAX] = max(ball_state[_AMAX], x1)
        tally[_XMAX] = max(tally[_XMAX], x1)
        y0, v0, acc0 = segment_floor(pulse, u1, a, om)
        ball_state[_Y], ball_state[_V] = r + y0 - x1, v0 - xd1
        x, xd, u = x1, xd1, u1
        if which < 0:
            ball_state[_MODE] = mode
            return _OK, u, jr, nimp
        if mode == FREE:  # a contact begun in flight: a landing
            ball_state[_PEND] = LAND
        mode, status = _transition(mode, which, x, acc0, ball_state, ball)
        _relabel(mode, x, ball_state, ball, tally)
        if status != _OK:
            ball_state[_MODE] = mode
            return status, u, jr, nimp
        if mode == FREE and (ball_state[_MODE] < 0.0):
            imp[nimp, 0] = t_base + u
            imp[nimp, 1] = om * u
            imp[nimp, 2] = ball_state[_V]
            nimp += 1
            ball_state[_MODE] = 0.0
            if nimp == imp.shape[0]:
                ball_state[_MODE] = mode
                return _FULL, u, jr, nimp
        ball_state[_MODE] = mode
    return _STALL, u, jr, nimp


@njit(cache=True, nogil=True)
def _transition(mode, which, x, acc0, ball_state, ball):
    """The mode after event ``which`` of ``mode``; marks an opened contact by
    ``ball_state[_MODE] = -1``.  Returns ``(mode, status)``."""
    wb = ball.law == _LAW_WB
    if mode == FREE:
        ball_state[_AMAX] = 0.0
        return LOAD, _OK
    if mode == LOAD:
        if which == 1:
            return (PEN, _OK) if ball.penalty > 0.0 else (LOAD, _LIMIT)
        if wb:
            ball_state[_AMAX] = x
            return UNLOAD, _OK
        nxt = _turn_b(x, acc0, ball_state, ball, True)
        ball_state[_XS] = x
        return nxt, _OK
    if mode == UNLOAD and wb:
        if which == 0:
            return _loading(x, ball), _OK
        if ball_state[_AMAX] * (1.0 - ball.K1 / ball_state[_K2]) <= 0.0:  # e = 1: no residual overlap
            ball_state[_AMAX] = 0.0
            ball_state[_MODE] = -1.0
            return FREE, _OK
        return FREE_H, _OK
    if mode == UNLOAD:
        if which == 0:
            ball_state[_MODE] = -1.0
            return FREE, _OK
        ball_state[_XS] = x
        nxt = _turn_b(x, acc0, ball_state, ball, False)
        return (_loading(x, ball) if nxt == LOAD else nxt), _OK
    if mode == FREE_H:
        if which == 0:
            return UNLOAD, _OK
        ball_state[_AMAX] = 0.0
        ball_state[_MODE] = -1.0
        return FREE, _OK
    # STUCK: freed by the floor's acceleration
    return (_loading(x, ball) if which == 0 else UNLOAD), _OK


# ----------------------------------------------------------------------------- the driver
@dataclass(kw_only=True)
class ReducedExactState(TapState):
    """State at a tap start ``t = k T``: ball height ``Y`` and velocity ``V`` (lab frame), the
    contact's mode (``MODE_NAMES``), ``a_max`` and, if stuck, its overlap ``x_stuck``; the
    ``closure`` it belongs to, and its contact's restitution ``label`` in use and ``pending``
    (``KICK`` or ``LAND``, see ``_relabel``)."""

    model: str = "reduced-exact"
    Y: float
    V: float
    mode: int
    a_max: float
    x_stuck: float = 0.0
    closure: str = "paper"
    label: int = KICK
    pending: int = KICK


def _q_vector(p: ColumnParams, b: balls.Ball) -> Ball:
    """The kernel's constants for the ball ``b`` of a closure."""
    return Ball(mass=b.mass, gravity=b.gravity, r=p.r, K1=b.k, K2=b.k / b.e_kick**2,
                K_sep=b.k * b.e_kick**2, K2_land=b.k / b.e_land**2, K_sep_land=b.k * b.e_land**2,
                law=float(_LAW_WB if p.contact_law == "walton-braun" else _LAW_B), a=p.a,
                omega=p.omega, x_limit=(config.PENALTY_ONSET if p.penalty else 1.0) * p.r,
                penalty=1.0 if p.penalty else 0.0, s_p=config.PENALTY_ONSET)


def _check_resonance(p: ColumnParams, ball: np.ndarray) -> None:
    """The spring pieces' particular solution needs ``w != omega``."""
    unloading = (ball.K2, ball.K2_land) if ball.law == _LAW_WB else (ball.K_sep, ball.K_sep_land)
    for k in {ball.K1, *unloading}:
        w2 = k / ball.mass
        if abs(w2 - p.omega**2) <= 1e-9 * w2:
            raise ValueError(f"integrator 'exact': the contact frequency sqrt(k/M_ball) = "
                             f"{math.sqrt(w2):.6g} rad/s equals omega = {p.omega:.6g} rad/s "
                             f"(resonant closed form); change f or K1 slightly, or use 'verlet'")


def rest_state(p: ColumnParams, closure="paper") -> ReducedExactState:
    """Eq. 11: at rest at the closure's ``Y0`` (the DEM's equilibrium mass centre; the paper's:
    ``Y = ybar_eq/N``), the floor contact loading, a kick's."""
    b = _ball(p, closure)
    return ReducedExactState(k=0, t=0.0, Y=b.Y0, V=0.0, mode=LOAD, a_max=max(0.0, p.r - b.Y0),
                             params=p.values(), closure=b.closure)


def _ball(p: ColumnParams, closure) -> balls.Ball:
    """The ball to run: eq. 10's for ``"paper"``, or a ``Ball`` given (``tapcore.closures.ball``
    makes the other closures'; their calibrations run this module, so it cannot make them)."""
    if isinstance(closure, balls.Ball):
        return closure
    if closure == "paper":
        return balls.paper_ball(p)
    raise ValueError(f"closure = {closure!r}: simulate_reduced_exact takes 'paper' or a Ball "
                     f"(tapcore.closures.ball(params, {closure!r})); tapcore.reduced."
                     f"simulate_reduced takes every closure's name")


def check_closure_of(state, closure: str) -> None:
    """A ball's ``state`` continues only the closure it belongs to (either integrator's; a
    state that names none, one built by hand, continues any)."""
    if getattr(state, "closure", None) not in (None, closure):
        raise ValueError(f"state is a closure={state.closure!r} state; this run has "
                         f"closure={closure!r}")


def _start(p: ColumnParams, b: balls.Ball, state) -> ReducedExactState:
    if state is None:
        return rest_state(p, b)
    state = check_state(state, ReducedExactState, "reduced-exact",
                        "an integrator='exact' reduced run")
    check_closure_of(state, b.closure)
    state.params, state.t = p.values(), state.k * p.T
    return state


def _energy(Y, V, mode, a_max, x, ball, kick):
    """Energy of the ball and of its contact (unloading as a kick's or a landing's)."""
    E = 0.5 * ball.mass * V * V + ball.mass * ball.gravity * Y
    if x <= 0.0 or mode in (FREE, FREE_H):
        return E
    if ball.law == _LAW_WB:
        K2 = ball.K2 if kick else ball.K2_land
        xr = x - a_max * (1.0 - ball.K1 / K2)
        return E + (0.5 * K2 * xr * xr if xr > 0.0 else 0.0)
    return E + 0.5 * (ball.K_sep if kick else ball.K_sep_land) * x * x


def _run(params: ColumnParams, b: balls.Ball, ball: Ball, taps: int, record: tuple,
         record_dt: float, state: ReducedExactState, fresh: bool) -> Result:
    """Advance ``state`` in place by ``taps`` taps (the driver's ``run``)."""
    wall0 = time.perf_counter()
    segs = [(pulse, u0, u1) for pulse, u0, u1, _ in tap_segments(params)]
    kick = state.label == KICK
    ball_state = np.array([state.Y, state.V, float(state.mode), state.a_max, state.x_stuck,
                           ball.K2 if kick else ball.K2_land,
                           ball.K_sep if kick else ball.K_sep_land,
                           float(state.label), float(state.pending)])
    tally = np.array([state.floor_work, 0.0, state.dissipated, max(0.0, params.r - state.Y), 0.0])
    tally0 = tally.copy()
    E0 = _energy(state.Y, state.V, state.mode, state.a_max, params.r - state.Y, ball, kick)
    grids = [np.linspace(u0, u1, max(1, math.ceil((u1 - u0) / record_dt)) + 1)[1:]
             for _, u0, u1 in segs]
    taps_out = [(state.k, state.t, b.scale * state.Y + b.offset, b.scale * state.V)] \
        if fresh else []
    rec_t, rec_Y = ([np.array([state.t])], [np.array([state.Y])]) if record and fresh else \
        ([], [])
    imp = np.empty((256, 3))
    impacts = []
    for n in range(taps):
        k = state.k + n
        t_base = k * params.T
        for (pulse, u0, u1), grid in zip(segs, grids):
            ys = np.empty(grid.shape[0]) if record else np.empty(0)
            _advance_segment(params, ball_state, ball, tally, pulse, u0, u1, t_base,
                             grid if record else np.empty(0), ys, imp, impacts)
            if record:
                rec_t.append(t_base + grid)
                rec_Y.append(ys)
        taps_out.append((k + 1, (k + 1) * params.T, b.scale * ball_state[_Y] + b.offset,
                         b.scale * ball_state[_V]))
    state.k += taps
    state.t = state.k * params.T
    state.Y, state.V = float(ball_state[_Y]), float(ball_state[_V])
    state.mode = int(ball_state[_MODE])
    state.a_max, state.x_stuck = float(ball_state[_AMAX]), float(ball_state[_XS])
    state.label, state.pending = int(ball_state[_LABEL]), int(ball_state[_PEND])
    state.dissipated, state.floor_work = float(tally[_DISS]), float(tally[_W])
    return _result(params, b, state, ball, E0, tally, tally0, taps_out, impacts, record, rec_t,
                   rec_Y, time.perf_counter() - wall0)


def _advance_segment(params, ball_state, ball, tally, pulse, u0, u1, t_base, grid, ys, imp,
                     impacts):
    """One segment of a tap, calling the kernel again whenever its impact buffer fills."""
    u, fresh_seg, jr, nimp = u0, True, 0, 0
    while True:
        status, u, jr, nimp = _segment(ball_state, ball, tally, pulse, u, u1, fresh_seg, t_base,
                                       grid, ys, jr, imp, nimp)
        fresh_seg = False
        if nimp and status in (_OK, _FULL):
            impacts.append(imp[:nimp].copy())
            nimp = 0
        if status == _OK:
            break
        if status != _FULL:
            raise SimulationError(_message(params, status, t_base + u))
    if not np.isfinite(ball_state).all():
        raise SimulationError(f"reduced (exact): NaN or inf by t = {t_base + u:.9g} s")


def _setup(params: ColumnParams, closure):
    b = _ball(params, closure)
    ball = _q_vector(params, b)
    _check_resonance(params, ball)
    return partial(_run, params, b, ball), partial(_start, params, b)


def simulate_reduced_exact(params: ColumnParams, taps: int, *, record=("ybar",), record_dt=None,
                           state=None, closure="paper") -> Result:
    """Eqs. 10-11, piecewise exact (no time step); a ``Result`` with ``model="reduced"``.

    Conventions as ``tapcore.reduced.simulate_reduced``: ``ybar`` and ``tap_samples`` hold ``z``
    and ``dz/dt``; ``floor_impacts.v`` is the ball's lab velocity ``dY/dt`` when a contact opens;
    ``positions`` is ``Y`` (``n x 1``).  Records are on ``ceil(L/record_dt)`` equal intervals of
    each segment (pulse, rest).  ``stats``: ``steps`` (pieces between events), ``wall_s``,
    ``dt = None``, ``max_overlap`` (over ``d``), ``energy_residual`` (as the DEM's).
    ``final_state`` is a ``ReducedExactState`` that ``state=`` continues exactly.
    ``closure``: ``"paper"`` or a ``Ball`` of ``tapcore.closures.ball``.
    """
    run, start = _setup(params, closure)
    return simulate(run, start, params, taps, record, record_dt, state)


def iter_reduced_exact(params: ColumnParams, taps=None, *, record=("ybar",), record_dt=None,
                       state=None, closure="paper"):
    """Yield one ``Result`` per tap (forever if ``taps`` is None), each continuing the last;
    the chunks concatenate to the one long run (see ``simulate_reduced_exact``)."""
    run, start = _setup(params, closure)
    return iterate(run, start, params, taps, record, record_dt, state)


def _message(p: ColumnParams, status: int, t: float) -> str:
    if status == _LIMIT and p.penalty:
        return (f"reduced (exact): at t = {t:.9g} s the floor overlap reached the penalty onset "
                f"{config.PENALTY_ONSET} r, which the exact integrator does not model; use "
                f"integrator='verlet'")
    if status == _LIMIT:
        return (f"reduced (exact): at t = {t:.9g} s the ball passed through the floor (overlap "
                f"reached r) with the penalty off")
    return (f"reduced (exact): more than {MAX_PIECES_PER_SEGMENT} events in one segment, or an "
            f"event search beyond {roots.MAX_EVALS} evaluations, by t = {t:.9g} s (stalled)")


def _result(p, b, state, ball, E0, tally, tally0, taps_out, impacts, record, rec_t, rec_Y,
            wall):
    N = p.N
    E1 = _energy(state.Y, state.V, state.mode, state.a_max, p.r - state.Y, ball,
                 state.label == KICK)
    D, W = tally[_DISS] - tally0[_DISS], tally[_W] - tally0[_W]
    stats = {"steps": int(tally[_NPIECE]), "wall_s": wall, "dt": None,
             "max_overlap": float(tally[_XMAX]) / p.d,
             **energy_stats(E1 - E0 + D - W, D, W, float(tally[_WABS]), N * p.m * p.g * p.d),
             "integrator": "exact", "closure": b.closure}
    t = (np.concatenate(rec_t) if rec_t else np.empty(0)) if record else None
    Y = (np.concatenate(rec_Y) if rec_Y else np.empty(0)) if record else None
    k, t_tap, ybar, w = zip(*taps_out) if taps_out else ((), (), (), ())
    return driver_result("reduced", p, tap_samples(k, t_tap, ybar, w), floor_impacts(impacts),
                         state, stats, record, t=t,
                         ybar=None if Y is None else b.scale * Y + b.offset,
                         positions=None if Y is None else Y[:, None],
                         extra={"integrator": "exact", "closure": b.closure})


__all__ = ["ReducedExactState", "iter_reduced_exact", "rest_state", "simulate_reduced_exact"]
