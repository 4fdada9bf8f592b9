"""``ColumnParams``: the parameters of the tapped column and the quantities derived from them.

Every model takes a ``ColumnParams``.  Bad values raise ``ValueError`` naming the parameter, the
value and the allowed range, when the object is built and whenever a value is set; so does a tap
the models cannot resolve (``docs/physics.md``, "Resolvable taps").  ``e`` is a shorthand for both
restitutions (``ALIASES``), accepted wherever values are given.
"""

from __future__ import annotations

import math

import param

from . import checks, config, presets

#: The most contact times a tap may last (``check_scales``): beyond, a time within the tap
#: carries a contact's duration to fewer than 7 digits, and the exact integrators' energy
#: balance fails (the reduced ball's at K1 = 1e18, 8e9 contact times, by 1e16 of the work).
MAX_CONTACTS_PER_TAP = 1e9

#: Names that set several parameters at once: ``e`` sets ``e_p`` and ``e_f``.
ALIASES = {"e": ("e_p", "e_f")}
#: A pulse must last at least this many floor contact times (docs/physics.md, "Resolvable taps").
PULSE_CONTACTS = 3.0
#: The parameters a pulse's resolution depends on, and how the ratio pulse / (PULSE_CONTACTS
#: contact times) scales with each: ``ratio ~ value**power`` (``e_f`` enters as ``1 + e_f``).
TAP_POWERS = {"f": -1.0, "K1": 0.5, "d": -1.5, "rho": -0.5, "e_f": -1.0}


def expand_aliases(values: dict) -> dict:
    """``values`` with each alias replaced by the parameters it sets (``ValueError`` if one of
    those is given too)."""
    out = {k: v for k, v in values.items() if k not in ALIASES}
    for alias, targets in ALIASES.items():
        if alias in values:
            both = [t for t in targets if t in values]
            if both:
                raise ValueError(f"{alias} sets {targets}; do not give {both} as well")
            out.update(dict.fromkeys(targets, values[alias]))
    return out


class _Checked(param.Number):
    """A finite real number in ``(lo, hi)`` / ``[lo, hi]``, with one clear error message."""

    __slots__ = ["hi", "hi_open", "integer", "lo", "lo_open"]

    def __init__(self, default, *, lo=None, hi=None, lo_open=False, hi_open=True,
                 integer=False, **kw):
        self.lo, self.hi, self.lo_open, self.hi_open = lo, hi, lo_open, hi_open
        self.integer = integer
        super().__init__(default=default, **kw)

    def __set__(self, obj, val):
        """Set, then check the tap as a whole; a value that leaves the tap unresolvable is undone
        and refused (an object is never left half-set).  A numpy scalar or 0-d array is kept as
        the Python number it holds."""
        val = checks.plain(val)
        initialized = obj is not None and obj._param__private.initialized
        if not initialized:
            return super().__set__(obj, val)
        old = getattr(obj, self.name)
        super().__set__(obj, val)
        try:
            obj.check_scales()
            if self.name in TAP_POWERS:
                obj.check_tap(self.name)
        except ValueError:
            super().__set__(obj, old)
            raise

    def _validate(self, val):
        name = self.name or "value"
        if self.integer:
            checks.integer(name, val, self.lo, self.hi)
        else:
            checks.number(name, val, self.lo, self.hi, lo_open=self.lo_open,
                          hi_open=self.hi_open)


