"""Contact laws of eqs. 3-4 and the penalty function F, as small numba helpers.

Both laws are written in the overlap ``alpha`` of one contact (the floor's ``alpha_0 = r - (y_1 -
y_0)`` or a pair's ``alpha_i = d - (y_{i+1} - y_i)``) and its increment ``dalpha`` over the current
step, which sets the sign ``hbar`` of eqs. 3-4 (approach: ``dalpha > 0``).

Law A, Walton-Braun (``LAW_WB``): ``F = max(0, min(K1 a, K2 (a - a_res)))``,
``a_res = a_max (1 - K1/K2)``.  The open rule (``docs/physics.md``, "Contact law A") is an
option (``RESIDUAL_RULES``): ``"keep"`` (the default) keeps ``a_max`` until the contact opens (``a <= 0``), so an unloaded
contact with ``0 < a < a_res`` carries no force, and reloading from there follows the ``K2``
line from ``a_res``; ``"lower"`` (LIGGGHTS' ``edinburgh/stiffness``) moves ``a_res`` down to
``a`` whenever the ``K2`` line reaches zero force while the contact still overlaps, so reloading
follows the ``K2`` line from there.  The loading loss is not returned per step: it is
``K1 (1 - K1/K2) a_max^2 / 2`` (the area between the two lines), read from the history.

Law B, bilinear through the origin (``LAW_BILINEAR``, eqs. 3-4 with eq. 3's sign):
``F = kappa (1 - eps hbar(-dalpha/dt)) a``, i.e. ``kappa (1 + eps) a = K1 a`` on approach,
``kappa (1 - eps) a = K1 e^2 a`` on separation and ``kappa a`` at zero relative velocity, with
``eps = (1 - e^2)/(1 + e^2)``.  Rounding noise at rest would flip ``hbar`` every step, so
``|dalpha| <= dead_band`` (a relative speed below ``dead_band/h``) counts as zero velocity.

Penalty F (eqs. 3-4): with ``s = alpha / L`` (``L`` the overlap at which the centres meet: ``d`` for
a pair, ``r`` for the floor), ``F = 1`` for ``s <= s_p`` or when not approaching, else
``F = 1 + ((s - s_p)/(1 - s))^2``: continuous, 1 at ordinary overlaps, unbounded before the
centres meet.  Its extra force times ``dalpha`` is counted as dissipated (rectangle rule).
"""

from __future__ import annotations

import math

from numba import njit

LAW_WB = 0
LAW_BILINEAR = 1

#: The residual-overlap rules of law A (docs/physics.md, "Contact law A"): ``"keep"`` holds ``a_max``
#: until the contact opens; ``"lower"`` (LIGGGHTS' ``edinburgh/stiffness``) lowers the residual
#: overlap to the current one whenever the unloading force reaches zero while still overlapping.
RESIDUAL_RULES = ("keep", "lower")
RESIDUAL_KEEP, RESIDUAL_LOWER = 0, 1

#: Status codes of the slow path (the penalty region ``s > s_p``).
OK = 0
PASSED_THROUGH = 1
PENALTY_UNSTABLE = 2

#: A step is refused when the penalty's local stiffness gives ``omega_loc h`` above this
#: (Verlet's limit is 2; the neighbours' springs add to the local one, hence the margin).
PENALTY_OMEGA_H = 1.0


@njit(cache=True, nogil=True, inline="always")
def unload_ratio(K1, K2):
    """``1 - K1/K2``: ``a_res = a_max (1 - K1/K2)``."""
    return 1.0 - K1 / K2


@njit(cache=True, nogil=True, inline="always")
def wb_force(a, a_max, K1, K2, res):
    """Law A with the history not yet forgotten: ``(F, max(a, a_max))``.  For ``a <= 0`` the
    force is 0 and ``a_max`` comes back unchanged (``wb_history`` forgets it)."""
    new_max = max(a, a_max)
    return max(0.0, min(K1 * a, K2 * (a - new_max * res))), new_max


@njit(cache=True, nogil=True, inline="always")
def wb_history(a, new_max, K2, res, loss, rule):
    """The history after a step, and the loss it gives up: ``(a_max, dD_closed)``.

    The contact opens (``a <= 0``): the history ends, its loss ``loss a_max^2`` is closed.
    Rule "lower" with ``0 < a`` and no force on the ``K2`` line: ``a_res`` moves down to ``a``,
    ``a_max = a/res``; the loss between the two histories is closed (no energy changes hands:
    the force is zero on both).
    """
    if a <= 0.0:
        return 0.0, loss * new_max * new_max
    if rule == RESIDUAL_LOWER and K2 * (a - new_max * res) <= 0.0:
        lowered = a / res
        return lowered, loss * (new_max * new_max - lowered * lowered)
    return new_max, 0.0


@njit(cache=True, nogil=True)
def bilinear(a, a_old, da, dead_band, kappa, eps):
    """Law B force; returns ``(F, dD)``.

    Elastic energy is ``kappa (1 - eps) a^2/2``; the loading branch does ``kappa (1 + eps)``
    work, so ``dD = kappa eps (a^2 - a_old^2)`` on approach (half that at zero velocity).
    """
    if a <= 0.0:
        return 0.0, 0.0
    a0 = max(0.0, a_old)
    if da > dead_band:
        return kappa * (1.0 + eps) * a, kappa * eps * (a * a - a0 * a0)
    if da < -dead_band:
        return kappa * (1.0 - eps) * a, 0.0
    return kappa * a, 0.5 * kappa * eps * (a * a - a0 * a0)


@njit(cache=True, nogil=True)
def penalty(F, a, da, dead_band, L, s_p, k_branch, m_eff, h, on):
    """The slow path for ``a > s_p L``: returns ``(F', dD, status, omega_loc h)``.

    ``s >= 1`` means a sphere passed its neighbour or the floor.  With the penalty on and the
    contact approaching, ``F' = F (1 + x^2)``, ``x = (s - s_p)/(1 - s)``; its local stiffness
    ``dF'/da`` must keep ``omega_loc h <= PENALTY_OMEGA_H`` or the step is refused.
    """
    s = a / L
    if s >= 1.0:
        return F, 0.0, PASSED_THROUGH, 0.0
    if not on or da <= dead_band:
        return F, 0.0, OK, 0.0
    x = (s - s_p) / (1.0 - s)
    Fp = 1.0 + x * x
    k_loc = k_branch * Fp + F * 2.0 * x * (1.0 - s_p) / ((1.0 - s) * (1.0 - s) * L)
    wh = h * math.sqrt(k_loc / m_eff)
    extra = F * (Fp - 1.0)
    status = PENALTY_UNSTABLE if wh > PENALTY_OMEGA_H else OK
    return F + extra, extra * da, status, wh


@njit(cache=True, nogil=True)
def elastic_energy(a, a_max, law, K1, K2, kappa, eps):
    """Recoverable energy of one contact: law A ``K2 (a - a_res)^2/2`` above ``a_res``,
    law B ``kappa (1 - eps) a^2/2`` (= ``K1 e^2 a^2/2``)."""
    if a <= 0.0:
        return 0.0
    if law == LAW_WB:
        x = a - a_max * (1.0 - K1 / K2)
        return 0.5 * K2 * x * x if x > 0.0 else 0.0
    return 0.5 * kappa * (1.0 - eps) * a * a
