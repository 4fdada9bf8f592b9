"""tapcore.analysis: one set of verbs for the four models (issue 3).

``orbit_diagram``/``iter_orbit_diagram`` (orbits.py), ``classify`` (periods.py), ``lyapunov``
(lyapunov.py), ``phase_map`` (phase.py), ``poincare`` (poincare.py), ``regime_map`` (regimes.py),
``period1_state`` (seeds.py).  ``model`` is one of ``"map"``, ``"hard_ball"``, ``"reduced"``,
``"dem"`` everywhere.
"""

from ._models import MODELS, PARAMS
from .lyapunov import LyapunovResult, lyapunov
from .orbits import OrbitDiagram, iter_orbit_diagram, orbit_diagram
from .periods import KINDS, Classification, classify
from .phase import PhaseMap, phase_map
from .poincare import PoincareSection, poincare
from .regimes import RegimeMap, iter_regime_map, regime_map
from .seeds import period1_seed, period1_state

__all__ = [
           "KINDS",
           "MODELS",
           "PARAMS",
           "Classification",
           "LyapunovResult",
           "OrbitDiagram",
           "PhaseMap",
           "PoincareSection",
           "RegimeMap",
           "classify",
           "iter_orbit_diagram",
           "iter_regime_map",
           "lyapunov",
           "orbit_diagram",
           "period1_seed",
           "period1_state",
           "phase_map",
           "poincare",
           "regime_map",
]
