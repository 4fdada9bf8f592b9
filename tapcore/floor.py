"""Floor motion, eq. 1: half-sine pulses of amplitude ``a`` and length ``pi/omega``, then rest.

``u = t mod T``; ``y0 = a sin(omega u)`` for ``0 <= u <= pi/omega``, else ``0``.  Position is
continuous; velocity jumps ``0 -> a omega`` at a tap start and ``-a omega -> 0`` at its end, so
integrators split their steps at those instants instead of stepping across them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def floor_state(t, a, omega, T):
    """``(y0, v0, acc0)`` of the floor at time ``t`` (right-continuous at the velocity jumps)."""
    u = t - T * math.floor(t / T)
    if u < math.pi / omega:
        s = omega * u
        return a * math.sin(s), a * omega * math.cos(s), -a * omega * omega * math.sin(s)
    return 0.0, 0.0, 0.0


def floor_position(t, a, omega, T):
    """Vectorised ``y0(t)`` (numpy), for plots and tests."""
    t = np.asarray(t, dtype=float)
    u = np.mod(t, T)
    return np.where(u < np.pi / omega, a * np.sin(omega * u), 0.0)
