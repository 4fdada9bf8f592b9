"""The grid of a sweep: model, parameter axes, taps, transient and accuracy preset.

A ``GridSpec`` is validated in full when it is built, before any work is scheduled: an unknown
parameter, an empty or repeated axis, or a value ``ColumnParams`` refuses raises ``ValueError``
naming the axis, the value and the allowed range.  The grid's points are the Cartesian product of
the axes in C order (the last axis varies fastest); point ``i`` belongs to batch
``i // batch_size``.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import asdict, dataclass, field

import numpy as np

from .. import checks, models, presets
from ..analysis.lyapunov import METHODS
from ..analysis.periods import MIN_SAMPLES
from ..params import ALIASES, ColumnParams, expand_aliases

MODELS = tuple(models.MODELS)

#: Step presets of the stepped models (``tapcore.presets``); the event-driven models (map, hard
#: ball) take no step and ignore the preset.
PRESETS = presets.NAMES

#: Model options a grid may set: each model's choice options (``tapcore.models``), the default
#: first.  Its step is the preset's.
MODEL_OPTIONS = {name: {k: v for k, v in cls.OPTIONS.items() if not isinstance(v, models.Free)}
                 for name, cls in models.MODELS.items()}

#: ``e`` sets ``e_p`` and ``e_f`` together (``ColumnParams``' aliases); ``gamma`` (the map only)
#: replaces the ``gamma`` derived from ``a_over_d``, ``f`` and ``e_f``.
AXIS_ALIASES = ALIASES
MAP_ONLY_AXES = ("gamma",)

UNITS = {"N": "1", "d": "m", "rho": "kg/m^3", "K1": "N/m", "e_p": "1", "e_f": "1", "e": "1",
         "a_over_d": "1", "f": "Hz", "tau_r": "s", "g": "m/s^2", "gamma": "1"}

_NUMERIC = ("N", "d", "rho", "K1", "e_p", "e_f", "a_over_d", "f", "tau_r", "g")
_SETTABLE = _NUMERIC + ("contact_law", "penalty")


@dataclass(frozen=True)
class GridSpec:
    """A sweep: ``model`` over the Cartesian product of ``axes`` (name -> values).

    ``base`` holds the fixed ``ColumnParams`` values; ``taps`` samples are kept per point after
    ``transient`` taps (iterates, for the map); ``preset`` picks the step of the stepped models;
    ``lyapunov`` asks for the largest exponent per point, by ``lyapunov_method`` for the
    simulated models (``"benettin"``, or ``"tangent"`` for the DEM with
    ``integrator = "exact"``: ``tapcore.analysis.lyapunov``); ``batch_size`` points make one
    task.
    """

    model: str
    axes: dict
    taps: int = 100
    transient: int = 0
    preset: str = "default"
    base: dict = field(default_factory=dict)
    options: dict = field(default_factory=dict)
    lyapunov: bool = True
    batch_size: int = 8
    lyapunov_method: str = "benettin"

    def __post_init__(self):
        axes = {str(k): _axis_values(k, v) for k, v in dict(self.axes).items()}
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "base", dict(self.base))
        object.__setattr__(self, "options", dict(self.options))
        _validate(self)

    # -- shape --------------------------------------------------------------------------------
    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(v) for v in self.axes.values())

    @property
    def n_points(self) -> int:
        return math.prod(self.shape)

    @property
    def n_batches(self) -> int:
        return -(-self.n_points // self.batch_size)

    def batch_slice(self, b: int) -> slice:
        return slice(b * self.batch_size, min((b + 1) * self.batch_size, self.n_points))

    def point_coords(self, i: int) -> dict:
        """The axis values of flat point ``i``."""
        idx = np.unravel_index(i, self.shape)
        return {k: v[j] for (k, v), j in zip(self.axes.items(), idx)}

    def flat_coords(self) -> dict:
        """Each axis's value at every point, as flat arrays (C order)."""
        mesh = np.meshgrid(*[np.asarray(v) for v in self.axes.values()], indexing="ij")
        return {k: m.ravel() for k, m in zip(self.axes, mesh)}

    def point_params(self, i: int) -> ColumnParams:
        """The ``ColumnParams`` of point ``i`` (``gamma``, if an axis, is not one of them)."""
        return column_params(self.base, self.point_coords(i))

    def model_at(self, params: ColumnParams) -> models.Model:
        """The grid's model at ``params``: its options, and the preset's step if it takes one."""
        step = {}
        if "dt" in models.MODELS[self.model].OPTIONS:
            step = {"dt": presets.preset_dt(params, self.preset, self.model)}
        return models.model(self.model, params, **self.options, **step)

    def point_model(self, i: int) -> models.Model:
        """The model of point ``i``."""
        return self.model_at(self.point_params(i))

    # -- serialisation ------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> GridSpec:
        return cls(**json.loads(text))

    @classmethod
    def from_toml(cls, path, **overrides) -> GridSpec:
        """Read a grid file (see ``parse_toml``); ``overrides`` replace its top-level keys."""
        with open(path, "rb") as fh:
            return cls(**{**parse_toml(tomllib.load(fh)), **overrides})


