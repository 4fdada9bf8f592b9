"""The four models as values: one registry that analysis, sweeps and the app read.

    from tapcore.models import model, MODELS, SIMULATED

    m = model("reduced", params, integrator="exact")
    res = m.simulate(50)                    # the one Result type
    m.with_params(params.copy(f=20.0))      # same options, other parameters

A model is its ``params`` (a ``ColumnParams``) and its ``options``, checked against the class's
``OPTIONS``: allowed values with the default first, or ``Free`` for an open value (a step
``dt``).  An option given as ``None`` takes its default.  The simulated models (``SIMULATED``)
share ``simulate``, ``iterate``, ``rest_state``, ``rest_height``, ``coords``/``with_coords``
(the scaled state vector of Benettin's method) and ``flight_state``; the impact map has
``map_args``, ``orbit`` and ``lyapunov`` instead.  The functional API (``simulate_dem``, ...)
is what they call: its keywords are the options.

Adding an option is adding it to the model's ``OPTIONS`` and handling it in its module; the
analysis verbs, the sweeps (``--option k=v``) and the app pick it up from here.  The model
modules are imported on first use, so that importing the registry costs nothing.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import ClassVar

import numpy as np

from . import checks
from .dem_choice import INTEGRATORS as DEM_INTEGRATORS
from .options import (
    CLOSURES,
    GAMMA_KINDS,
    GRAVITIES,
    INTEGRATORS,
    Free,
    Step,
    reduced_integrator,
)
from .params import ColumnParams, check_params


class Model:
    """A model with its parameters and options (see the module docstring)."""

    name = ""
    OPTIONS: ClassVar[dict] = {}
    #: Why a ``dt`` is refused, for a model that takes no step.
    NO_STEP = "this model takes no step"
    simulated = True

    def __init__(self, params: ColumnParams | None = None, **options):
        if params is None:
            params = ColumnParams()
        self.params = check_params(params)
        self.options = self.check_options(options)

    @classmethod
    def check_options(cls, given: dict) -> dict:
        """Every option's value: the given ones checked, the others their defaults."""
        given = {k: v for k, v in given.items() if v is not None}
        if "dt" in given and "dt" not in cls.OPTIONS:
            raise ValueError(f"dt = {given['dt']!r}: {cls.NO_STEP}")
        unknown = set(given) - set(cls.OPTIONS)
        if unknown:
            raise ValueError(f"option(s) {sorted(unknown)} are not options of model "
                             f"{cls.name!r}; its options: {sorted(cls.OPTIONS)}")
        out = {}
        for key, allowed in cls.OPTIONS.items():
            if isinstance(allowed, Free):
                out[key] = allowed.check(key, given.get(key, allowed.default))
            else:
                out[key] = checks.choice(key, given.get(key, allowed[0]), allowed)
        return out

    def with_params(self, params: ColumnParams) -> Model:
        """The same model and options at other parameters."""
        return type(self)(params, **self.options)

    def with_options(self, **changes) -> Model:
        return type(self)(self.params, **{**self.options, **changes})

    def __eq__(self, other):
        return (type(other) is type(self) and self.options == other.options
                and self.params.values() == other.params.values())

    def __hash__(self):
        return hash((self.name, tuple(sorted(self.params.values().items())),
                     tuple(sorted(self.options.items()))))

    def __repr__(self):
        opts = "".join(f", {k}={v!r}" for k, v in self.options.items())
        return f"model({self.name!r}{opts})"

    # -- what every simulated model shares ------------------------------------------------
    #: ``ybar`` of the results is ``ybar_scale`` times the bodies' mean centre.
    @property
    def ybar_scale(self) -> float:
        return 1.0

    @property
    def gravity(self) -> float:
        """The gravity its bodies fall under."""
        return self.params.g

    @property
    def gamma_kind(self) -> str:
        """The impact-map parameter that matches it: ``"gamma"`` (``g``) or ``"gamma_N"``."""
        return "gamma"

    def simulate(self, taps, record=(), record_dt=None, state=None):
        """Run ``taps`` whole taps (from rest, or continuing ``state``): a ``Result``."""
        return self._call("simulate")(self.params, taps, record=record, record_dt=record_dt,
                                      state=state, **self.options)

    def iterate(self, taps=None, record=(), record_dt=None, state=None):
        """One ``Result`` per tap (forever if ``taps`` is None)."""
        return self._call("iterate")(self.params, taps, record=record, record_dt=record_dt,
                                     state=state, **self.options)

    def rest_height(self) -> float:
        """``ybar`` (m) of ``rest_state``: every rest height derives from the start state (the
        DEM's ``equilibrium`` for the soft models)."""
        return self.ybar_scale * float(np.mean(self._yv(self.rest_state())[0]))

    def coords(self, state) -> np.ndarray:
        """A tap-start state as one vector: positions over ``d``, then velocities over
        ``sqrt(g d)``, both times ``ybar_scale`` (the reduced model's are ``z`` and ``dz/dt``)."""
        y, v = self._yv(state)
        p, s = self.params, self.ybar_scale
        return np.concatenate((np.atleast_1d(y) * s / p.d,
                               np.atleast_1d(v) * s / math.sqrt(p.g * p.d)))

    def with_coords(self, state, coords):
        """``state`` with its positions and velocities replaced by ``coords`` (``coords``'
        layout); the contact history is kept and the forces re-evaluated."""
        p, s = self.params, self.ybar_scale
        n = coords.size // 2
        return self._with_yv(state, coords[:n] * p.d / s,
                             coords[n:] * math.sqrt(p.g * p.d) / s)

    @staticmethod
    def _yv(state):
        if hasattr(state, "y"):  # the Verlet column's state (DEM, reduced Verlet)
            return state.y, state.v
        return state.Y, state.V

    def _call(self, verb):
        raise NotImplementedError


