"""numba kernels of the analyses of the impact map, built on ``tapcore.impact_map.map_step``.

They add what the orbit and exponent functions of the map module do not keep: the kind of every
iterate (to tell a relaunch from rest) and the running Lyapunov estimate (to show convergence).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..impact_map import ORDINARY, W_prime, map_step, qr_step, reduce_phase


@njit(cache=True, nogil=True)
def _orbit_tail(theta, v, gamma, e, omega_T, transient, out_theta, out_v, out_kind):
    for _ in range(transient):
        theta, v, _k = map_step(theta, v, gamma, e, omega_T)
    for i in range(out_theta.shape[0]):
        theta, v, kind = map_step(theta, v, gamma, e, omega_T)
        out_theta[i] = theta
        out_v[i] = v
        out_kind[i] = kind


@njit(cache=True, nogil=True, parallel=True)
def orbit_tails(theta0, v0, gamma, e, omega_T, transient, out_theta, out_v, out_kind):
    """For each job ``j``: drop ``transient`` iterates, keep the next ``out_theta.shape[1]``."""
    for j in prange(gamma.shape[0]):
        _orbit_tail(theta0[j], v0[j], gamma[j], e[j], omega_T[j], transient,
                    out_theta[j], out_v[j], out_kind[j])


@njit(cache=True, nogil=True, parallel=True)
def orbit_tails_continued(theta0, v0, gamma, e, omega_T, transient, out_theta, out_v, out_kind):
    """Continuation: value ``i`` starts from the last state at value ``i - 1``, per seed.

    Seeds (``theta0``, ``v0``) run in parallel; output row ``i * n_seeds + s``.
    """
    n_s = theta0.shape[0]
    for s in prange(n_s):
        theta, v = theta0[s], v0[s]
        for i in range(gamma.shape[0]):
            theta = reduce_phase(theta, omega_T[i])
            row = i * n_s + s
            _orbit_tail(theta, v, gamma[i], e[i], omega_T[i], transient,
                        out_theta[row], out_v[row], out_kind[row])
            theta, v = out_theta[row, -1], out_v[row, -1]


@njit(cache=True, nogil=True)
def lyapunov_running(theta, v, gamma, e, omega_T, transient, running):
    """Running estimates ``running[n] = (l1, l2)`` after ``n + 1`` iterates (QR of Jacobians).

    Returns the index of the first relaunch (a zero Jacobian: locked orbit), or -1; from there on
    the estimates are ``-inf``.
    """
    for _ in range(transient):
        theta, v, _k = map_step(theta, v, gamma, e, omega_T)
    a0, a1, b0, b1 = 1.0, 0.0, 0.0, 1.0
    s1 = 0.0
    s2 = 0.0
    for n in range(running.shape[0]):
        theta, v, kind = map_step(theta, v, gamma, e, omega_T)
        if kind != ORDINARY:
            running[n:, :] = -np.inf
            return n
        a0, a1, b0, b1, r11, r22 = qr_step(a0, a1, b0, b1, gamma * W_prime(theta, omega_T), e)
        s1 += math.log(r11)
        s2 += math.log(r22)
        running[n, 0] = s1 / (n + 1)
        running[n, 1] = s2 / (n + 1)
    return -1