class ColumnParams(param.Parameterized):
    """A column of ``N`` spheres on a floor tapped by half-sine pulses (the paper's eqs. 1-7).

    Units are SI.  Derived quantities are read-only properties.
    """

    N = _Checked(config.N, lo=1, integer=True, doc="number of spheres")
    d = _Checked(config.D, lo=0, lo_open=True, doc="sphere diameter (m)")
    rho = _Checked(config.RHO, lo=0, lo_open=True, doc="density (kg/m^3)")
    K1 = _Checked(config.K1, lo=0, lo_open=True, doc="loading stiffness (N/m)")
    e_p = _Checked(config.E_P, lo=config.E_MIN, hi=1, hi_open=False,
                   doc="sphere-sphere restitution (config.E_MIN to 1)")
    e_f = _Checked(config.E_F, lo=config.E_MIN, hi=1, hi_open=False,
                   doc="sphere-floor restitution (config.E_MIN to 1)")
    a_over_d = _Checked(config.A_OVER_D, lo=0, doc="tap amplitude over diameter")
    f = _Checked(config.F, lo=0, lo_open=True, doc="pulse frequency (Hz); a pulse lasts 1/(2f)")
    tau_r = _Checked(config.TAU_R, lo=0, doc="rest between pulses (s)")
    g = _Checked(config.G, lo=0, lo_open=True, doc="gravity (m/s^2)")
    contact_law = param.Selector(default="walton-braun", objects=list(config.CONTACT_LAWS),
                                 doc="'walton-braun' (law A) or 'bilinear' (law B, eqs. 3-4)")
    penalty = param.Boolean(default=True, doc="penalty function F of eqs. 3-4 on or off")

    def __init__(self, **params):
        params = expand_aliases(params)
        unknown = set(params) - set(self.param)
        if unknown:
            raise ValueError(f"unknown parameter(s) {sorted(unknown)}; "
                             f"known: {sorted(p for p in self.param if p != 'name')}")
        law = params.get("contact_law")
        if law is not None and law not in config.CONTACT_LAWS:
            raise ValueError(f"contact_law = {law!r} is not one of {config.CONTACT_LAWS}")
        super().__init__(**params)
        self.N = int(self.N)
        self.check_scales()
        self.check_tap()

    def check_scales(self) -> None:
        """``ValueError`` if the values put a derived scale (the sphere's mass, the tap period,
        the contact time, the stable step) out of floating point: zero, infinite or overflowing."""
        try:
            scales = {"m": self.m, "T": self.T, "contact time": self.contact_time,
                      "dt_stable": self.dt_stable}
        except (OverflowError, ZeroDivisionError) as err:
            scales = {"a scale": f"{type(err).__name__}"}
        bad = [f"{k} = {v}" for k, v in scales.items()
               if not isinstance(v, float) or not (math.isfinite(v) and v > 0)]
        if bad:
            raise ValueError(f"{', '.join(bad)}: these values ({self._shown()}) put the "
                             "column's scales out of floating point")
        ratio = self.T / self.contact_time
        if ratio > MAX_CONTACTS_PER_TAP:
            raise ValueError(f"a tap of T = {self.T:.3g} s lasts {ratio:.3g} contact times "
                             f"({self.contact_time:.3g} s), above {MAX_CONTACTS_PER_TAP:.0e}: "
                             "a tap's clock no longer resolves a contact in floating point; "
                             "lower K1 or tau_r")

    def _shown(self) -> str:
        return ", ".join(f"{k} = {v:g}" for k, v in self.values().items()
                         if isinstance(v, float | int) and not isinstance(v, bool))

    def check_tap(self, name: str = "f") -> None:
        """``ValueError`` naming ``name``, its value and the range of it that resolves the tap,
        if the pulse lasts under ``PULSE_CONTACTS`` floor contact times (docs/physics.md,
        "Resolvable taps"); a floor at rest (``a_over_d = 0``) has no pulse to resolve."""
        ratio = self.pulse_duration / (PULSE_CONTACTS * self.contact_time_floor)
        if self.a_over_d == 0 or ratio >= 1.0:
            return
        value = getattr(self, name)
        power = TAP_POWERS[name]
        if name == "e_f":  # ratio ~ 1/(1 + e_f)
            top = (1.0 + value) * ratio - 1.0
            lo = config.E_MIN
            allowed = f"[{lo:g}, {top:.4g}]" if top >= lo else \
                f"empty (no e_f in [{lo:g}, 1] resolves it)"
        else:
            edge = value * ratio ** (-1.0 / power)  # where the ratio reaches 1
            allowed = f"[{edge:.4g}, inf)" if power > 0 else f"(0, {edge:.4g}]"
        raise ValueError(
            f"{name} = {value!r} is outside the range that resolves the tap, {allowed}: a "
            f"pulse lasts 1/(2f) = {self.pulse_duration:.3g} s, under {PULSE_CONTACTS:g} floor "
            f"contact times ({PULSE_CONTACTS:g} x {self.contact_time_floor:.3g} s at "
            f"d = {self.d:g} m, rho = {self.rho:g} kg/m^3, K1 = {self.K1:g} N/m, "
            f"e_f = {self.e_f:g}); lower f, or raise K1, or lower d or rho")

    @property
    def f_max(self) -> float:
        """The highest pulse frequency the models resolve at these values (``check_tap``)."""
        return 1.0 / (2.0 * PULSE_CONTACTS * self.contact_time_floor)

    # -- geometry and drive ------------------------------------------------------------------
    @property
    def r(self) -> float:
        return 0.5 * self.d

    @property
    def m(self) -> float:
        """Sphere mass ``rho pi d^3 / 6``."""
        return self.rho * math.pi * self.d**3 / 6.0

    @property
    def a(self) -> float:
        return self.a_over_d * self.d

    @property
    def omega(self) -> float:
        return 2.0 * math.pi * self.f

    @property
    def pulse_duration(self) -> float:
        """``pi/omega``: one half-sine pulse (eq. 1)."""
        return math.pi / self.omega

    @property
    def T(self) -> float:
        """Tap period ``pi/omega + tau_r``."""
        return self.pulse_duration + self.tau_r

    @property
    def omega_T(self) -> float:
        return self.omega * self.T

    # -- contacts -----------------------------------------------------------------------------
    @property
    def K2_floor(self) -> float:
        """Walton-Braun unloading stiffness at the floor, ``K1/e_f^2``."""
        return self.K1 / self.e_f**2

    @property
    def K2_pair(self) -> float:
        """Walton-Braun unloading stiffness between spheres, ``K1/e_p^2``."""
        return self.K1 / self.e_p**2

    def stiffest(self) -> tuple[float, float]:
        """The stiffest spring (floor, pair) under the chosen law.

        Law A unloads on ``K2 = K1/e^2``; law B loads on ``kappa (1 + eps) = K1`` and unloads on
        ``K1 e^2`` (the choice ``kappa (1 + eps) = K1`` gives both laws the same loading branch).
        """
        if self.contact_law == "walton-braun":
            return self.K2_floor, self.K2_pair
        return self.K1, self.K1

    @property
    def contact_time_floor(self) -> float:
        """Force duration of an isolated floor impact, ``(pi/2)(sqrt(m/K1) + sqrt(m/K2))``."""
        return 0.5 * math.pi * math.sqrt(self.m / self.K1) * (1.0 + self.e_f)

    @property
    def contact_time_pair(self) -> float:
        """Force duration of an isolated pair impact (effective mass ``m/2``)."""
        return 0.5 * math.pi * math.sqrt(0.5 * self.m / self.K1) * (1.0 + self.e_p)

    @property
    def contact_time(self) -> float:
        """The shorter of the floor and pair contact times."""
        if self.N == 1:
            return self.contact_time_floor
        return min(self.contact_time_floor, self.contact_time_pair)

    @property
    def omega_max(self) -> float:
        """Gershgorin bound on the column's highest frequency (``docs/physics.md``, "Time step
        and presets").

        Row sums of the stiffness matrix over ``m``: sphere 1 feels the floor and one pair,
        interior spheres two pairs.  For long chains this tends to ``2 sqrt(k/m)``.
        """
        kf, kp = self.stiffest()
        if self.N == 1:
            k = kf
        else:
            k = max(kf + 2.0 * kp, 4.0 * kp if self.N >= 3 else 2.0 * kp)
        return math.sqrt(k / self.m)

    @property
    def dt_stable(self) -> float:
        """Largest stable velocity-Verlet step, ``2/omega_max``."""
        return 2.0 / self.omega_max

    @property
    def eps_max(self) -> float:
        """Law B's largest ``eps = (1 - e^2)/(1 + e^2)`` over the floor and the pairs."""
        e = min(self.e_f, self.e_p) if self.N > 1 else self.e_f
        return (1.0 - e * e) / (1.0 + e * e)

    @property
    def dt_default(self) -> float:
        """The DEM's default step (``tapcore.presets.dt_default``)."""
        return presets.dt_default(self)

    # -- map parameters -----------------------------------------------------------------------
    @property
    def gamma(self) -> float:
        """``2 a omega^2 (1 + e_f)/g`` (eq. 13, with the factor 2 the conclusion drops)."""
        return 2.0 * self.a * self.omega**2 * (1.0 + self.e_f) / self.g

    @property
    def gamma_N(self) -> float:
        """The reduced model's own map parameter, with ``g/N``: ``N gamma``."""
        return self.N * self.gamma

    # -- helpers ------------------------------------------------------------------------------
    def values(self) -> dict:
        """The settable values as a plain dict (for results and provenance)."""
        return {k: v for k, v in self.param.values().items() if k != "name"}

    def copy(self, **changes) -> ColumnParams:
        """A new ``ColumnParams`` with ``changes`` applied (validated; ``e`` sets both
        restitutions)."""
        return ColumnParams(**{**self.values(), **expand_aliases(changes)})


def check_params(value) -> ColumnParams:
    """``value`` if it is a ``ColumnParams``, else ``ValueError`` naming what it is."""
    if not isinstance(value, ColumnParams):
        raise ValueError(f"params must be a ColumnParams, got {type(value).__name__}")
    return value
