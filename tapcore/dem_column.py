"""The DEM's column, whichever integrator runs it: its state at a tap start, the kernel's
parameters, and the rest state (the paper's linear solve of eq. 2).

``DEMState`` is what both DEM integrators return and continue (``tapcore.dem``, Verlet;
``tapcore.dem_exact``, closed forms between events); ``VerletColumn`` is a column of bodies for
the Verlet kernel, the DEM's ``N`` spheres or the reduced model's one ball.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from . import config
from .contact import LAW_BILINEAR, LAW_WB, RESIDUAL_KEEP, RESIDUAL_RULES
from .dem_kernel import KernelParams, static_accelerations
from .driver import TapState
from .params import ColumnParams

#: Law B's zero-velocity dead band, as a fraction of ``sqrt(g d)`` (~3e-10 m/s at the defaults:
#: a thousand times the rounding noise of a resting column, 1e-9 of a typical impact speed).
DEAD_BAND = 1e-9

__all__ = ["DEAD_BAND", "DEMState", "VerletColumn", "dem_column", "dem_state", "equilibrium",
           "kappa_eps", "make_state", "overlaps", "residual_code", "verlet_column"]


@dataclass(kw_only=True)
class DEMState(TapState):
    """The state at a tap start ``t = k T``: what ``state=`` accepts to continue exactly.

    ``a_max[0]`` is the floor contact's history, ``a_max[i]`` that of the pair ``(i, i+1)``
    (spheres counted from 1); ``acc`` the accelerations of the last force evaluation (Verlet's
    first half-kick uses them); ``f_floor`` the last floor force (for the floor-work trapezoid).
    ``model`` is ``"dem"``, or ``"reduced"`` for the reduced model's Verlet ball, whose
    ``closure`` it is (``None`` for the DEM).
    """

    y: np.ndarray
    v: np.ndarray
    acc: np.ndarray
    a_max: np.ndarray
    f_floor: float
    closure: str | None = None

    def copy(self) -> DEMState:
        return replace(self, y=self.y.copy(), v=self.v.copy(), acc=self.acc.copy(),
                       a_max=self.a_max.copy(), params=dict(self.params))


@dataclass
class VerletColumn:
    """A column for the Verlet kernel: the DEM's ``N`` spheres, or the reduced model's one ball.

    ``kernel`` is the kernel's view of it (``KernelParams``), ``law`` its contact-law code,
    ``n`` the number of bodies; ``ybar_scale`` multiplies the mean centre in the results (the reduced model reports
    ``z = N Y``); ``start`` is the ``(y, v)`` a fresh run starts from; ``extra`` goes to its
    results.
    """

    name: str
    params: ColumnParams
    kernel: KernelParams
    law: int
    n: int
    dt_stable: float
    dt_default: float
    start: tuple
    ybar_scale: float = 1.0
    extra: dict = field(default_factory=dict)


def verlet_column(params: ColumnParams, *, name: str, mass: float, gravity: float, n: int,
                  dt_stable: float, dt_default: float, start, ybar_scale=1.0,
                  extra=None, residual=None) -> VerletColumn:
    """``n`` bodies of ``mass`` under ``gravity`` on the floor spring (and, for ``n > 1``, the
    pair springs) of ``params``; ``residual`` is law A's residual-overlap rule
    (``residual_code``)."""
    kernel = _kernel_params(params, mass, gravity, residual_code(params, residual))
    return VerletColumn(name, params, kernel, _law_code(params), n, dt_stable, dt_default, start,
                        ybar_scale, dict(extra or {}))


def dem_column(params: ColumnParams, residual=None) -> VerletColumn:
    """The DEM's column: ``N`` spheres of mass ``m`` under ``g``, from ``equilibrium``."""
    return verlet_column(params, name="dem", mass=params.m, gravity=params.g, n=params.N,
                         dt_stable=params.dt_stable, dt_default=params.dt_default,
                         start=equilibrium(params), residual=residual)


