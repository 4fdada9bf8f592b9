"""The exact hard ball on the tapped floor (``docs/physics.md``, "The exact integrators").

The ``K1 -> inf`` limit of the reduced model (eqs. 8-11): one rigid ball, centre ``Y``, on the
floor of eq. 1, under gravity ``g_b``.  With ``gravity="g/N"`` (default) it is the reduced model's
ball: ``Y >= y0 + r``, and ``ybar = N Y``, ``w = N dY/dt`` compare with ``z``.  With ``gravity="g"``
it is one ball of diameter ``d`` under ``g`` and ``ybar = Y``.

Event-driven, no high-bounce approximation:

* Flights are parabolas.  Landings are located against the moving floor: exactly (a quadratic)
  in the rest window; in the pulse by conservative advancement on the gap ``h = Y - r - y0``.
  There ``h'' = -g_b + a omega^2 sin(omega u) >= -g_b`` (``sin >= 0`` on the pulse), so
  ``h + h' s - g_b s^2/2`` bounds ``h`` from below and its positive root is a step that cannot
  pass the first landing; steps are repeated until ``h <= H_TOL``.
* Impact law ``V' = U - e (V - U)``, ``U`` the floor velocity, ``e = e_f``.
* Chattering is summed.  In the rest window the floor is still and the rebounds ``w e^k`` of a
  relative take-off speed ``w`` end, exactly, at ``t + 2 w/(g_b (1 - e))``: if that is before the
  next tap the ball sticks there (the same rule as the impact map's relaunch).  In the pulse the
  series is summed with the local relative gravity ``g_rel = g_b + y0''`` frozen at the impact,
  when ``g_rel > 0`` and the chatter lasts less than ``CHATTER_PHASE/omega`` (then ``g_rel``
  changes by less than ``CHATTER_PHASE`` of ``a omega^2`` over it): an approximation of that
  relative order.  Otherwise the impacts are iterated one by one.
* Sticking: a ball on the floor stays on it while the floor's deceleration ``a omega^2 sin`` is
  below ``g_b``; it leaves at ``sin(omega u) = g_b/(a omega^2)`` when the floor can pull away.
* Kicks: at a tap start a resting ball meets the floor's jump to ``a omega`` and leaves with
  ``(1 + e) a omega``; at a tap end a ball riding the floor down at ``-a omega`` meets the stopped
  floor and leaves with ``e a omega``.

Energy balance (``stats["energy_residual"]``): per unit mass, ``E = V^2/2 + g_b Y`` at the end
minus at the start, minus the floor's work (impulses ``J U`` at impacts, the work carrying a
sticking ball), plus the dissipation (``(1 - e^2)(V - U)^2/2`` per impact, the relative kinetic
energy ``w^2/2`` of a summed chatter), over the total absolute floor work.  The ball is placed on
the floor at every located landing, so the residual measures the landing error and the
bookkeeping of every event kind (a wrong floor state at an event shows in it).  It does
not measure the pulse chatter's approximation: that is booked consistently (the floor's work to
first order in the chatter's duration), with a relative error of order ``CHATTER_PHASE``.

A kernel module over 400 lines: landings, impacts, chatter sums, sticking and the tap's kicks are
one numba event loop (``_one_tap``) over the ball's constants, and the recording and energy
bookkeeping run inside it.
"""

from __future__ import annotations

import math
import time
from collections import namedtuple
from dataclasses import dataclass
from functools import partial

import numpy as np
from numba import njit

from . import checks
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
from .floor import pulse_end, tap_floor, tap_floor_left
from .options import GRAVITIES
from .params import ColumnParams, check_params
from .result import Result

#: A landing is located when the gap is below this fraction of ``r``.
H_TOL_OVER_R = 1e-12
#: Pulse chatter is summed when it lasts less than this phase (``omega`` times its duration).
CHATTER_PHASE = 1e-3
#: Relative take-off speeds below this fraction of ``sqrt(g_b r)`` count as sticking at once.
W_STICK = 1e-12
#: Conservative-advancement steps allowed for one landing before it is an error.
MAX_ADVANCE = 100_000
#: Events allowed in one tap before it is an error (an unsummable chatter, e.g. ``e = 1``).
MAX_EVENTS_PER_TAP = 5_000_000

