"""The steps of the stepped models (velocity Verlet: the DEM, and the reduced model's
``integrator="verlet"``): their stability limits, their defaults and the named presets.

Steps are fractions of the model's stability limit ``dt_stable = 2/omega_max``.  Velocity
Verlet's error per contact is a function of ``omega h`` alone, so one fraction gives the same
relative error per contact at any ``K1``, ``e``, ``m`` or ``N``.  The paper's step is its own
rule, ``1e-3 sqrt(m*/K1)`` (``m* = m``, or the reduced ball's ``N^2 m``).

Presets (``preset_dt``):

- ``"default"``: the model's own ``dt=None`` choice (``None`` here): the DEM's ``dt_default``,
  the reduced model's exact (step-free) integrator;
- ``"interactive"``: the cheapest fraction whose error stayed below 1e-3 d in every case of the
  work-precision report (``tapcore accuracy``; measured 0.0228 for law A, 0.0433 for law B,
  ``assets/accuracy/accuracy.txt``): 0.02 for the DEM, which is also its default, and 5e-4 of
  the reduced model's own limit (its ``z = N Y`` magnifies the ball's error ``N`` times);
- ``"paper"``: the paper's step.
"""

from __future__ import annotations

import math

from . import checks

#: The DEM's interactive step (and its default) as a fraction of ``dt_stable``.
INTERACTIVE = 0.02
#: The reduced model's interactive Verlet step, a fraction of its own ``dt_stable``.
REDUCED_INTERACTIVE = 5e-4
#: The paper's step, in units of ``sqrt(m*/K1)``.
PAPER_STEP = 1e-3
#: Law B's reference ``eps`` for the DEM's default step: the paper's ``e = 0.95``.
EPS_REF = (1.0 - 0.95**2) / (1.0 + 0.95**2)

#: Named steps as fractions of each model's ``dt_stable`` (``"paper"``: its own rule).
DEM_FRACTIONS = {"interactive": INTERACTIVE, "paper": None}
REDUCED_FRACTIONS = {"interactive": REDUCED_INTERACTIVE, "paper": None}
#: Every preset name; ``"default"`` first.
NAMES = ("default", *DEM_FRACTIONS)
#: The models that take a step.
STEPPED = ("dem", "reduced")


def dt_stable(params, model: str = "dem") -> float:
    """Largest stable Verlet step: the column's ``2/omega_max`` (``ColumnParams.dt_stable``),
    or for the reduced model's ball (mass ``N^2 m`` on the floor spring) ``2 sqrt(N^2 m/k)``,
    ``k`` the stiffest floor branch."""
    checks.choice("model", model, STEPPED)
    if model == "dem":
        return params.dt_stable
    return 2.0 * math.sqrt(params.N**2 * params.m / params.stiffest()[0])


def dt_default(params, model: str = "dem") -> float:
    """The step ``dt=None`` means for Verlet: ``INTERACTIVE dt_stable``.

    For the DEM under law B it is shortened by ``EPS_REF/eps`` (no change at the paper's
    ``e = 0.95``): law B's stiffness switch lags a turning point by up to one step, losing
    ``~eps omega h`` of the contact's energy each time, and the shorter step keeps that loss at
    its ``e = 0.95`` size.
    """
    dt = INTERACTIVE * dt_stable(params, model)
    if model == "dem" and params.contact_law == "bilinear" and params.eps_max > EPS_REF:
        dt *= EPS_REF / params.eps_max
    return dt


def paper_dt(params, model: str = "dem") -> float:
    """The paper's step ``1e-3 sqrt(m*/K1)``."""
    mass = params.m if checks.choice("model", model, STEPPED) == "dem" else \
        params.N**2 * params.m
    return PAPER_STEP * math.sqrt(mass / params.K1)


def preset_dt(params, name: str, model: str = "dem") -> float | None:
    """The step of preset ``name`` (``NAMES``) for ``model`` (``"dem"`` or ``"reduced"``).

    ``"default"`` is ``None`` (the model's own choice); ``"interactive"`` is the DEM's
    ``dt_default`` or ``REDUCED_INTERACTIVE`` of the reduced ball's ``dt_stable``; ``"paper"``
    is ``paper_dt``.
    """
    checks.choice("preset", name, NAMES)
    checks.choice("model", model, STEPPED)
    if name == "default":
        return None
    if name == "paper":
        return paper_dt(params, model)
    if model == "dem":
        return dt_default(params, "dem")
    return REDUCED_INTERACTIVE * dt_stable(params, "reduced")
