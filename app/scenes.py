"""Classroom scenes: a named preset, the panels it shows, and a few sentences (see
docs/physics.md for the physics they show).

A scene computes only what its panels need: ``needs(scene)`` says which models run, and the
state counts the calls so tests can check it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

PANELS = ("column", "reference", "overlay", "map", "bifurcation", "fig5", "claims", "accuracy",
          "atlas")


@dataclass(frozen=True)
class Scene:
    name: str
    panels: tuple[str, ...]
    text: str
    values: dict = field(default_factory=dict)
    #: Models run for the map panel's floor-impact overlay even without the column/overlay.
    extra_models: tuple[str, ...] = ()
    gamma_mode: str = "gamma"
    #: The orbit diagram's range over the map parameter (``None``: twice that of a/d = 1).
    diagram_range: tuple[float, float] | None = None
    #: The "reference" panel: a second column run beside the first, at these changed values
    #: (``e_f: None``: the floor's restitution follows ``e``), under this title.
    reference: dict = field(default_factory=dict)
    reference_title: str = ""


#: The Fig. 5 panel's second scene: where this DEM does show a periodic window.
FIG5_WINDOW = "Fig. 5: the DEM's window"

_FIG_BASE = {"N": 20, "tau_r": 0.4, "e": 0.95, "e_f": None, "taps": 10}

SCENES = {s.name: s for s in [
    Scene("Explore", ("column", "overlay", "map", "bifurcation"),
          "Move the sliders: the column (DEM) streams tap by tap, its mass centre is compared "
          "with the reduced model (two closures) and the hard ball, and the impact map shows "
          "where the parameters sit in the bifurcation diagram (a single ball: its period "
          "counts impacts, the column's counts taps). Click the diagram to jump there."),
    Scene("Fig. 1", ("column",),
          "The paper's Fig. 1: f = 15 Hz, a/d = 0.5. The column lands and comes back to rest "
          "before every tap, with its mass centre (bold dots) at the same height at every tap "
          "start: period 1. The triangles mark the tap starts.",
          {**_FIG_BASE, "f": 15.0, "a_over_d": 0.5}),
    Scene("Fig. 2", ("column",),
          "The paper's Fig. 2: the amplitude is three times larger (a/d = 1.5). The spheres "
          "separate and the mass centre no longer repeats from tap to tap: the motion is "
          "irregular.",
          {**_FIG_BASE, "f": 15.0, "a_over_d": 1.5}),
    Scene("Fig. 3", ("column", "reference"),
          "The paper's Fig. 3: Fig. 2 with an elastic floor, e_f = 1.0 (the spheres keep "
          "e_p = 0.95), beside Fig. 2 itself (e_f = 0.95). This small change alters the bottom "
          "sphere's flights and then the whole column: a sensitivity characteristic of chaos.",
          {**_FIG_BASE, "f": 15.0, "a_over_d": 1.5, "e_f": 1.0},
          reference={"e_f": None}, reference_title="Fig. 2: the same column with e_f = e_p"),
    Scene("Fig. 4", ("column",),
          "The paper's Fig. 4: a/d = 1 at f = 30 Hz. A higher frequency at fixed amplitude raises "
          "gamma, and the column's motion is irregular: its mass centre does not repeat from tap "
          "to tap (the paper report classifies it as chaotic, claim C2).",
          {**_FIG_BASE, "f": 30.0, "a_over_d": 1.0}),
    Scene("Fig. 5", ("fig5",),
          "The paper's Fig. 5: the mass centre over 50 taps at a/d = 1 for f = 15 Hz (solid) and "
          "f = 20 Hz (dotted), where the paper finds periodic windows at large gamma. This DEM "
          "shows none here: the header classifies each run's tap samples (the dots), and the "
          "paper report finds no window near these values (claim C5, in the scene “The paper's "
          "claims”). Where this DEM's column does repeat at large gamma, at a/d = 0.5 and "
          "f = 30 Hz: switch to “this DEM's window”.",
          {**_FIG_BASE, "f": 15.0, "a_over_d": 1.0, "f2": 20.0, "taps": 50}),
    Scene(FIG5_WINDOW, ("fig5",),
          "Where this DEM's column repeats at large gamma (the paper report's claim C5): "
          "a/d = 0.5 at f = 30 Hz (solid), beside Fig. 1's f = 15 Hz at the same amplitude "
          "(dotted). At 30 Hz the column is still in flight at every other tap start, so its tap "
          "samples (the dots) alternate: period 2 to within 0.1 d, though not to the analysis' "
          "strict tolerance; at 15 Hz it is back at rest at every tap start (period 1). The "
          "header gives the numbers. The paper's own Fig. 5 values show no such window here.",
          {**_FIG_BASE, "f": 30.0, "a_over_d": 0.5, "f2": 15.0, "taps": 50}),
    Scene("Period-doubling route", ("map", "bifurcation"),
          "The impact map at e = 0.95, f = 10 Hz. In red, the period-1 branch (v = ωT), "
          "followed in small steps of γ from the middle of its stable range, each step from "
          "the last state of the one before: it is born at γ = c = ωT (1 − e), doubles at "
          "γ_PD = sqrt(c² + 4 (1 + e)²) = 4.15, then again and again, closer and closer (the "
          "diagram's header says where). Just past that cascade its orbit comes to rest "
          "between taps (the rest window), and the branch ends. In colour, the physical start (a ball at rest "
          "at a tap start): it never reaches the branch and locks onto relaunch cycles. Raise "
          "a/d and the map panel follows the branch (red diamonds) through its doublings; only "
          "the map is computed here, unless the diagram is switched to the reduced model or "
          "the DEM.",
          {"N": 20, "tau_r": 0.4, "e": 0.95, "e_f": None, "f": 10.0, "a_over_d": 0.25},
          diagram_range=(1.0, 6.0)),
    Scene("gamma vs gamma_N", ("map", "bifurcation"),
          "The reduced model's ball (the paper's closure) feels gravity g/N, so its own map "
          "parameter is γ_N = N γ, with v = 2ωV/(g/N); the map here uses γ_N. Each + is the "
          "map's next impact computed from one of the reduced model's floor impacts: it lands "
          "beside the model's next impact (orange), shifted by the soft contact's duration "
          "(the header gives the gaps). The map from rest over the same taps (hollow circles) "
          "follows the model impact by impact until the map's ball first rides the floor down "
          "(where the map's high-bounce approximation fails), and parts from it there. Toggle to γ: the same rule with "
          "gravity g misses the model's impacts by radians.",
          {"N": 20, "tau_r": 0.4, "e": 0.95, "e_f": None, "f": 15.0, "a_over_d": 0.05,
           "taps": 30},
          extra_models=("reduced",), gamma_mode="gamma_N", diagram_range=(0.0, 100.0)),
    Scene("Reduced model vs DEM", ("column", "overlay", "map"),
          "Fig. 1's column against two reduced models (the header gives max |ybar − z| for "
          "each). The paper's closure y_1 ≈ ybar/N (eq. 10) makes its ball one of mass N² m "
          "under g/N: its z flies far above the column's mass centre ybar (lower plot, log "
          "scale); N y_1, the postulate tested on the DEM's own spheres, also rises several times "
          "higher than ybar. The column closure (y_1 = ybar − (N − 1) d/2, with the column's own "
          "restitutions; docs/closures.md) is a ball of mass N m under g: its z follows ybar "
          "(upper plot).",
          {**_FIG_BASE, "f": 15.0, "a_over_d": 0.5}),
    Scene("The paper's claims", ("claims",),
          "The paper's claims C1-C8, tested on this DEM by the paper report (tapcore paper, "
          "in assets/paper): each claim's verdict and what was measured, from the report "
          "itself. A button opens the claim's parameters in the explorer. Nothing is "
          "simulated here."),
    Scene("Accuracy", ("accuracy",),
          "Error against the step and the cost, from the shipped work-precision report (nothing "
          "is simulated here). The launch (pulse) error converges at order 2 in the step for "
          "law A (Walton-Braun): that is the step error. At Fig. 1 the whole-tap error barely "
          "falls with the step: it is the landing cascade's sensitivity, not a step error. "
          "The star is the current step: change the preset or the parameters to move it."),
    Scene("Atlas", ("atlas",),
          "A precomputed parameter atlas (tapcore sweep): the period class or the largest "
          "Lyapunov exponent over two chosen axes, the other axes fixed by the sliders. Click a "
          "cell to load that point into the explorer. Nothing is simulated until you do."),
]}

DEFAULT_SCENE = "Explore"


def needs(scene: Scene) -> set[str]:
    """The models that ``scene``'s panels need ("dem_positions" = DEM recording positions)."""
    panels = set(scene.panels)
    out = set(scene.extra_models)
    if "column" in panels or "reference" in panels:
        out |= {"dem", "dem_positions"}
    if "overlay" in panels:
        out |= {"dem", "reduced", "reduced_column", "hard_ball"}
    if "fig5" in panels:
        out |= {"dem"}
    if "map" in panels or "bifurcation" in panels:
        out |= {"map"}
    return out
