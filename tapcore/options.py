"""The models' options, declared once: the registry (``tapcore.models``) lists them, and the
model modules check against them.  No model code here, so every module can import it."""

from __future__ import annotations

from dataclasses import dataclass

from . import checks

#: The reduced model's integrators, the default first: ``"exact"`` (piecewise closed forms, no
#: step) and ``"verlet"`` (the DEM kernel with one ball, steps ``dt``).
INTEGRATORS = ("exact", "verlet")
#: The hard ball's gravity: the reduced model's ball (``g/N``) or one ball under ``g``.
GRAVITIES = ("g/N", "g")
#: The impact map's parameter: ``gamma`` (with ``g``) or ``gamma_N`` (with ``g/N``).
GAMMA_KINDS = ("gamma", "gamma_N")
#: The reduced model's closures (``tapcore.closures``), the default first: eq. 10's
#: ``y_1 = ybar/N``, the rigid block, the column as one inelastic ball.
CLOSURES = ("paper", "block", "column")


@dataclass(frozen=True)
class Free:
    """An option that takes an open value (checked by ``check``), not one from a list."""

    default: object = None
    doc: str = ""

    def check(self, name, value):
        return value


@dataclass(frozen=True)
class Step(Free):
    """A Verlet step ``dt`` in seconds: ``None`` (the model's default) or a number > 0 (its
    stability limit is checked when the model runs)."""

    doc: str = "Verlet step (s); None: the model's default"

    def check(self, name, value):
        return None if value is None else checks.number(name, value, 0, lo_open=True)


def reduced_integrator(integrator, dt) -> str:
    """The reduced model's integrator: the one given, else ``"verlet"`` if a step ``dt`` is
    given (a step means Verlet), else ``"exact"``; the exact one refuses a step."""
    if integrator is None:
        integrator = "exact" if dt is None else "verlet"
    checks.choice("integrator", integrator, INTEGRATORS)
    if integrator == "exact" and dt is not None:
        raise ValueError(f"dt = {dt!r}: the exact integrator takes no step; give "
                         "integrator='verlet' to run with a step")
    return integrator
