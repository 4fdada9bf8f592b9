"""Floor motion, eq. 1: half-sine pulses of amplitude ``a`` and length ``pi/omega``, then rest.

``u = t mod T``; ``y0 = a sin(omega u)`` for ``0 <= u <= pi/omega``, else ``0``.  Position is
continuous; velocity jumps ``0 -> a omega`` at a tap start and ``-a omega -> 0`` at its end, so
integrators split their steps at those instants instead of stepping across them.

Every model reads the floor here (``pulse_at`` is the one formula); the variants differ only in
how they name an instant:

- ``floor_state(t)``: any time, right-continuous at the jumps;
- ``segment_floor(pulse, u)``: tap time ``u`` inside a segment (``tap_segments``), the pulse
  formula on its closed segment (the exact reduced integrator);
- ``step_floor(pulse, j, n, h)``: step ``j`` of a segment of ``n`` steps, the left limit at the
  pulse's last step (the DEM's Verlet kernel);
- ``tap_floor(t, k)`` / ``tap_floor_left(t, k)``: time ``t`` in tap ``k``, right- or
  left-continuous at the jumps, with one rounded pulse end ``pulse_end(k)`` (the hard ball).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, inline="always")
def pulse_at(s, a, omega):
    """``(y0, v0, acc0)`` of the pulse at phase ``s = omega u`` (eq. 1 and its derivatives)."""
    sn = math.sin(s)
    return a * sn, a * omega * math.cos(s), -a * omega * omega * sn


@njit(cache=True, nogil=True)
def floor_state(t, a, omega, T):
    """``(y0, v0, acc0)`` of the floor at time ``t`` (right-continuous at the velocity jumps)."""
    u = t - T * math.floor(t / T)
    if u < math.pi / omega:
        return pulse_at(omega * u, a, omega)
    return 0.0, 0.0, 0.0


@njit(cache=True, nogil=True, inline="always")
def segment_floor(pulse, u, a, omega):
    """``(y0, v0, acc0)`` at tap time ``u`` of a segment: the pulse formula on the closed pulse
    segment ``[0, pi/omega]``, the still floor in the rest segment."""
    if not pulse:
        return 0.0, 0.0, 0.0
    return pulse_at(omega * u, a, omega)


@njit(cache=True, nogil=True, inline="always")
def step_floor(pulse, j, n, h, a, omega):
    """Floor ``(y0, v0)`` at step ``j`` of a segment of ``n`` steps of length ``h``.

    At the pulse's last step it is the left limit ``(0, -a omega)`` exactly: ``n h`` need not
    round to ``pi/omega``, and the floor's work over the last step must use the velocity the
    floor has before it stops.
    """
    if not pulse:
        return 0.0, 0.0
    if j == n:
        return 0.0, -a * omega
    y0, v0, _ = pulse_at(omega * (j * h), a, omega)
    return y0, v0


@njit(cache=True, nogil=True, inline="always")
def pulse_end(k, omega, T):
    """The end of tap ``k``'s pulse, ``k T + pi/omega``: every test against it uses this one
    rounded value."""
    return k * T + math.pi / omega


@njit(cache=True, nogil=True)
def tap_floor(t, k, a, omega, T):
    """Floor ``(y0, v0, acc0)`` at ``t`` in tap ``k``, right-continuous (pulse ``[kT, end)``)."""
    if k * T <= t < pulse_end(k, omega, T):
        return pulse_at(min(omega * (t - k * T), math.pi), a, omega)
    return 0.0, 0.0, 0.0


@njit(cache=True, nogil=True)
def tap_floor_left(t, k, a, omega, T):
    """The floor's left limit at ``t`` in tap ``k`` (at the pulse end: ``y0 = 0``,
    ``v0 = -a omega``)."""
    if k * T < t <= pulse_end(k, omega, T):
        return pulse_at(min(omega * (t - k * T), math.pi), a, omega)
    return 0.0, 0.0, 0.0


def tap_segments(params) -> list[tuple[bool, float, float, float]]:
    """``(pulse, u0, u1, length)`` of one tap: the pulse ``[0, pi/omega]``, then (if
    ``tau_r > 0``) the rest ``[pi/omega, T]``.  ``length`` is ``pi/omega`` or ``tau_r`` as
    given, not ``u1 - u0`` (which rounds)."""
    L1 = params.pulse_duration
    segs = [(True, 0.0, L1, L1)]
    if params.tau_r > 0:
        segs.append((False, L1, params.T, params.tau_r))
    return segs


def floor_position(t, a, omega, T):
    """Vectorised ``y0(t)`` (numpy), for plots and tests."""
    t = np.asarray(t, dtype=float)
    u = np.mod(t, T)
    return np.where(u < np.pi / omega, a * np.sin(omega * u), 0.0)