def column_params(base: dict, coords: dict) -> ColumnParams:
    """``ColumnParams`` from the fixed values and one point's axis values (``e`` expanded)."""
    point = {name: int(value) if name == "N" and float(value).is_integer() else float(value)
             for name, value in coords.items() if name not in MAP_ONLY_AXES}
    return ColumnParams(**{**expand_aliases(base), **expand_aliases(point)})


def parse_toml(doc: dict) -> dict:
    """The ``GridSpec`` keywords of a grid file.

    Example::

        model = "dem"
        taps = 100
        transient = 50
        preset = "interactive"
        [base]                  # fixed ColumnParams values
        N = 20
        [axes]                  # a list, or {start, stop, num} for a linspace
        a_over_d = [0.25, 0.5, 0.75]
        f = {start = 5, stop = 30, num = 6}
        [options]               # model keywords, e.g. gravity = "g" for the hard ball
    """
    known = set(GridSpec.__dataclass_fields__)
    unknown = set(doc) - known
    if unknown:
        raise ValueError(f"grid file: unknown key(s) {sorted(unknown)}; known: {sorted(known)}")
    if "axes" not in doc or "model" not in doc:
        raise ValueError("grid file: 'model' and an [axes] table are required")
    return dict(doc)


def parse_axis(text: str) -> tuple[str, list]:
    """``"name=v1,v2,..."`` or ``"name=start:stop:num"`` (a linspace) from the command line."""
    name, sep, values = text.partition("=")
    if not sep or not name.strip():
        raise ValueError(f"axis {text!r}: expected name=v1,v2,... or name=start:stop:num")
    values = values.strip()
    try:
        if ":" in values:
            start, stop, num = values.split(":")
            return name.strip(), {"start": float(start), "stop": float(stop), "num": int(num)}
        return name.strip(), [float(v) for v in values.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"axis {text!r}: values must be numbers "
                         f"(name=v1,v2,... or name=start:stop:num)") from None


def parse_setting(text: str) -> tuple[str, object]:
    """``"name=value"`` for a fixed parameter or model option: number, bool or string."""
    name, sep, value = text.partition("=")
    if not sep:
        raise ValueError(f"setting {text!r}: expected name=value")
    value = value.strip()
    for convert in (int, float):
        try:
            return name.strip(), convert(value)
        except ValueError:
            pass
    if value.lower() in ("true", "false"):
        return name.strip(), value.lower() == "true"
    return name.strip(), value


# -- validation -------------------------------------------------------------------------------
def _axis_values(name, values) -> list:
    if isinstance(values, dict):
        if set(values) != {"start", "stop", "num"}:
            raise ValueError(f"axis {name}: a range needs exactly start, stop and num; "
                             f"got {sorted(values)}")
        values = np.linspace(values["start"], values["stop"], int(values["num"])).tolist()
    if isinstance(values, (str, bytes)) or not hasattr(values, "__len__"):
        raise ValueError(f"axis {name}: expected a list of values, got {values!r}")
    out = []
    for v in values:
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise ValueError(f"axis {name}: value {v!r} is not a number")
        # A non-integer N is kept as a float so that ColumnParams refuses it by name.
        out.append(int(v) if name == "N" and float(v).is_integer() else float(v))
    return out


