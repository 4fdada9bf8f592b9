"""Slow, obvious reference implementations (stumpy's tests/naive.py style).

Written from docs/physics.md and the docstrings of tapcore.contact / tapcore.dem, without importing
them, so that a shared mistake is unlikely.
"""

import math

import numpy as np


def kappa_eps(K1, e):
    """Law B constants: loading stiffness ``kappa (1 + eps) = K1``, ``eps = (1-e^2)/(1+e^2)``."""
    eps = (1 - e**2) / (1 + e**2)
    return K1 / (1 + eps), eps


def contact_force(a, a_old, a_max, law, K1, e, L, penalty_on, s_p, band, residual="keep"):
    """Force of one contact with overlap ``a`` (was ``a_old`` one step before).

    ``residual`` (law A): ``"keep"`` holds ``a_max`` until the contact opens; ``"lower"`` is
    LIGGGHTS' ``edinburgh/stiffness`` (``fixKc``, no adhesion): the unloading line is
    ``K2 (a - a_max) + K1 a_max``, and where it would pull, the force is zero and ``a_max`` is
    set to ``K2 a / (K2 - K1)``, the history whose unloading line passes through ``a``.
    Returns ``(force, new a_max, energy dissipated in this step)``.
    """
    if a <= 0:
        return 0.0, (0.0 if law == "walton-braun" else a_max), 0.0
    approaching = a - a_old > band
    dissipated = 0.0
    if law == "walton-braun":
        K2 = K1 / e**2
        new_max = max(a_max, a)
        # area between the K1 and K2 lines swept while a_max grows
        dissipated += 0.5 * K1 * (1 - K1 / K2) * (new_max**2 - a_max**2)
        if residual == "keep":
            a_res = new_max * (1 - K1 / K2)
            force = max(0.0, min(K1 * a, K2 * (a - a_res)))
        else:
            unloading = K2 * (a - new_max) + K1 * new_max
            if unloading >= K1 * a:
                force = K1 * a
            elif unloading > 0:
                force = unloading
            else:
                force = 0.0
                new_max = K2 * a / (K2 - K1)
    else:
        kappa, eps = kappa_eps(K1, e)
        new_max = a_max  # law B has no history
        before = max(a_old, 0.0)
        if approaching:
            force = kappa * (1 + eps) * a
            dissipated += kappa * eps * (a**2 - before**2)
        elif a - a_old < -band:
            force = kappa * (1 - eps) * a
        else:
            force = kappa * a
            dissipated += 0.5 * kappa * eps * (a**2 - before**2)
    s = a / L
    if penalty_on and approaching and s > s_p:
        factor = 1 + ((s - s_p) / (1 - s)) ** 2
        dissipated += force * (factor - 1) * (a - a_old)
        force *= factor
    return force, new_max, dissipated


def overlaps(y, y0, r, d):
    """Floor overlap ``r - (y_1 - y0)`` followed by the pair overlaps ``d - (y_{i+1} - y_i)``."""
    return np.array([r - (y[0] - y0)] + [d - (y[i + 1] - y[i]) for i in range(len(y) - 1)])


def step(y, v, acc, a_max, h, y0_old, y0_new, c):
    """One kick-drift-kick velocity-Verlet step of the column (eqs. 2-7).

    ``c`` is a dict with m, g, r, d, K1, e_f, e_p, law, penalty, s_p, v_band (and optionally
    residual).
    Returns ``(y, v, acc, a_max, floor_force, dissipated)``.
    """
    N = len(y)
    v_half = v + 0.5 * h * acc
    y_new = y + h * v_half
    old = overlaps(y, y0_old, c["r"], c["d"])
    new = overlaps(y_new, y0_new, c["r"], c["d"])
    forces = np.zeros(N)
    new_max = np.zeros(N)
    dissipated = 0.0
    for k in range(N):
        e, L = (c["e_f"], c["r"]) if k == 0 else (c["e_p"], c["d"])
        forces[k], new_max[k], dd = contact_force(
            new[k], old[k], a_max[k], c["law"], c["K1"], e, L, c["penalty"], c["s_p"],
            c["v_band"] * h, c.get("residual", "keep"))
        dissipated += dd
    # contact k pushes sphere k up (k = 0: the floor) and sphere k-1 down
    net = forces.copy()
    net[:-1] -= forces[1:]
    acc_new = net / c["m"] - c["g"]
    v_new = v_half + 0.5 * h * acc_new
    return y_new, v_new, acc_new, new_max, forces[0], dissipated


def floor(u, a, omega):
    """Floor height and velocity ``u`` after a tap start (eq. 1), inside the pulse."""
    return a * math.sin(omega * u), a * omega * math.cos(omega * u)
