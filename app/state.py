"""One session's controls (``param``, no Panel): the values, their ranges, the scene, what is
derived from them, and what is wrong with them.

Every control and its range is declared here once; the sidebar's widgets are made from these
parameters.  Values are set through ``set_values``, which refuses (and names, with the allowed
range, in ``message``) any value the models or the server's limits refuse: the state only ever
holds values that run, rounded to their slider's step.
"""

from __future__ import annotations

import math

import param

from tapcore import ColumnParams
from tapcore.params import TAP_POWERS

from .limits import Limits
from .models import Models
from .scenes import DEFAULT_SCENE, SCENES, needs

#: Parameters of ``ColumnParams`` the explorer exposes (``e`` sets both restitutions).
PHYSICAL = ("a_over_d", "f", "e", "N", "tau_r", "e_f", "contact_law", "d", "K1")
#: The sidebar's sliders, in order; their ranges are the parameters' soft bounds.
SLIDERS = ("a_over_d", "f", "e", "N", "tau_r", "taps")
#: The advanced inputs, made from their parameters too.
INPUTS = ("contact_law", "preset", "d", "K1", "f2")
#: Controls held to their slider's step (a keyboard step lands on 0.5599999999999999).
STEPPED = ("a_over_d", "f", "e", "tau_r", "e_f")
#: Digits finer than the step that a source sets (a click on the diagram places a/d finer
#: than the slider's step; it is a widget of its own; a link may hold a click's value).
FINER = {"click": 2, "URL": 2}
#: What a scene resets: every control and view setting (a scene is a preset, its link is clean).
RESET = ("a_over_d", "f", "e", "N", "tau_r", "taps", "e_f", "contact_law", "preset", "d", "K1",
         "gamma_mode", "bif_axis", "bif_model", "f2")
#: Diagram models: the map, or a simulated model's ``(registry name, values, transient taps,
#: kept taps)``.
BIF_MODELS = {"map": None, "reduced": ("reduced", 80, 40, 30), "DEM": ("dem", 30, 10, 10)}