FLIGHT, STUCK = 0, 1
#: The ball's constants (the kernels' ``ball``): the tap's ``a``, ``omega`` and period ``T``,
#: the ball's gravity ``g`` (``g_b``), restitution ``e = e_f`` and radius ``r``, the landing
#: tolerance ``h_tol``, the sticking speed ``w_stick`` and the recording interval.
Ball = namedtuple("Ball", ["a", "omega", "T", "g", "e", "r", "h_tol", "w_stick", "record_dt"])
#: ``tally`` (per unit mass): floor work, its absolute value, dissipation.
_WORK, _WABS, _DISS = range(3)
# Kernel status.
_OK, _FULL, _STALL, _TOO_MANY = range(4)


@dataclass(kw_only=True)
class HardBallState(TapState):
    """The ball at a tap start ``t = k T``: what ``state=`` accepts to continue exactly.

    ``Y``, ``V``: centre height and velocity (m, m/s); ``stuck``: resting on the floor;
    ``gravity``: the option it was run with.  ``floor_work``, ``floor_work_abs`` and
    ``dissipated`` are per unit mass.
    """

    model: str = "hard_ball"
    Y: float
    V: float
    stuck: bool
    gravity: str
    floor_work_abs: float = 0.0


# ----------------------------------------------------------------------------- floor and recording
@njit(cache=True, nogil=True)
def _t_pend(k, ball):
    """The end of tap ``k``'s pulse (``tapcore.floor.pulse_end``)."""
    return pulse_end(k, ball.omega, ball.T)


@njit(cache=True, nogil=True)
def _floor(t, k, ball):
    """Floor ``(y0, U, tally)`` at ``t`` in tap ``k``, right-continuous (pulse ``[kT, t_pend)``)."""
    return tap_floor(t, k, ball.a, ball.omega, ball.T)


@njit(cache=True, nogil=True)
def _floor_left(t, k, ball):
    """The floor's left limit at ``t`` (at the tap end: ``y0 = 0``, ``U = -a omega``)."""
    return tap_floor_left(t, k, ball.a, ball.omega, ball.T)


@njit(cache=True, nogil=True)
def _chatter_rel(s, w, e, gc):
    """Relative height and velocity ``s`` after a take-off ``w`` of a chatter under ``gc``."""
    x = 1.0 - s * gc * (1.0 - e) / (2.0 * w)
    if x <= 0.0:
        return 0.0, 0.0
    kk = math.floor(math.log(x) / math.log(e))
    kk = max(kk, 0.0)
    wk = w * e**kk
    tau = s - 2.0 * w * (1.0 - e**kk) / (gc * (1.0 - e))
    tau = max(tau, 0.0)
    return max(0.0, wk * tau - 0.5 * gc * tau * tau), wk - gc * tau


@njit(cache=True, nogil=True)
def _record(kind, ta, tb, Ya, Va, w, gc, k, ball, rec_t, rec_Y, j, nrec, j_end):
    """Write the grid points ``t_j = j rdt`` in ``[ta, tb)`` of one segment (analytically)."""
    rdt = ball.record_dt
    while j < j_end and j * rdt < tb:
        t = j * rdt
        if t >= ta:
            if kind == FLIGHT:
                s = t - ta
                Y = Ya + Va * s - 0.5 * ball.g * s * s
            else:
                y0 = _floor(t, k, ball)[0]
                Y = ball.r + y0
                if kind == 2:
                    Y += _chatter_rel(t - ta, w, ball.e, gc)[0]
            rec_t[nrec] = t
            rec_Y[nrec] = Y
            nrec += 1
        j += 1
    return j, nrec


# ----------------------------------------------------------------------------- landings
@njit(cache=True, nogil=True)
def _first_root(h, dh, g):
    """Positive root of ``h + dh s - g s^2/2`` (``h >= 0``), free of cancellation."""
    q = math.sqrt(dh * dh + 2.0 * g * h)
    if dh >= 0.0:
        return (dh + q) / g
    return 2.0 * h / (q - dh)


@njit(cache=True, nogil=True)
def _landing_rest(Y, V, t, t_end, ball):
    """First landing after ``t`` on the still floor (``y0 = 0``) before ``t_end``, or -1."""
    g, h = ball.g, Y - ball.r
    s = _first_root(max(h, 0.0), V, g)
    if t + s < t_end:
        return t + s
    return -1.0


