"""tapcore: the tapped granular column, headless (numpy + numba; no Panel, HoloViews or Bokeh).

Four models, one result type (``Result``):

- ``simulate_dem`` / ``iter_dem``: the whole column, eqs. 1-7 (DEM);
- ``simulate_reduced`` / ``iter_reduced``: the reduced mass-centre model, eqs. 8-11;
- ``simulate_hard_ball`` / ``iter_hard_ball``: its exact ``K1 -> inf`` limit, event-driven;
- ``impact_map_orbit`` (+ ``impact_map_jacobian``, ``impact_map_lyapunov``): eqs. 13-14.

Analysis verbs that work on every model are in ``tapcore.analysis``.
"""

from .dem import DEMState, equilibrium, iter_dem, simulate_dem
from .errors import SimulationError
from .hard_ball import HardBallState, iter_hard_ball, simulate_hard_ball
from .impact_map import impact_map_jacobian, impact_map_lyapunov, impact_map_orbit
from .params import ColumnParams
from .reduced import iter_reduced, simulate_reduced
from .result import Result

__all__ = [
    "ColumnParams",
    "DEMState",
    "HardBallState",
    "Result",
    "SimulationError",
    "equilibrium",
    "impact_map_jacobian",
    "impact_map_lyapunov",
    "impact_map_orbit",
    "iter_dem",
    "iter_hard_ball",
    "iter_reduced",
    "simulate_dem",
    "simulate_hard_ball",
    "simulate_reduced",
]
__version__ = "0.1.0"
