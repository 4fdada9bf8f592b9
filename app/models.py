"""The app's one door into tapcore: every model the explorer runs, called by name.

No Panel and no physics here.  ``Models`` is a value each session holds; a test hands in a
stand-in (a slow or counting DEM) instead of patching a module.
"""

from __future__ import annotations

from tapcore import analysis, impact_map
from tapcore.accuracy import preset_dt
from tapcore.dem import iter_dem
from tapcore.hard_ball import simulate_hard_ball
from tapcore.reduced import simulate_reduced

#: The simulated models the explorer shows, with the options it runs them at: the hard ball
#: stands in for the reduced model's ball, so it feels the same gravity ``g/N``.
SIMULATED = {"dem": {}, "reduced": {}, "hard_ball": {"gravity": "g/N"}}
_SIMULATE = {"reduced": simulate_reduced, "hard_ball": simulate_hard_ball}


class Models:
    """tapcore's models as the explorer calls them."""

    def dem_taps(self, p, taps: int, *, dt: float, record, record_dt: float):
        """The DEM, one ``Result`` per tap (a generator: close it to stop)."""
        return iter_dem(p, taps, dt=dt, record=record, record_dt=record_dt)

    def simulate(self, kind: str, p, taps: int, *, record, record_dt: float):
        """A whole run of a cheap simulated model (``"reduced"`` or ``"hard_ball"``)."""
        return _SIMULATE[kind](p, taps, record=record, record_dt=record_dt,
                                    **SIMULATED[kind])

    def map_orbit(self, gamma, e, omega_T, n: int):
        """``n`` impact-map iterates ``(theta, v)`` from rest at a tap start (eqs. 13-14)."""
        return impact_map.impact_map_orbit(gamma, e, omega_T, n)

    def map_lyapunov(self, gamma, e, omega_T, n: int) -> float:
        """The map's largest Lyapunov exponent per iterate."""
        return float(impact_map.impact_map_lyapunov(gamma, e, omega_T, n)[0])

    def classify(self, samples, max_period: int):
        return analysis.classify(samples, max_period=max_period)

    def step(self, p, preset: str) -> float:
        """The DEM step of accuracy preset ``preset`` (``tapcore.accuracy.preset_dt``)."""
        return preset_dt(p, preset)

    def diagram_columns(self, kind: str, name: str, values, *, base, transient: int,
                        keep: int, dt):
        """A simulated model's orbit diagram over ``name = values``, continued from value to
        value: ``(index, value, samples)`` per value, as each finishes (close it to stop)."""
        return analysis.iter_orbit_diagram(kind, name, values, base=base, transient=transient,
                                           keep=keep, continuation=True, workers=1, dt=dt)