class ExplorerState(param.Parameterized):
    """Everything one session's controls say."""

    # The five sliders, with the taps
    a_over_d = param.Number(0.5, softbounds=(0.0, 3.0), step=0.01, label="a/d")
    f = param.Number(15.0, softbounds=(1.0, 60.0), step=0.5, label="f (Hz)")
    e = param.Number(0.95, softbounds=(0.05, 1.0), step=0.01, label="e",
                     doc="restitution, sets e_p and (unless given separately) e_f")
    N = param.Integer(20, softbounds=(1, 100), label="N")
    tau_r = param.Number(0.4, softbounds=(0.0, 1.0), step=0.01, label="τ_r (s)")
    taps = param.Integer(10, softbounds=(1, 100), label="taps")
    # Advanced
    e_f = param.Number(None, allow_None=True, softbounds=(0.05, 1.0), step=0.01,
                       label="e_f", doc="None: the floor restitution follows e")
    contact_law = param.Selector(default="walton-braun", objects=["walton-braun", "bilinear"],
                                 label="contact law")
    preset = param.Selector(default="interactive", objects=["interactive", "paper"],
                            label="accuracy")
    d = param.Number(0.01, softbounds=(1e-4, None), step=0.001, label="d (m)")
    K1 = param.Number(2.8e5, softbounds=(1.0, None), step=1e4, label="K1 (N/m)")
    # View settings
    scene = param.Selector(default=DEFAULT_SCENE, objects=list(SCENES))
    gamma_mode = param.Selector(default="gamma", objects=["gamma", "gamma_N"])
    bif_axis = param.Selector(default="gamma", objects=["gamma", "a_over_d", "f"])
    bif_model = param.Selector(default="map", objects=list(BIF_MODELS), label="diagram of",
                               doc="the impact map, or the reduced model or DEM filling in")
    f2 = param.Number(20.0, softbounds=(0.5, None), step=1, label="Fig. 5: second f (Hz)",
                      doc="Fig. 5 scene: the dotted run's frequency")
    # Output
    message = param.String("", doc="a problem to show in the page (bad input, failed run)")
    refused = param.Integer(0, doc="counts the changes refused (nothing runs on them)")

    def __init__(self, limits: Limits | None = None, models: Models | None = None, **kw):
        super().__init__(**kw)
        self.limits = Limits() if limits is None else limits
        self.models = Models() if models is None else models
        self.sticky = ""  # the URL's complaints stay shown until the user changes something

    # -- parameters ---------------------------------------------------------------------------
    def column_params(self, **override) -> ColumnParams:
        """The ``ColumnParams`` of the current controls (``ValueError`` if they are invalid)."""
        v = {k: getattr(self, k) for k in PHYSICAL}
        v.update(override)
        e_f = v.pop("e_f")
        e = v.pop("e")
        return ColumnParams(e_p=e, e_f=e if e_f is None else e_f, **v)

    def dt(self, p: ColumnParams) -> float:
        """The DEM step of the accuracy preset (chosen from the work-precision report)."""
        return self.models.step(p, self.preset)

    def derived(self, **override) -> dict:
        """Live derived numbers for the sidebar (``ValueError`` if the controls are invalid)."""
        p = self.column_params(**override)
        return {"gamma": p.gamma, "gamma_N": p.gamma_N, "omega T": p.omega_T,
                "contact time (s)": p.contact_time, "step (s)": self.dt(p),
                "steps per tap": p.T / self.dt(p)}

    def map_gamma(self, p: ColumnParams) -> float:
        return p.gamma if self.gamma_mode == "gamma" else p.gamma_N

    def g_eff(self, p: ColumnParams) -> float:
        """The gravity the map's ``v = 2 omega V / g`` uses: ``g`` or ``g/N``."""
        return p.g if self.gamma_mode == "gamma" else p.g / p.N

    # -- checks ---------------------------------------------------------------------------------
    def set_values(self, values: dict, source="input", base=None) -> list[str]:
        """Set control values (over ``base``, unchecked) in one batch, after checking each, in
        turn, against ``ColumnParams`` and the limits together with those accepted before it;
        the bad ones are left out and described."""
        errors = []
        if source != "URL":
            self.sticky = ""
        accepted = dict(base or {})
        for key, value in values.items():
            value = self.rounded(key, value, FINER.get(source, 0))
            problem = self.check(key, value, accepted)
            if problem:
                errors.append(f"{source} {key}={value!r}: {problem}")
            else:
                accepted[key] = value
        if accepted:
            self.param.update(**accepted)
        return errors

    def rounded(self, key, value, finer: int = 0):
        """``value`` held to ``key``'s step, or ``finer`` digits finer (sliders only; a typed
        value is left as it is)."""
        if key not in STEPPED or not isinstance(value, float) or not math.isfinite(value):
            return value
        step = self.param[key].step
        return round(value, max(0, -math.floor(math.log10(step))) + finer)

    def check(self, key, value, pending: dict | None = None) -> str | None:
        """What is wrong with setting ``key`` to ``value`` (beside the ``pending`` values), or
        ``None``: its own range, the tap's resolution, the server's limits, all together."""
        if key == "f2" and not (isinstance(value, (int, float)) and 0 < value < 1e3):
            return f"f2 = {value} is outside the allowed range (0, 1000)"
        if key not in PHYSICAL and key not in ("taps", "preset", "scene", "f2"):
            return None
        values = {**(pending or {}), key: value}
        problem = self.problem(**values)
        if problem and key in TAP_POWERS and value is not None:
            try:  # the tap's range of the value set, rather than of the pulse frequency
                p = self.column_params(**{k: v for k, v in values.items()
                                          if k != key and k in PHYSICAL})
                setattr(p, key, value)
            except ValueError as exc:
                return str(exc)
        return problem

    def problem(self, **override) -> str | None:
        """What stops the current controls (with ``override``) from running, or ``None``."""
        get = lambda k: override.get(k, getattr(self, k))
        try:
            p = self.column_params(**{k: v for k, v in override.items() if k in PHYSICAL})
        except ValueError as exc:
            return str(exc)
        problem = self.limits.taps_problem(p.N, get("taps"))
        scene = SCENES[get("scene")]
        if problem or "dem" not in needs(scene):
            return problem
        # Fig. 5 and a reference panel run two columns
        columns = 2 if {"fig5", "reference"} & set(scene.panels) else 1
        dt = self.models.step(p, get("preset"))
        problem = self.limits.run_problem(p, get("taps"), dt, columns)
        if problem is None and "fig5" in scene.panels:
            try:
                p.copy(f=get("f2"))
            except ValueError as exc:
                return f"Fig. 5's second frequency: {exc}"
        return problem

    def fail(self, text: str) -> None:
        """Nothing runs: ``text`` says why."""
        self.message = text
        self.refused += 1

    # -- scenes ---------------------------------------------------------------------------------
    @property
    def scene_obj(self):
        return SCENES[self.scene]

    def needs(self) -> set[str]:
        return needs(self.scene_obj)

    @classmethod
    def scene_values(cls, name: str) -> dict:
        """Every control as scene ``name`` sets it: the defaults, then the scene's values."""
        scene = SCENES[name]
        return {**{k: cls.param[k].default for k in RESET}, "scene": name,
                "gamma_mode": scene.gamma_mode, **scene.values}

    def apply_scene(self, name: str) -> None:
        """Show scene ``name`` with its values (nothing to do if it is shown already)."""
        if name != self.scene:
            self.param.update(**self.scene_values(name))