@njit(cache=True, nogil=True)
def _landing_pulse(Y, V, t, t_from, t_end, k, ball):
    """First landing in ``[t_from, t_end)`` of the flight ``(t, Y, V)`` on the pulse, or -1.

    Returns ``(t_land, iterations)``; ``iterations < 0`` when ``MAX_ADVANCE`` was exceeded.
    """
    g, r, htol = ball.g, ball.r, ball.h_tol
    tc = t_from
    for it in range(MAX_ADVANCE):
        s = tc - t
        y0, U, _ = _floor(tc, k, ball)
        h = Y + V * s - 0.5 * g * s * s - r - y0
        dh = V - g * s - U
        # The gap cannot be resolved below the round-off of the terms that make it.
        tol = htol + 4e-16 * (abs(Y) + abs(V * s) + 0.5 * g * s * s)
        if h <= tol and (it > 0 or dh < 0.0):
            return tc, it
        t_new = tc + _first_root(max(h, 0.0), dh, g)
        if t_new == tc and it > 0:
            return tc, it  # closer than the resolution of t: landed
        tc = t_new
        if tc >= t_end:
            return -1.0, it
    return -1.0, -1


# ----------------------------------------------------------------------------- one tap
@njit(cache=True, nogil=True)
def _impact(t, V, U, e, tally):
    """Impact law ``V' = U - e (V - U)``; books the floor's work and the dissipation."""
    x = V - U
    Vn = U - e * x
    work = (Vn - V) * U
    tally[_WORK] += work
    tally[_WABS] += abs(work)
    tally[_DISS] += 0.5 * (1.0 - e * e) * x * x
    return Vn


@njit(cache=True, nogil=True)
def _carry(t0, t1, k, ball, tally):
    """Floor work carrying a sticking ball from ``t0`` to ``t1``: the change of its energy."""
    y0a, Ua, _ = _floor(t0, k, ball)
    y0b, Ub, _ = _floor_left(t1, k, ball)
    work = 0.5 * (Ub * Ub - Ua * Ua) + ball.g * (y0b - y0a)
    tally[_WORK] += work
    tally[_WABS] += abs(work)


@njit(cache=True, nogil=True)
def _push(imp, nimp, t, phase, v):
    if nimp >= imp.shape[0]:
        return nimp + 1
    imp[nimp, 0] = t
    imp[nimp, 1] = phase
    imp[nimp, 2] = v
    return nimp + 1


@njit(cache=True, nogil=True)
def _stuck_until(t, k, ball):
    """How long a ball resting on the floor at ``t`` stays: ``(t_leave, rides_to_end)``.

    It stays while the floor's deceleration ``a omega^2 sin`` is below ``g_b``: through the
    rest window to the next tap, through the pulse to its end, or until the release phase
    ``sin(omega u) = g_b/(a omega^2)``.
    """
    a, omega, T, g = ball.a, ball.omega, ball.T, ball.g
    t_pend = _t_pend(k, ball)
    if t >= t_pend or a == 0.0:
        return (k + 1) * T, False
    if a * omega * omega > g:
        s_rel = math.asin(g / (a * omega * omega))
        if omega * (t - k * T) < math.pi - s_rel:
            return max(t, k * T + s_rel / omega), False
    return t_pend, True


@njit(cache=True, nogil=True)
def _convex_until(k, ball):
    """End of the phase window where the floor falls away faster than ``g_b``."""
    a, omega, g = ball.a, ball.omega, ball.g
    return k * ball.T + (math.pi - math.asin(g / (a * omega * omega))) / omega


@njit(cache=True, nogil=True)
def _next_landing(t, Y, V, t_free, k, ball):
    """First landing of the flight ``(t, Y, V)`` in tap ``k`` after ``t_free``, or -1.

    Returns ``(t_land, ok)``; ``ok`` is False when the pulse search exceeded ``MAX_ADVANCE``.
    """
    t_pend, g = _t_pend(k, ball), ball.g
    if t < t_pend:
        t_land, it = _landing_pulse(Y, V, t, max(t, t_free), t_pend, k, ball)
        if it < 0:
            return -1.0, False
        if t_land >= 0.0:
            return t_land, True
    t0 = max(t, t_pend)
    s0 = t0 - t
    Y0, V0 = Y + V * s0 - 0.5 * g * s0 * s0, V - g * s0
    return _landing_rest(Y0, V0, t0, (k + 1) * ball.T, ball), True


