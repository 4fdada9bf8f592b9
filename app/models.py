"""The app's one door into tapcore: every model the explorer runs, through tapcore's registry
(``tapcore.models``: models as values, each with its options).

No Panel and no physics here.  ``Models`` is a value each session holds; a test hands in a
stand-in (a slow or counting DEM) instead of patching a module.
"""

from __future__ import annotations

from tapcore import analysis, closures
from tapcore.impact_map import impact_map_orbit
from tapcore.models import model
from tapcore.presets import preset_dt

from . import branches

#: The options the explorer runs each model at (the others: the registry's defaults). The hard
#: ball stands in for the reduced model's ball, so it feels the same gravity ``g/N``.
#: ``reduced_column`` is the reduced model with the column closure (a ball of mass N m under g
#: that tracks the column's mass centre, docs/closures.md), shown beside the paper's.
OPTIONS = {"dem": {}, "reduced": {}, "reduced_column": {"closure": "column"},
           "hard_ball": {"gravity": "g/N"}}
#: The registry's name of each model the explorer runs (where it differs).
REGISTRY = {"reduced_column": "reduced"}
#: The models run at the accuracy preset's step (the others at their own default).
PRESET_STEPPED = ("dem",)


class Models:
    """tapcore's models as the explorer calls them."""

    def dem_taps(self, p, taps: int, *, dt: float, record, record_dt: float):
        """The DEM, one ``Result`` per tap (a generator: close it to stop)."""
        return model("dem", p, **OPTIONS["dem"], dt=dt).iterate(taps, record=record,
                                                                 record_dt=record_dt)

    def simulate(self, kind: str, p, taps: int, *, record, record_dt: float):
        """A whole run of a simulated model at the explorer's options."""
        return model(REGISTRY.get(kind, kind), p, **OPTIONS[kind]).simulate(
            taps, record=record, record_dt=record_dt)

    def map_orbit(self, p, gamma_kind: str, n: int):
        """``n`` impact-map iterates ``(theta, v)`` from rest at a tap start (eqs. 13-14)."""
        return model("map", p, gamma_kind=gamma_kind).orbit(n)

    def map_lyapunov(self, p, gamma_kind: str, n: int, start=None) -> float:
        """The map's largest Lyapunov exponent per iterate (from rest, or from ``start``)."""
        m = model("map", p, gamma_kind=gamma_kind)
        if start is None:
            return float(m.lyapunov(n)[0])
        return float(m.lyapunov(n, theta0=start[0], v0=start[1])[0])

    def map_walk(self, p, gamma_kind: str, **kw) -> branches.Walk:
        """The map's iterates with their kinds and tap times (``branches.walk``)."""
        return branches.walk(*model("map", p, gamma_kind=gamma_kind).map_args(), **kw)

    def map_branch(self, p, param: str, gamma_kind: str, values) -> branches.Branch:
        """The map's period-1 branch along ``param`` at ``values`` (``branches.follow``)."""
        return branches.follow(p, param, gamma_kind, values)

    def map_diagram(self, gamma, e, omega_T, n: int):
        """The map's iterates at many ``(gamma, omega T)`` at once (the orbit diagram)."""
        return impact_map_orbit(gamma, e, omega_T, n)

    def classify(self, samples, max_period: int):
        return analysis.classify(samples, max_period=max_period)

    def ball(self, p, closure: str):
        """The reduced model's ball under ``closure`` (``tapcore.closures.ball``; the column
        closure calibrates once per column)."""
        return closures.ball(p, closure)

    def calibrated(self, p) -> bool:
        """Whether the column closure's ball for ``p`` is ready (no calibrating DEM run)."""
        return closures.calibrated(p)

    def classify_taps(self, kind: str, p, tap_samples, **kw):
        """The period class of a run's tap samples (``tapcore.analysis.classify_taps``)."""
        return analysis.classify_taps(kind, p, tap_samples, **kw)

    def rest_height(self, p) -> float:
        """``ybar`` at rest, the start of every run (``Model.rest_height``)."""
        return model("dem", p).rest_height()

    def step(self, p, preset: str) -> float:
        """The DEM step of accuracy preset ``preset`` (``tapcore.presets``)."""
        return preset_dt(p, preset, "dem")

    def diagram_columns(self, kind: str, name: str, values, *, base, transient: int,
                        keep: int, dt):
        """A simulated model's orbit diagram over ``name = values``, continued from value to
        value: ``(index, value, samples)`` per value, as each finishes (close it to stop)."""
        return analysis.iter_orbit_diagram(kind, name, values, base=base, transient=transient,
                                           keep=keep, continuation=True, workers=1, dt=dt)