def residual_code(params: ColumnParams, residual) -> int:
    """The kernel's code of law A's residual-overlap rule ``residual`` (``RESIDUAL_RULES``:
    ``"keep"``, the default, holds ``a_max`` until the contact opens; ``"lower"``, LIGGGHTS'
    ``edinburgh/stiffness`` rule, lowers the residual overlap to the current overlap whenever
    the unloading force reaches zero while the bodies still overlap).  A rule other than the
    default needs law A: law B has no residual overlap."""
    if residual is None:
        residual = RESIDUAL_RULES[0]
    if not isinstance(residual, str) or residual not in RESIDUAL_RULES:
        raise ValueError(f"residual = {residual!r} is not one of {RESIDUAL_RULES}")
    if residual != RESIDUAL_RULES[0] and params.contact_law != "walton-braun":
        raise ValueError(f"residual = {residual!r} needs contact_law = 'walton-braun' (law B, "
                         f"{params.contact_law!r}, has no residual overlap)")
    return RESIDUAL_RULES.index(residual)


def _law_code(params: ColumnParams) -> int:
    return LAW_WB if params.contact_law == "walton-braun" else LAW_BILINEAR


def kappa_eps(K1: float, e: float) -> tuple[float, float]:
    """Law B: ``kappa (1 + eps) = K1``, ``eps = (1 - e^2)/(1 + e^2)``."""
    eps = (1.0 - e * e) / (1.0 + e * e)
    return K1 / (1.0 + eps), eps


def _kernel_params(params: ColumnParams, m: float, g: float,
                   residual: int = RESIDUAL_KEEP) -> KernelParams:
    """The kernel's view of the column: bodies of mass ``m`` under gravity ``g``."""
    kapf, epsf = kappa_eps(params.K1, params.e_f)
    kapp, epsp = kappa_eps(params.K1, params.e_p)
    return KernelParams(
        m=m, g=g, r=params.r, d=params.d, K1=params.K1, K2_floor=params.K2_floor,
        K2_pair=params.K2_pair, kappa_floor=kapf, eps_floor=epsf, kappa_pair=kapp,
        eps_pair=epsp, a=params.a, omega=params.omega, penalty_onset=config.PENALTY_ONSET,
        v_band=DEAD_BAND * math.sqrt(params.g * params.d), law=_law_code(params),
        penalty=1 if params.penalty else 0, residual=residual)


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


def overlaps(column: VerletColumn, y: np.ndarray, y0: float = 0.0) -> np.ndarray:
    """Floor overlap then pair overlaps (index as ``DEMState.a_max``)."""
    kp = column.kernel
    return np.concatenate(([kp.r - (y[0] - y0)], kp.d - np.diff(y)))


def make_state(column: VerletColumn, y, v, k: int = 0, a_max=None) -> DEMState:
    """A state at ``t = kT`` from positions and velocities; ``a_max`` defaults to the current
    overlaps (every closed contact on its loading branch)."""
    y = np.array(y, dtype=float).reshape(-1)
    v = np.array(v, dtype=float).reshape(-1)
    if y.shape != (column.n,) or v.shape != (column.n,):
        raise ValueError(f"state needs {column.n} positions and velocities, got {y.shape}, "
                         f"{v.shape}")
    if a_max is None:
        a_max = np.maximum(overlaps(column, y), 0.0)
    a_max = np.array(a_max, dtype=float)
    acc = np.empty(column.n)
    f_floor = static_accelerations(y, a_max, 0.0, column.kernel, acc)
    return DEMState(model=column.name, k=int(k), t=k * column.params.T, y=y, v=v, acc=acc,
                    a_max=a_max, f_floor=float(f_floor), params=column.params.values())


def dem_state(params: ColumnParams, y, v, k: int = 0, a_max=None) -> DEMState:
    """A DEM state from positions and velocities at ``t = kT`` (e.g. to drop a column)."""
    return make_state(dem_column(params), y, v, k, a_max)