class DEM(Model):
    """The whole column, eqs. 1-7 (``tapcore.dem``); ``integrator`` ``"auto"`` (the faster of
    the two where the exact one applies, ``tapcore.dem_choice``), ``"verlet"`` (steps ``dt``)
    or ``"exact"`` (``tapcore.dem_exact``, no step)."""

    name = "dem"
    #: ``residual``: law A's residual-overlap rule (``tapcore.dem.residual_code``).
    OPTIONS: ClassVar[dict] = {"integrator": DEM_INTEGRATORS, "dt": Step(),
                               "residual": ("keep", "lower")}

    @classmethod
    def check_options(cls, given):
        out = super().check_options(given)
        if out["integrator"] == "exact" and (out["dt"] is not None or out["residual"] != "keep"):
            from .dem_choice import choose
            choose(ColumnParams(), "exact", out["dt"], out["residual"])  # its ValueError
        return out

    def _call(self, verb):
        from . import dem
        return {"simulate": dem.simulate_dem, "iterate": dem.iter_dem}[verb]

    def rest_state(self):
        from .dem import dem_state, equilibrium
        return dem_state(self.params, *equilibrium(self.params))

    def _with_yv(self, state, y, v):
        from .dem import dem_state
        return dem_state(self.params, y, v, state.k, state.a_max)

    def flight_state(self, Y, V):
        """The column as a rigid, uncompressed stack (spacing ``d``) with sphere 1 at ``Y``,
        moving at ``V``, at ``t = 0``."""
        from .dem import dem_state
        N = self.params.N
        return dem_state(self.params, Y + self.params.d * np.arange(N), np.full(N, V), 0,
                         np.zeros(N))


class Reduced(Model):
    """The reduced mass-centre model, eqs. 8-11 (``tapcore.reduced``): one ball, of mass
    ``N^2 m`` under ``g/N`` with the paper's ``closure`` (``tapcore.closures``: ``"block"`` and
    ``"column"`` give mass ``N m`` under ``g``).  ``integrator`` ``"exact"`` (no step) or
    ``"verlet"`` (``dt``); a ``dt`` without an integrator means Verlet."""

    name = "reduced"
    OPTIONS: ClassVar[dict] = {"integrator": INTEGRATORS, "dt": Step(), "closure": CLOSURES}

    @classmethod
    def check_options(cls, given):
        out = super().check_options({**given, "integrator": None})
        out["integrator"] = reduced_integrator(given.get("integrator"), out["dt"])
        return out

    @property
    def ball(self):
        """The closure's ball (``tapcore.closures.Ball``)."""
        from .closures import ball
        return ball(self.params, self.options["closure"])

    @property
    def ybar_scale(self):
        return self.ball.scale

    @property
    def gravity(self):
        return self.ball.gravity

    @property
    def gamma_kind(self):
        return "gamma_N" if self.options["closure"] == "paper" else "gamma"

    def rest_height(self) -> float:
        """``ybar`` at rest: the closure's map of its ball's start (the DEM's equilibrium)."""
        b = self.ball
        return b.scale * b.Y0 + b.offset

    def _call(self, verb):
        from . import reduced
        return {"simulate": reduced.simulate_reduced, "iterate": reduced.iter_reduced}[verb]

    def _column(self):
        from .reduced import reduced_model
        return reduced_model(self.params, self.options["closure"])

    def rest_state(self):
        if self.options["integrator"] == "exact":
            from .reduced_exact import rest_state
            return rest_state(self.params, self.ball)
        from .dem import make_state
        column = self._column()
        return make_state(column, *column.start)

    def _with_yv(self, state, y, v):
        if self.options["integrator"] == "exact":  # its contact mode is re-derived per segment
            return replace(state, Y=float(y[0]), V=float(v[0]), params=dict(state.params))
        from .dem import make_state
        return make_state(self._column(), y, v, state.k, state.a_max)

    def flight_state(self, Y, V):
        """The ball in flight at lab height ``Y``, velocity ``V``, at ``t = 0``."""
        if self.options["integrator"] == "exact":
            from .reduced_exact import FREE, ReducedExactState
            return ReducedExactState(k=0, t=0.0, Y=Y, V=V, mode=FREE, a_max=0.0,
                                     params=self.params.values(),
                                     closure=self.options["closure"])
        from .dem import make_state
        return make_state(self._column(), [Y], [V], 0, [0.0])


