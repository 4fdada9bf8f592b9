"""tapcore: the tapped granular column, headless (numpy + numba; no Panel, HoloViews or Bokeh).

Four models, one result type (``Result``):

- ``simulate_dem`` / ``iter_dem``: the whole column, eqs. 1-7 (DEM);
- ``simulate_reduced`` / ``iter_reduced``: the reduced mass-centre model, eqs. 8-11;
- ``simulate_hard_ball`` / ``iter_hard_ball``: its exact ``K1 -> inf`` limit, event-driven;
- ``impact_map_orbit`` (+ ``impact_map_jacobian``, ``impact_map_lyapunov``): eqs. 13-14.

The same models as values, with their options, are ``tapcore.models`` (``model("dem", params,
dt=...)``); analysis verbs that work on every model are in ``tapcore.analysis``; step presets in
``tapcore.presets``.
"""

import importlib

# Imported on first use (PEP 562), so that ``from tapcore.dem import simulate_dem`` in a fresh
# process loads only the DEM's modules and its first result stays under a second.
_WHERE = {
    "ColumnParams": "params", "DEMState": "dem", "HardBallState": "hard_ball", "Result": "result",
    "SimulationError": "errors", "equilibrium": "dem", "impact_map_jacobian": "impact_map",
    "impact_map_lyapunov": "impact_map", "impact_map_orbit": "impact_map", "iter_dem": "dem",
    "iter_hard_ball": "hard_ball", "iter_reduced": "reduced", "simulate_dem": "dem",
    "simulate_hard_ball": "hard_ball", "simulate_reduced": "reduced", "model": "models",
    "MODELS": "models", "preset_dt": "presets",
}
__all__ = [
    "MODELS", "ColumnParams", "DEMState", "HardBallState", "Result", "SimulationError",
    "equilibrium",
    "impact_map_jacobian", "impact_map_lyapunov", "impact_map_orbit", "iter_dem",
    "iter_hard_ball", "iter_reduced", "model", "preset_dt", "simulate_dem", "simulate_hard_ball",
    "simulate_reduced",
]
__version__ = "0.1.0"


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module 'tapcore' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))