def _validate(spec: GridSpec) -> None:
    if spec.model not in MODELS:
        raise ValueError(f"model = {spec.model!r} is not one of {MODELS}")
    if spec.preset not in PRESETS:
        raise ValueError(f"preset = {spec.preset!r} is not one of {PRESETS}")
    for name, lo in (("taps", MIN_SAMPLES), ("transient", 0), ("batch_size", 1)):
        object.__setattr__(spec, name, checks.integer(name, getattr(spec, name), lo))
    if not isinstance(spec.lyapunov, bool):
        raise ValueError(f"lyapunov = {spec.lyapunov!r} must be true or false")
    checks.choice("lyapunov_method", spec.lyapunov_method, METHODS)
    if spec.lyapunov_method == "tangent" and (
            spec.model != "dem" or spec.options.get("integrator") != "exact"):
        raise ValueError("lyapunov_method = 'tangent' is the exact DEM's: give model = 'dem' "
                         "with the option integrator = 'exact'")
    _check_base(spec)
    _check_options(spec)
    _check_axes(spec)
    spec.model_at(column_params(spec.base, {}))  # the options and the preset's step agree


def _check_base(spec):
    unknown = set(spec.base) - set(_SETTABLE) - set(AXIS_ALIASES)
    if unknown:
        raise ValueError(f"base: unknown parameter(s) {sorted(unknown)}; "
                         f"known: {sorted(_SETTABLE)}")
    clash = _targets(spec.base) & _targets(spec.axes)
    if clash:
        raise ValueError(f"parameter(s) {sorted(clash)} given both by an axis and in base")
    both = [a for a, targets in AXIS_ALIASES.items() if a in spec.base
            and set(targets) & set(spec.base)]
    if both:
        raise ValueError(f"base: {both[0]!r} sets {AXIS_ALIASES[both[0]]}; do not give both")
    column_params(spec.base, {})  # each fixed value in range


def _check_options(spec):
    allowed = MODEL_OPTIONS[spec.model]
    for key, value in spec.options.items():
        if key not in allowed:
            raise ValueError(f"option {key!r} is not one of model {spec.model!r}'s options "
                             f"{sorted(allowed)} (its step is the preset's)")
        checks.choice(f"option {key}", value, allowed[key])


def _check_axes(spec):
    if not spec.axes:
        raise ValueError("the grid has no axes; give at least one (e.g. a_over_d=0.25,0.5)")
    own = () if models.MODELS[spec.model].simulated else MAP_ONLY_AXES
    known = _NUMERIC + tuple(AXIS_ALIASES) + own
    for name, values in spec.axes.items():
        if name not in known:
            raise ValueError(f"axis {name!r} is not a parameter of model {spec.model!r}; "
                             f"known: {sorted(known)}")
        if not values:
            raise ValueError(f"axis {name} is empty; give at least one value")
        if len(set(values)) != len(values):
            raise ValueError(f"axis {name} repeats a value: {values}")
        for v in values:
            _check_axis_value(spec, name, v)
    both = [a for a, targets in AXIS_ALIASES.items() if a in spec.axes
            and set(targets) & set(spec.axes)]
    if both:
        raise ValueError(f"axis {both[0]!r} sets {AXIS_ALIASES[both[0]]}; "
                         f"do not give those as axes too")


def _check_axis_value(spec, name, value):
    if name in MAP_ONLY_AXES:
        if not (math.isfinite(value) and value >= 0):
            raise ValueError(f"axis gamma: gamma = {checks.shown(value)} is outside the allowed "
                             "range [0, inf)")
        return
    try:
        column_params(spec.base, {name: value})
    except ValueError as err:
        raise ValueError(f"axis {name}: {err}") from None


def _targets(names) -> set:
    """The ColumnParams values that ``names`` set (``e`` sets two)."""
    return {t for n in names for t in AXIS_ALIASES.get(n, (n,))}
