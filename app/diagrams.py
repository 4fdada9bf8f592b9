"""The impact map's orbit and the orbit diagram at the current controls: computed in the run's
worker (they take tens of ms, which the event loop that serves every session must not spend),
cached while only the diagram's own axis parameter moves, and recomputed over a zoomed box."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from tapcore import ColumnParams

from .events import BranchOrbit, Diagram, MapOrbit, Problem
from .models import PRESET_STEPPED
from .state import BIF_MODELS
from .workers import PARALLEL

#: Map orbit: iterates computed, and the last ones kept as the attractor.
MAP_ITERATES, MAP_KEEP = 1200, 400
#: The map's bifurcation diagram: parameter values, iterates, kept iterates.
BIF_VALUES, BIF_ITERATES, BIF_KEEP = 300, 700, 200
#: Values of the period-1 branch drawn over the diagram's range (each a few points at most).
BRANCH_VALUES = 600
#: The diagram depends on everything but its own axis parameter: that one is set to this.
AXIS_REFERENCE = {"gamma": {"a_over_d": 1.0}, "a_over_d": {"a_over_d": 1.0}, "f": {"f": 1.0}}


class Diagrams:
    """A session's map orbit and orbit diagram (``map_data``, ``bif_data``: the last sent)."""

    def __init__(self, state, outbox, calls, rerun):
        self.state, self.outbox, self.calls = state, outbox, calls
        self.rerun = rerun  # starts a run: a simulated diagram is computed by one
        self.map_data: MapOrbit | None = None
        self.bif_data: Diagram | None = None
        self._key = None
        self._zoom = None  # (axis, mode, lo, hi) of a zoomed diagram

    # -- the map's orbit -----------------------------------------------------------------------
    def compute_map(self, p: ColumnParams, gen: int | None = None) -> None:
        """The map from rest (its attractor, and the run's taps) and on the period-1 branch."""
        s, models = self.state, self.state.models
        self.calls["map"] += 1
        gamma = s.map_gamma(p)
        with PARALLEL:  # held only while a kernel runs: the event loop may wait
            rest = models.map_walk(p, s.gamma_mode, n=MAP_ITERATES).tail(MAP_KEEP)
            lam = models.map_lyapunov(p, s.gamma_mode, MAP_ITERATES)
            run = models.map_walk(p, s.gamma_mode, taps=s.taps)
            branch = self._branch_orbit(p)
        # the column closure's ball, once calibrated (the run calibrates it first; a failed
        # calibration is told by its model's panels, and the map is drawn without it)
        closure = "reduced_column" in s.needs() and models.calibrated(p)
        ball = models.ball(p, "column") if closure else None
        # A locked orbit (relaunched from rest, lambda = -inf) is periodic from its relaunch
        # on, often beyond the usual 32: look up to the window's half.
        period = models.classify(rest.v, MAP_KEEP // 2 if lam == -math.inf else 32)
        self.map_data = MapOrbit(rest.theta, rest.v, gamma, p.omega_T, p.e_f, period, lam,
                                 rest.cycle_taps(period.period), run, branch, ball)
        self.outbox.send(self.map_data, gen)

    def _branch_orbit(self, p: ColumnParams) -> BranchOrbit:
        """The period-1 branch at the current parameter, followed along the diagram's axis."""
        s, models = self.state, self.state.models
        branch = models.map_branch(p, s.bif_axis, s.gamma_mode, [self.marker(p)])
        if branch.last is None or not branch.x:
            return BranchOrbit(s.bif_axis, branch.start, branch.ends)
        orbit = models.map_walk(p, s.gamma_mode, n=MAP_KEEP, start=branch.last)
        lam = models.map_lyapunov(p, s.gamma_mode, MAP_ITERATES, start=branch.last)
        period = models.classify(np.stack([orbit.theta, orbit.v], axis=1), MAP_KEEP // 4)
        return BranchOrbit(s.bif_axis, branch.start, branch.ends, orbit.theta, orbit.v, period,
                           lam)

    # -- the diagram ---------------------------------------------------------------------------
    def key(self, p: ColumnParams) -> tuple:
        """What the diagram depends on: everything but its own axis parameter."""
        s = self.state
        base = p.copy(**AXIS_REFERENCE[s.bif_axis])
        return (s.bif_model, s.bif_axis, s.gamma_mode, tuple(sorted(base.values().items())),
                self._zoom)

    def range(self, p: ColumnParams) -> tuple[float, float]:
        s = self.state
        if self._zoom is not None and self._zoom[:2] == (s.bif_axis, s.gamma_mode):
            return self._zoom[2:]
        shown = s.scene_obj.diagram_range  # the scene's box, in its map parameter
        if shown is not None and s.bif_axis != "f" and s.gamma_mode == s.scene_obj.gamma_mode:
            per_unit = 1.0 if s.bif_axis == "gamma" else s.map_gamma(p.copy(a_over_d=1.0))
            return shown[0] / per_unit, shown[1] / per_unit
        if s.bif_axis == "a_over_d":
            return 0.0, 2.0
        if s.bif_axis == "f":
            return 1.0, 40.0
        return 0.0, 2.0 * s.map_gamma(p.copy(a_over_d=1.0))

    def marker(self, p: ColumnParams) -> float:
        """The current parameter on the diagram's axis: where the marker goes."""
        s = self.state
        return s.map_gamma(p) if s.bif_axis == "gamma" else getattr(p, s.bif_axis)

    def compute_bifurcation(self, p: ColumnParams, gen: int | None = None) -> None:
        """The map's diagram (recomputed only when its key changes; the marker always moves)."""
        key = self.key(p)
        if key != self._key or self.bif_data is None:
            self._key = key
            self.calls["bifurcation"] += 1
            self.bif_data = self._map_diagram(p)
        self.bif_data = dataclasses.replace(self.bif_data, marker=self.marker(p))
        self.outbox.send(self.bif_data, gen)

    def _map_diagram(self, p: ColumnParams) -> Diagram:
        s = self.state
        lo, hi = self.range(p)
        x = np.linspace(lo, hi, BIF_VALUES)
        gamma, omega_T = self._map_parameters(p, x)
        with PARALLEL:
            _, v = s.models.map_diagram(gamma, p.e_f, omega_T, BIF_ITERATES)
            branch = s.models.map_branch(p, s.bif_axis, s.gamma_mode,
                                         np.linspace(lo, hi, BRANCH_VALUES))
        return Diagram(np.repeat(x, BIF_KEEP), v[:, -BIF_KEEP:].ravel(), (lo, hi), s.bif_axis,
                       s.gamma_mode, self.marker(p), "map", branch=branch)

    def _map_parameters(self, p: ColumnParams, x: np.ndarray):
        """Map parameters (gamma, omega T) along the diagram's axis, from ``ColumnParams``."""
        s = self.state
        if s.bif_axis == "gamma":
            return x, np.full_like(x, p.omega_T)
        if s.bif_axis == "a_over_d":
            per_unit = s.map_gamma(p.copy(a_over_d=1.0))  # gamma is linear in a (eq. 13)
            return x * per_unit, np.full_like(x, p.omega_T)
        ps = [p.copy(f=float(fi)) for fi in x]
        return np.array([s.map_gamma(q) for q in ps]), np.array([q.omega_T for q in ps])

    def stream_bifurcation(self, runner, alive, gen, p: ColumnParams) -> None:
        """The reduced model's or the DEM's orbit diagram (``ybar/d`` at the tap starts, the map
        S of eq. 15) over the diagram's axis, one value per compute slot, sent as it fills in."""
        s = self.state
        key = self.key(p)
        if key == self._key and self.bif_data is not None:  # the same: only the marker moves
            self.bif_data = dataclasses.replace(self.bif_data, marker=self.marker(p))
            self.outbox.send(self.bif_data, gen)
            return
        kind, n, transient, keep = BIF_MODELS[s.bif_model]
        lo, hi = self.range(p)
        x = np.linspace(lo, hi, n + 1)[1:] if lo == 0.0 else np.linspace(lo, hi, n)
        name, values = self._sim_axis(p, x)
        dt = s.dt(p) if kind in PRESET_STEPPED else None
        problem = s.limits.diagram_problem(p, n * (transient + keep), dt) if dt else None
        if problem:
            self.outbox.send(Problem(problem), gen)
            return
        self.calls[f"bifurcation_{kind}"] += 1
        columns = s.models.diagram_columns(kind, name, values, base=p, transient=transient,
                                           keep=keep, dt=dt)
        xs, ys = [], []
        try:
            for k, (i, _value, samples) in enumerate(runner.gated(columns, alive)):
                xs.append(np.full(samples.shape[0], x[i]))
                ys.append(samples[:, 0])
                self.bif_data = Diagram(np.concatenate(xs), np.concatenate(ys), (lo, hi),
                                        s.bif_axis, s.gamma_mode, self.marker(p), s.bif_model,
                                        (k + 1, n))
                self.outbox.send_chunk(self.bif_data, gen, first=k == 0)
        finally:
            columns.close()
        if alive():
            self._key = key

    def _sim_axis(self, p: ColumnParams, x: np.ndarray):
        """The ``ColumnParams`` name and values behind the diagram's axis values ``x``."""
        s = self.state
        if s.bif_axis == "gamma":  # gamma is linear in a (eq. 13)
            return "a_over_d", x / s.map_gamma(p.copy(a_over_d=1.0))
        return s.bif_axis, x

    # -- the page's clicks and zooms -----------------------------------------------------------
    def set_from_click(self, x: float) -> None:
        """A click on the diagram at ``x`` sets the axis parameter."""
        s = self.state
        p = s.column_params()
        if s.bif_axis == "gamma":
            per_unit = s.map_gamma(p.copy(a_over_d=1.0))
            errors = s.set_values({"a_over_d": round(max(x, 0.0) / per_unit, 4)}, "click")
        else:
            errors = s.set_values({s.bif_axis: round(float(x), 4)}, "click")
        if errors:
            s.fail("; ".join(errors))

    def zoom(self, lo: float | None = None, hi: float | None = None) -> None:
        """Recompute the diagram over ``[lo, hi]`` at full resolution (``None``: the default
        range), as DynamicalSystems' interactive orbit diagram does for a zoomed box."""
        s = self.state
        if lo is None or hi is None or not hi > lo:
            self._zoom = None
        else:
            floor = 1e-6 if s.bif_axis == "f" else 0.0  # f > 0; a and gamma >= 0
            self._zoom = (s.bif_axis, s.gamma_mode, max(lo, floor), max(hi, floor * 2))
        self._key = None
        if s.bif_model != "map":  # a simulated diagram is computed by a run
            self.rerun()
            return
        try:
            self.compute_bifurcation(s.column_params())
        except ValueError as exc:
            s.fail(str(exc))