class HardBall(Model):
    """The exact hard ball, the ``K1 -> inf`` limit of the reduced model (``tapcore.hard_ball``),
    under ``gravity`` ``"g/N"`` (the reduced model's ball: ``ybar = N Y``) or ``"g"``."""

    name = "hard_ball"
    OPTIONS: ClassVar[dict] = {"gravity": GRAVITIES}
    NO_STEP = "the hard ball is event-driven and takes no step"

    @property
    def ybar_scale(self):
        return float(self.params.N) if self.options["gravity"] == "g/N" else 1.0

    @property
    def gravity(self):
        return self.params.g / self.ybar_scale

    @property
    def gamma_kind(self):
        return "gamma_N" if self.options["gravity"] == "g/N" else "gamma"

    def _call(self, verb):
        from . import hard_ball
        return {"simulate": hard_ball.simulate_hard_ball,
                "iterate": hard_ball.iter_hard_ball}[verb]

    def rest_state(self):
        from .hard_ball import rest_state
        return rest_state(self.params, self.options["gravity"])

    def _with_yv(self, state, y, v):
        # A ball put above the floor's rest height (y0 = 0 at a tap start) is in flight.
        return replace(state, Y=max(float(y[0]), self.params.r), V=float(v[0]), stuck=False,
                       params=dict(state.params))

    def flight_state(self, Y, V):
        from .hard_ball import HardBallState
        return HardBallState(k=0, t=0.0, Y=Y, V=V, stuck=False, gravity=self.options["gravity"],
                             params=self.params.values())


class ImpactMap(Model):
    """The high-bounce impact map, eqs. 13-14 (``tapcore.impact_map``): ``gamma`` with ``g``
    (``gamma_kind="gamma"``) or ``g/N`` (``"gamma_N"``, the reduced model's own), ``e = e_f``."""

    name = "map"
    OPTIONS: ClassVar[dict] = {"gamma_kind": GAMMA_KINDS}
    NO_STEP = "the impact map has no time step"
    simulated = False

    @property
    def ybar_scale(self):
        return float(self.params.N) if self.gamma_kind == "gamma_N" else 1.0

    @property
    def gravity(self):
        return self.params.g / self.ybar_scale

    @property
    def gamma_kind(self):
        return self.options["gamma_kind"]

    def map_args(self, gamma=None) -> tuple[float, float, float]:
        """``(gamma, e, omega_T)`` (``gamma`` overrides the one of ``params``)."""
        p = self.params
        if gamma is None:
            gamma = p.gamma if self.gamma_kind == "gamma" else p.gamma_N
        return float(gamma), float(p.e_f), float(p.omega_T)

    def rest_state(self) -> tuple[float, float]:
        """The physical start ``(theta, v) = (0, gamma)``: at rest on the floor, relaunched."""
        gamma, _, _ = self.map_args()
        return 0.0, gamma

    def rest_height(self) -> float:
        """The ball's centre at rest on the floor, ``r`` (in ``ybar``'s variable)."""
        return self.ybar_scale * self.params.r

    def orbit(self, n, theta0=0.0, v0=None):
        from .impact_map import impact_map_orbit
        return impact_map_orbit(*self.map_args(), n, theta0=theta0, v0=v0)

    def lyapunov(self, n, theta0=0.0, v0=None, transient=None):
        from .impact_map import LYAPUNOV_TRANSIENT, impact_map_lyapunov
        return impact_map_lyapunov(*self.map_args(), n, theta0=theta0, v0=v0,
                                   transient=LYAPUNOV_TRANSIENT if transient is None
                                   else transient)

    def simulate(self, *args, **kw):
        raise ValueError("the impact map is iterated (orbit), not simulated")

    iterate = simulate


#: Every model by name, the map first.
MODELS = {cls.name: cls for cls in (ImpactMap, HardBall, Reduced, DEM)}
#: The models that ``simulate`` (the others are maps).
SIMULATED = tuple(name for name, cls in MODELS.items() if cls.simulated)


def model(name: str, params: ColumnParams | None = None, **options) -> Model:
    """The model ``name`` (``MODELS``) at ``params`` (default ``ColumnParams()``)."""
    if name not in MODELS:
        raise ValueError(f"model = {name!r} is not one of {tuple(MODELS)}")
    return MODELS[name](params, **options)


def model_of(result, params: ColumnParams | None = None) -> Model:
    """The model that produced ``result`` (its choice options are in ``result.extra``)."""
    cls = MODELS[result.model]
    options = {k: v for k, v in result.extra.items()
               if k in cls.OPTIONS and not isinstance(cls.OPTIONS[k], Free)}
    return cls(ColumnParams(**result.params) if params is None else params, **options)


def as_model(m, params: ColumnParams | None = None, **options) -> Model:
    """``m`` as a model value: a name (with ``params`` and ``options``), or a model (moved to
    ``params`` if given; ``options`` change its own)."""
    if isinstance(m, Model):
        m = m.with_options(**options) if options else m
        return m if params is None else m.with_params(params)
    return model(m, params, **options)
