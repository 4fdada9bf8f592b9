"""tapcore.analysis: one set of verbs for the four models.

``orbit_diagram``/``iter_orbit_diagram`` (orbits.py), ``classify`` (periods.py), ``lyapunov``
(lyapunov.py), ``phase_map`` (phase.py), ``poincare`` (poincare.py), ``regime_map`` (regimes.py),
``period1_state``/``period1_seed`` (seeds.py).  ``model`` is everywhere a name of
``tapcore.models.MODELS`` (``"map"``, ``"hard_ball"``, ``"reduced"``, ``"dem"``) with the
model's options as keywords (``dt=``, ``integrator=``, ``gravity=``, ``gamma_kind=``), or a model
value; ``param`` one of ``gamma`` (map only), ``a_over_d``, ``f``, ``e`` (sets ``e_p`` and
``e_f``), ``tau_r``, ``N``.

Conventions (details in each module):

- The map's ``gamma`` is ``params.gamma`` (gravity ``g``) unless ``gamma_kind="gamma_N"``
  (``g/N``, the reduced model's own parameter); its ``e`` is ``e_f``.  The hard ball runs under
  ``g/N`` by default, so that its ``ybar = N Y`` compares with the reduced model's ``z`` and the
  DEM's mean.
- Samples of simulated models are ``ybar(kT)/d``; sections are ``(ybar - ybar_rest)/d`` and
  ``w/sqrt(g d)``.
- "Rest": for the map a relaunch (kinds 1 and 2 of ``map_step``); for the simulated models a tap
  sample within ``1e-3 d`` and ``0.05 sqrt(g d)`` of the rest state (``common.REST_TOL_*``).
- Locked orbits have exponent ``-inf`` with a reason, never NaN.
"""

from ..models import MODELS, SIMULATED, as_model, model
from .common import PARAMS
from .lyapunov import LyapunovResult, lyapunov
from .orbits import OrbitDiagram, iter_orbit_diagram, orbit_diagram
from .periods import KINDS, Classification, classify, classify_taps
from .phase import PhaseMap, phase_map
from .poincare import PoincareSection, poincare
from .regimes import RegimeMap, iter_regime_map, regime_map
from .seeds import period1_seed, period1_state

__all__ = [
    "KINDS",
    "MODELS",
    "PARAMS",
    "SIMULATED",
    "Classification",
    "LyapunovResult",
    "OrbitDiagram",
    "PhaseMap",
    "PoincareSection",
    "RegimeMap",
    "as_model",
    "classify",
    "classify_taps",
    "iter_orbit_diagram",
    "iter_regime_map",
    "lyapunov",
    "model",
    "orbit_diagram",
    "period1_seed",
    "period1_state",
    "phase_map",
    "poincare",
    "regime_map",
]