@njit(cache=True, nogil=True)
def _after_takeoff(t, V, U, A, k, ball, tally, rec_t, rec_Y, j, nrec, j_end):
    """What follows a take-off at ``t`` (ball speed ``V``, floor ``U``, ``y0'' = A``).

    Returns ``(t, Y, V, mode, t_free, j, nrec)``: a flight, or sticking at once (negligible
    ``w``), or after a summed chatter (module docstring).
    """
    g, e, r = ball.g, ball.e, ball.r
    w = V - U
    y0 = _floor(t, k, ball)[0]
    g_rel = g + A
    if g_rel <= 0.0:
        # The floor falls away faster than g_b: the gap is convex until the floor's
        # deceleration drops below g_b again, so no landing before that.
        return t, r + y0, V, FLIGHT, _convex_until(k, ball), j, nrec
    if w <= ball.w_stick + 1e-12 * abs(U):
        return t, r + y0, U, STUCK, t, j, nrec
    if e >= 1.0:
        return t, r + y0, V, FLIGHT, t, j, nrec
    t_stick = t + 2.0 * w / (g_rel * (1.0 - e))
    rest = U == 0.0 and A == 0.0
    if rest:
        summed = t_stick < (k + 1) * ball.T
    else:
        summed = t_stick < _t_pend(k, ball) and ball.omega * (t_stick - t) < CHATTER_PHASE
    if not summed:
        return t, r + y0, V, FLIGHT, t, j, nrec
    j, nrec = _record(2, t, t_stick, 0.0, 0.0, w, g_rel, k, ball, rec_t, rec_Y, j, nrec, j_end)
    tally[_DISS] += 0.5 * w * w
    if not rest:
        # The floor's impulses carry the ball: its work as if sticking, less the relative
        # momentum w it absorbs at the floor's speed (first order in the chatter's duration).
        _carry(t, t_stick, k, ball, tally)
        tally[_WORK] -= U * w
        tally[_WABS] += abs(U * w)
    y0, U, _ = _floor(t_stick, k, ball)
    return t_stick, r + y0, U, STUCK, t_stick, j, nrec


@njit(cache=True, nogil=True)
def _one_tap(k, ball_state, ball, tally, imp, nimp, rec_t, rec_Y, j, nrec, j_end):
    """Advance ``ball_state = [Y, V, mode]`` from ``t = kT`` to ``(k + 1) T``.

    Returns ``(status, nimp, j, nrec, events)``.
    """
    a, omega, T, g, e = ball.a, ball.omega, ball.T, ball.g, ball.e
    t, t_next = k * T, (k + 1) * T
    Y, V, mode = ball_state[0], ball_state[1], int(ball_state[2])
    events = 0
    t_free = t  # no landing is searched before this
    if mode == STUCK and a > 0.0:
        V = _impact(t, V, a * omega, e, tally)  # the floor jumps to a omega under the ball
        nimp = _push(imp, nimp, t, 0.0, V)
        mode = FLIGHT
        events += 1
    while t < t_next:
        if events > MAX_EVENTS_PER_TAP:
            return _TOO_MANY, nimp, j, nrec, events
        events += 1
        if mode == STUCK:
            t_leave, rides_to_end = _stuck_until(t, k, ball)
            j, nrec = _record(STUCK, t, t_leave, 0.0, 0.0, 0.0, 0.0, k, ball, rec_t, rec_Y, j,
                              nrec, j_end)
            _carry(t, t_leave, k, ball, tally)
            if rides_to_end:
                # Riding down at -a omega, the ball meets the stopped floor.
                t = t_leave
                V = _impact(t, -a * omega, 0.0, e, tally)
                nimp = _push(imp, nimp, t, math.pi, V)
                t, Y, V, mode, t_free, j, nrec = _after_takeoff(t, V, 0.0, 0.0, k, ball, tally,
                                                                rec_t, rec_Y, j, nrec, j_end)
            elif t_leave >= t_next:
                t, Y, V = t_next, ball.r, 0.0
            else:
                y0, U, _ = _floor(t_leave, k, ball)
                t, Y, V, mode = t_leave, ball.r + y0, U, FLIGHT
                t_free = _convex_until(k, ball)  # released: the gap is convex until then
            continue
        t_land, ok = _next_landing(t, Y, V, t_free, k, ball)
        if not ok:
            ball_state[0], ball_state[1] = t, V
            return _STALL, nimp, j, nrec, events
        t_stop = t_next if t_land < 0.0 else t_land
        j, nrec = _record(FLIGHT, t, t_stop, Y, V, 0.0, 0.0, k, ball, rec_t, rec_Y, j, nrec, j_end)
        s = t_stop - t
        Y, V, t = Y + V * s - 0.5 * g * s * s, V - g * s, t_stop
        if t_land < 0.0:
            break
        _, U, A = _floor(t, k, ball)
        V = _impact(t, V, U, e, tally)
        nimp = _push(imp, nimp, t, omega * (t - k * T), V)
        t, Y, V, mode, t_free, j, nrec = _after_takeoff(t, V, U, A, k, ball, tally, rec_t, rec_Y, j,
                                                        nrec, j_end)
    ball_state[0], ball_state[1], ball_state[2] = Y, V, mode
    return _OK, nimp, j, nrec, events


