"""Classroom scenes: a named preset, the panels it shows, and a few sentences (see
docs/physics.md for the physics they show).

A scene computes only what its panels need: ``needs(scene)`` says which models run, and the
state counts the calls so tests can check it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

PANELS = ("column", "overlay", "map", "bifurcation", "fig5", "accuracy", "atlas")


@dataclass(frozen=True)
class Scene:
    name: str
    panels: tuple[str, ...]
    text: str
    values: dict = field(default_factory=dict)
    #: Models run for the map panel's floor-impact overlay even without the column/overlay.
    extra_models: tuple[str, ...] = ()
    gamma_mode: str = "gamma"


_FIG_BASE = {"N": 20, "tau_r": 0.4, "e": 0.95, "e_f": None, "taps": 10}

SCENES = {s.name: s for s in [
    Scene("Explore", ("column", "overlay", "map", "bifurcation"),
          "Move the sliders: the column (DEM) streams tap by tap, the mass centre is compared with "
          "the reduced model and the hard ball, and the impact map shows where the parameters sit "
          "in the bifurcation diagram. Click the diagram to jump there."),
    Scene("Fig. 1", ("column",),
          "The paper's Fig. 1: f = 15 Hz, a/d = 0.5. The column settles into the same state "
          "before every tap: the mass centre (bold dots) is periodic with period 1. The triangles "
          "mark the tap starts.",
          {**_FIG_BASE, "f": 15.0, "a_over_d": 0.5}),
    Scene("Fig. 2", ("column",),
          "The paper's Fig. 2: the amplitude is three times larger (a/d = 1.5). The spheres "
          "separate and the mass centre no longer repeats from tap to tap: the motion is "
          "irregular.",
          {**_FIG_BASE, "f": 15.0, "a_over_d": 1.5}),
    Scene("Fig. 3", ("column",),
          "The paper's Fig. 3: Fig. 2 with an elastic floor (e_f = 1.0, e_p = 0.95). This small "
          "change alters the bottom sphere's flights and then the whole column: a sensitivity "
          "characteristic of chaos.",
          {**_FIG_BASE, "f": 15.0, "a_over_d": 1.5, "e_f": 1.0}),
    Scene("Fig. 4", ("column",),
          "The paper's Fig. 4: a/d = 1 at f = 30 Hz. A higher frequency at fixed amplitude raises "
          "gamma, and the column's motion is chaotic.",
          {**_FIG_BASE, "f": 30.0, "a_over_d": 1.0}),
    Scene("Fig. 5", ("fig5",),
          "The paper's Fig. 5: the mass centre over 50 taps at a/d = 1 for f = 15 Hz (solid) and "
          "f = 20 Hz (dotted). One might expect chaos at these large gammas, yet periodic motion "
          "can appear: the impact map has windows of stable periodic orbits at large gamma.",
          {**_FIG_BASE, "f": 15.0, "a_over_d": 1.0, "taps": 50}),
    Scene("Period-doubling route", ("map", "bifurcation"),
          "The impact map (eq. 13) at e = 0.95, f = 10 Hz. Raise a/d: the period-1 orbit loses "
          "stability at gamma = sqrt(c^2 + 4(1+e)^2), c = omega T (1 - e), and doubles; further "
          "doublings lead to chaos. Only the map is computed in this scene (unless the diagram "
          "is switched to the reduced model or the DEM).",
          {"N": 20, "tau_r": 0.4, "e": 0.95, "e_f": None, "f": 10.0, "a_over_d": 0.1}),
    Scene("gamma vs gamma_N", ("map", "bifurcation"),
          "The reduced model's ball feels gravity g/N, so its own map parameter is "
          "gamma_N = N gamma, not gamma. The map here uses gamma_N; the reduced model's floor "
          "impacts (orange) fall on its orbit. Toggle to gamma to see how far off the other "
          "choice is.",
          {"N": 20, "tau_r": 0.4, "e": 0.95, "e_f": None, "f": 15.0, "a_over_d": 0.05,
           "taps": 30},
          extra_models=("reduced",), gamma_mode="gamma_N"),
    Scene("Reduced model vs DEM", ("column", "overlay", "map"),
          "The paper's postulate y_1 ~ ybar/N: compare N y_1 with the DEM's mass centre ybar, and "
          "both with the reduced model's z and the hard ball. They agree while the column moves "
          "as a block (periodic cases) and part when it spreads out.",
          {**_FIG_BASE, "f": 15.0, "a_over_d": 0.5}),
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
    if "column" in panels:
        out |= {"dem", "dem_positions"}
    if "overlay" in panels:
        out |= {"dem", "reduced", "hard_ball"}
    if "fig5" in panels:
        out |= {"dem"}
    if "map" in panels or "bifurcation" in panels:
        out |= {"map"}
    return out
