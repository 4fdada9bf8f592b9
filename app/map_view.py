"""Panel 3: the impact map's orbit ``(theta mod omega T, v)`` (eqs. 13-14) at the current
parameters, with its period and Lyapunov exponent, and the floor impacts of the DEM's sphere 1
and of the reduced model in the same coordinates (``v = 2 omega V / g_eff``).
"""

from __future__ import annotations

import math

import panel as pn
from bokeh.models import BoxAnnotation, ColumnDataSource, Range1d

from .events import DemTap, MapOrbit, ModelRun, RunStarted
from .plotting import MODEL_COLORS, LiveText, clone_source, new_figure


def map_figure(sources: dict, omega_T: float):
    fig = new_figure("map-figure", "Impact map orbit", "θ mod ωT (phase of the impact)",
                     "v = 2ωV/g", height=340, x_range=Range1d(0.0, omega_T))
    fig.add_layout(BoxAnnotation(left=0, right=math.pi, fill_color="#fdd0a2", fill_alpha=0.3))
    fig.scatter("theta", "v", source=sources["orbit"], color=MODEL_COLORS["map"], size=5,
                legend_label="map orbit")
    fig.scatter("theta", "v", source=sources["dem"], color=MODEL_COLORS["dem"], size=6,
                marker="x", legend_label="DEM sphere 1 impacts")
    fig.scatter("theta", "v", source=sources["reduced"], color=MODEL_COLORS["reduced"], size=6,
                marker="circle", fill_alpha=0.2, legend_label="reduced-model impacts")
    fig.legend.location = "top_right"
    fig.legend.click_policy = "hide"
    return fig


def describe(data: MapOrbit, mode: str) -> str:
    """The header line: which gamma, its value, the period and the largest exponent."""
    name = "γ" if mode == "gamma" else "γ_N = N γ (gravity g/N)"
    parts = [f"{name} = **{data.gamma:.4g}**", f"ωT = {data.omega_T:.4g}",
             f"e = {data.e:.3g}"]
    c, lam = data.period, data.lyapunov
    if c.kind == "periodic":
        parts.append(f"period **{c.period}**")
    elif lam == -math.inf:  # periodic from the relaunch on: the window holds under two periods
        parts.append(f"period **> {len(data.v) // 2}**")
    else:
        parts.append(f"**{c.kind}**")
    if lam == -math.inf:
        parts.append("λ₁ = **−∞** (relaunched from rest: superstable)")
    else:
        parts.append(f"λ₁ = **{lam:.3g}** per impact")
    return " · ".join(parts)


class MapView(pn.viewable.Viewer):
    def __init__(self, session, **params):
        super().__init__(**params)
        self.state = session.state
        self.record = lambda: session.record
        self.sources = {k: ColumnDataSource({"theta": [], "v": []}, name=f"map-{k}")
                        for k in ("orbit", "dem", "reduced")}
        self.header = LiveText("", name="map-header", margin=(0, 10))
        self.omega_T = 2 * math.pi
        self.pane = pn.pane.Bokeh(map_figure(self.sources, self.omega_T),
                                  sizing_mode="stretch_width")
        session.outbox.listeners.append(self.on_event)

    def on_event(self, event):
        match event:
            case MapOrbit():
                self._show_orbit(event)
                self._show_impacts("dem")
                self._show_impacts("reduced")
            case RunStarted():
                for k in ("dem", "reduced"):
                    self.sources[k].data = {"theta": [], "v": []}
            case DemTap():
                self._show_impacts("dem")
            case ModelRun(kind="reduced"):
                self._show_impacts("reduced")

    def _show_orbit(self, data: MapOrbit):
        self.sources["orbit"].data = {"theta": data.theta, "v": data.v}
        self.header.object = describe(data, self.state.gamma_mode)
        fig = self.pane.object
        fig.x_range.start, fig.x_range.end = 0.0, data.omega_T
        fig.yaxis.axis_label = "v = 2ωV/g" if self.state.gamma_mode == "gamma" else \
            "v = 2ωV/(g/N)"
        self.omega_T = data.omega_T

    def _show_impacts(self, kind):
        record = self.record()
        p = record.params
        theta, v = record.impacts_map_coords(kind, 1.0 if p is None else self.state.g_eff(p))
        self.sources[kind].data = {"theta": theta, "v": v}

    def export_figure(self):
        return map_figure({k: clone_source(s) for k, s in self.sources.items()}, self.omega_T)

    def __panel__(self):
        return pn.Column(self.header, self.pane, sizing_mode="stretch_width")