@njit(cache=True, nogil=True)
def _run_taps(k0, ntaps, ball_state, ball, tally, imp, nimp, rec_t, rec_Y, j, nrec, j_end,
              taps_out, nt):
    """Run whole taps; stops early (status ``_FULL``) before a tap that overflowed ``imp``."""
    events = 0
    save = ball_state.copy()
    tally_save = tally.copy()
    for i in range(ntaps):
        save[:] = ball_state
        tally_save[:] = tally
        n0, j0, r0 = nimp, j, nrec
        status, nimp, j, nrec, ev = _one_tap(k0 + i, ball_state, ball, tally, imp, nimp, rec_t,
                                             rec_Y, j, nrec, j_end)
        if status == _OK and nimp > imp.shape[0]:
            status = _FULL
        if status != _OK:
            if status == _FULL:
                ball_state[:] = save
                tally[:] = tally_save
                return status, i, n0, j0, r0, events, nt
            return status, i, nimp, j, nrec, events, nt
        events += ev
        taps_out[nt, 0] = (k0 + i + 1) * ball.T
        taps_out[nt, 1] = ball_state[0]
        taps_out[nt, 2] = ball_state[1]
        nt += 1
    return _OK, ntaps, nimp, j, nrec, events, nt


# ----------------------------------------------------------------------------- the driver
def rest_state(params: ColumnParams, gravity="g/N") -> HardBallState:
    """At rest on the floor at ``t = 0``."""
    return HardBallState(k=0, t=0.0, Y=params.r, V=0.0, stuck=True, gravity=gravity,
                         params=params.values())


def _start(params, gravity, state) -> HardBallState:
    if state is None:
        return rest_state(params, gravity)
    state = check_state(state, HardBallState, "hard_ball", "a 'hard_ball' result")
    if state.gravity != gravity:
        raise ValueError(f"state was run with gravity = {state.gravity!r}, not {gravity!r}")
    return state


def _ball(params, gravity, record_dt) -> Ball:
    g_b = params.g / params.N if gravity == "g/N" else params.g
    return Ball(a=params.a, omega=params.omega, T=params.T, g=g_b, e=params.e_f, r=params.r,
                h_tol=H_TOL_OVER_R * params.r, w_stick=W_STICK * math.sqrt(g_b * params.r),
                record_dt=float(record_dt))


def _run(params, gravity, taps, record, record_dt, state, fresh) -> Result:
    """Advance ``state`` in place by ``taps`` taps (the driver's ``run``)."""
    wall0 = time.perf_counter()
    ball = _ball(params, gravity, record_dt)
    t0, t1 = state.k * params.T, (state.k + taps) * params.T
    j = math.ceil(t0 / record_dt)
    j_end = math.ceil(t1 / record_dt) if record else j
    nsamp = max(0, j_end - j) + 1
    rec_t, rec_Y = np.empty(nsamp), np.empty(nsamp)
    nrec = 0
    ball_state = np.array([state.Y, state.V, float(STUCK if state.stuck else FLIGHT)])
    tally = np.array([state.floor_work, state.floor_work_abs, state.dissipated])
    tally0 = tally.copy()
    E0 = 0.5 * state.V**2 + ball.g * state.Y
    taps_out = np.zeros((taps + 1, 3))
    nt = 0
    if fresh:
        taps_out[0] = (t0, state.Y, state.V)
        nt = 1
    imp = np.empty((max(64, 8 * taps), 3))
    nimp, done, events = 0, 0, 0
    while done < taps:
        status, n_done, nimp, j, nrec, ev, nt = _run_taps(
            state.k + done, taps - done, ball_state, ball, tally, imp, nimp, rec_t, rec_Y, j, nrec,
            j_end, taps_out, nt)
        done += n_done
        events += ev
        if status == _FULL:
            imp = np.concatenate([imp[:nimp], np.empty((2 * imp.shape[0], 3))])
        elif status != _OK:
            raise SimulationError(_message(status, ball_state, state.k + done))
    if not np.isfinite(ball_state).all():
        raise SimulationError(f"hard_ball: NaN or inf in the state by tap {state.k + done}")
    state.k += taps
    state.t = state.k * params.T
    state.Y, state.V = float(ball_state[0]), float(ball_state[1])
    state.stuck = bool(ball_state[2] == STUCK)
    state.floor_work, state.floor_work_abs, state.dissipated = (float(x) for x in tally)
    state.params = params.values()
    return _result(params, gravity, ball.g, state, taps_out[:nt], imp[:nimp], record,
                   rec_t[:nrec], rec_Y[:nrec], E0, tally - tally0, events,
                   time.perf_counter() - wall0)


def _message(status, ball_state, tap) -> str:
    if status == _STALL:
        return (f"hard_ball: a landing was not located in {MAX_ADVANCE} steps near t = "
                f"{ball_state[0]:.9g} s (tap {tap})")
    return (f"hard_ball: more than {MAX_EVENTS_PER_TAP} impacts in tap {tap}: a chatter that "
            f"cannot be summed (e = 1?)")


def _result(params, gravity, g_b, state, taps_out, imp, record, rec_t, rec_Y, E0, dacc, events,
            wall):
    scale = params.N if gravity == "g/N" else 1.0
    samples = tap_samples(np.rint(taps_out[:, 0] / params.T).astype(np.int64), taps_out[:, 0],
                          scale * taps_out[:, 1], scale * taps_out[:, 2])
    E1 = 0.5 * state.V**2 + g_b * state.Y
    stats = {"steps": int(events), "wall_s": wall, "dt": None, "max_overlap": 0.0,
             **energy_stats(E1 - E0 - dacc[_WORK] + dacc[_DISS], dacc[_DISS], dacc[_WORK],
                            dacc[_WABS], g_b * params.d),
             "gravity": gravity, "g_b": g_b}
    return driver_result("hard_ball", params, samples, floor_impacts([imp]), state, stats,
                         record, t=rec_t, ybar=scale * rec_Y, positions=rec_Y[:, None],
                         extra={"gravity": gravity})


def _setup(params, gravity):
    check_params(params)
    checks.choice("gravity", gravity, GRAVITIES)
    return partial(_run, params, gravity), partial(_start, params, gravity)


def simulate_hard_ball(params: ColumnParams, taps: int, *, gravity="g/N", record=("ybar",),
                       record_dt=None, state=None) -> Result:
    """Run the exact hard ball for ``taps`` whole taps; a ``Result`` with ``model="hard_ball"``.

    Starts at rest on the floor at ``t = 0`` (or continues ``state``, an earlier
    ``final_state``).  Conventions as ``tapcore.dem.simulate_dem``: a fresh run's tap samples and
    records include ``t = 0``; a continued run's hold only what follows its start, so the two
    concatenate to the long run.  Records are on the global grid ``t = j record_dt``, evaluated
    analytically from the events.  ``floor_impacts.v`` is the ball centre's take-off velocity
    (m/s, lab frame); ``stats``: ``steps`` (events), ``wall_s``, ``dt = None``,
    ``max_overlap = 0``, ``energy_residual`` (module docstring) and the energies per unit mass
    (``floor_work``, ``dissipated``, ...).
    """
    run, start = _setup(params, gravity)
    return simulate(run, start, params, taps, record, record_dt, state)


def iter_hard_ball(params: ColumnParams, taps=None, *, gravity="g/N", record=("ybar",),
                   record_dt=None, state=None):
    """Yield one ``Result`` per tap (``taps=None``: forever); each continues the one before, so
    they concatenate to ``simulate_hard_ball(params, taps, ...)``."""
    run, start = _setup(params, gravity)
    return iterate(run, start, params, taps, record, record_dt, state)


__all__ = ["GRAVITIES", "HardBallState", "iter_hard_ball", "rest_state", "simulate_hard_ball"]
