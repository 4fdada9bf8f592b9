"""Panel 3: the impact map (eqs. 13-14) at the current parameters, in ``(theta mod omega T, v)``:
on its period-1 branch and from rest at a tap start (the physical start), each with its period
and Lyapunov exponent; and the floor impacts of the DEM's sphere 1 and of the reduced model in
the same coordinates (``v = 2 omega V / g_eff``), with the map's next impact from each of the
reduced model's (the map's rule applied to the model's own impacts).
"""

from __future__ import annotations

import math

import numpy as np
import panel as pn
from bokeh.models import BoxAnnotation, ColumnDataSource, Range1d

from .branches import one_step, rest_ends
from .events import DemTap, MapOrbit, ModelRun, RunDone, RunStarted
from .plotting import (
    MODEL_COLORS,
    LiveText,
    clone_source,
    legend_outside,
    new_figure,
    show_filled_items,
)

AXIS_NAMES = {"gamma": "γ", "a_over_d": "a/d", "f": "f"}
BRANCH_COLOR = "#de2d26"
#: Source keys, their (theta, v) columns and what the legend calls them.
LAYERS = ("orbit", "run", "branch", "dem", "reduced", "next")
#: The map from rest over the run's taps also says each iterate's kind and time (in taps).
EMPTY_RUN = {"theta": [], "v": [], "kind": [], "tap": []}


def map_figure(sources: dict, omega_T: float):
    fig = new_figure("map-figure", "Impact map orbit", "θ mod ωT (phase of the impact)",
                     "v = 2ωV/g", height=360, x_range=Range1d(0.0, omega_T))
    fig.add_layout(BoxAnnotation(left=0, right=math.pi, fill_color="#fdd0a2", fill_alpha=0.3))
    color = MODEL_COLORS["map"]
    fig.scatter("theta", "v", source=sources["orbit"], color=color, size=4, alpha=0.6,
                legend_label="map from rest: last iterates")
    fig.scatter("theta", "v", source=sources["run"], line_color=color, fill_alpha=0, size=9,
                legend_label="map from rest: the run's taps")
    fig.scatter("theta", "v", source=sources["branch"], color=BRANCH_COLOR, size=9,
                marker="diamond", legend_label="map on the period-1 branch")
    fig.scatter("theta", "v", source=sources["dem"], color=MODEL_COLORS["dem"], size=6,
                marker="x", legend_label="DEM sphere 1 impacts")
    fig.scatter("theta", "v", source=sources["reduced"], color=MODEL_COLORS["reduced"], size=7,
                marker="circle", fill_alpha=0.25, legend_label="reduced-model impacts")
    fig.scatter("theta", "v", source=sources["next"], color=color, size=9, marker="cross",
                line_width=1.5, legend_label="map: next impact from each reduced one")
    fig.legend.click_policy = "hide"
    legend_outside(fig, ncols=2)
    show_filled_items(fig)
    return fig


def _taps(x: float | None) -> str:
    return "" if x is None else f" over **{x:.3g} tap{'s' if round(x, 6) != 1 else ''}**"


def _period(c, lam, cycle_taps=None) -> str:
    if c.kind in ("periodic", "rest"):
        text = f"period **{c.period}** (impacts){_taps(cycle_taps)}"
    elif lam == -math.inf:  # periodic from the relaunch on: the window holds under two periods
        text = "period **> 200** (impacts)"
    else:
        text = f"**{c.kind}**"
    if lam == -math.inf:
        return text + ", λ₁ = **−∞** (each relaunch from rest forgets the state)"
    return text + f", λ₁ = **{lam:.3g}** per impact"


def describe_branch(b, mode: str) -> str:
    name = "γ" if b.axis == "gamma" and mode == "gamma" else \
        "γ_N" if b.axis == "gamma" else AXIS_NAMES[b.axis]
    if b.start is None:
        return "**Period-1 branch** (v = ωT): none along this axis."
    ends = rest_ends(b.ends, name)
    span = f" (followed from {name} = {b.start:.4g}" + \
        (f"; its orbit comes to rest {ends})" if ends else ")")
    if b.v is None:
        return (f"**Period-1 branch** (v = ωT){span}: it does not reach here, its orbit has "
                "come to rest before.")
    return f"**Period-1 branch** (v = ωT){span}: " + _period(b.period, b.lyapunov)


def describe(data: MapOrbit, mode: str, agreement=None) -> str:
    """The header: which gamma, the branch's and the physical start's orbits, and how the
    reduced model's impacts follow the map's rule (``one_step_agreement``)."""
    name = "γ (gravity g)" if mode == "gamma" else "γ_N = N γ (gravity g/N)"
    lines = [" · ".join([f"{name} = **{data.gamma:.4g}**", f"ωT = {data.omega_T:.4g}",
                         f"e = {data.e:.3g}"])]
    if data.branch is not None:
        lines.append(describe_branch(data.branch, mode))
    lines.append("**From rest** at a tap start (the physical start): " +
                 _period(data.period, data.lyapunov, data.cycle_taps) +
                 ". The map is one ball: its period counts impacts, several per tap, where a "
                 "column's period counts taps.")
    if data.column_ball is not None:
        b = data.column_ball
        lines.append("**Column closure** (the overlay's tracking model): a ball of mass N m "
                     f"under g, restitution **{b.e_kick:.3g}** when kicked from the floor and "
                     f"**{b.e_land:.3g}** when it lands; its map parameter 2aω²(1 + e_land)/g "
                     f"= **{b.gamma:.4g}**.")
    if agreement is not None:
        lines.append("**Reduced model** (eq. 10): the map's rule, applied to each of its floor impacts, "
                     f"gives the next one to a median |Δθ| = **{agreement[0]:.2g} rad** and "
                     f"|Δv|/v = **{100 * agreement[1]:.2g} %** (+ beside ○).")
    return "\n\n".join(lines)


def one_step_agreement(reduced: dict, nxt: dict, omega_T: float) -> tuple[float, float] | None:
    """Median ``|dtheta|`` (rad) and ``|dv|/v`` between each reduced impact and the map's next
    impact from the one before it (``None`` with fewer than two impacts)."""
    th, v = np.asarray(reduced["theta"]), np.asarray(reduced["v"])
    if th.size < 2:
        return None
    dth = np.abs((th[1:] - np.asarray(nxt["theta"])[:-1] + omega_T / 2) % omega_T - omega_T / 2)
    dv = np.abs(v[1:] - np.asarray(nxt["v"])[:-1]) / np.maximum(np.abs(v[1:]), 1e-300)
    return float(np.median(dth)), float(np.median(dv))


class MapView(pn.viewable.Viewer):
    def __init__(self, session, **params):
        super().__init__(**params)
        self.state = session.state
        self.record = lambda: session.record
        self.sources = {k: ColumnDataSource({"theta": [], "v": []}, name=f"map-{k}")
                        for k in LAYERS}
        self.sources["run"].data = EMPTY_RUN
        self.sources["orbit"].data = {"theta": [0.0], "v": [0.0]}  # at rest at a tap start
        self.header = LiveText("", name="map-header", margin=(0, 10))
        self.data = None
        self.dem_taps = 0  # the DEM taps whose impacts are drawn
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
                self.dem_taps = 0
                for k in ("dem", "reduced", "next"):
                    self.sources[k].data = {"theta": [], "v": []}
                self.sources["run"].data = EMPTY_RUN
            case DemTap(chunk=chunk):  # its impacts join those drawn (not the whole run again)
                self.dem_taps += 1
                record = self.record()
                theta, v = record.impacts_map_coords("dem", self.state.g_eff(record.params),
                                                     [chunk])
                self.sources["dem"].stream({"theta": theta, "v": v})
            case ModelRun(kind="reduced"):
                self._show_impacts("reduced")
            case RunDone():  # the legend changes once a run, not with each of its results: a
                show_filled_items(self.pane.object)  # new legend lays its panel out again

    def _show_orbit(self, data: MapOrbit):
        self.data = data
        self.sources["orbit"].data = {"theta": data.theta, "v": data.v}
        b = data.branch
        self.sources["branch"].data = {"theta": [] if b is None or b.v is None else b.theta,
                                       "v": [] if b is None or b.v is None else b.v}
        self._show_header()
        fig = self.pane.object
        fig.x_range.start, fig.x_range.end = 0.0, data.omega_T
        fig.yaxis.axis_label = "v = 2ωV/g" if self.state.gamma_mode == "gamma" else \
            "v = 2ωV/(g/N)"
        self.omega_T = data.omega_T

    def _show_impacts(self, kind):
        record = self.record()
        p = record.params
        theta, v = record.impacts_map_coords(  # the DEM's taps drawn so far (more may be due)
            kind, 1.0 if p is None else self.state.g_eff(p),
            record.dem[:self.dem_taps] if kind == "dem" else None)
        self.sources[kind].data = {"theta": theta, "v": v}
        if kind == "reduced" and self.data is not None:
            d = self.data
            nxt = one_step(theta, v, d.gamma, d.e, d.omega_T)
            self.sources["next"].data = {"theta": nxt[0], "v": nxt[1]}
            run = d.run if len(theta) and d.run is not None else None  # only beside impacts
            self.sources["run"].data = EMPTY_RUN if run is None else \
                {"theta": run.theta, "v": run.v, "kind": run.kind, "tap": run.tap}
            self._show_header()

    def _show_header(self):
        reduced, nxt = self.sources["reduced"].data, self.sources["next"].data
        agreement = None if self.data is None or len(reduced["v"]) != len(nxt["v"]) else \
            one_step_agreement(reduced, nxt, self.data.omega_T)
        if self.data is not None:
            self.header.object = describe(self.data, self.state.gamma_mode, agreement)

    def export_figure(self):
        return map_figure({k: clone_source(s) for k, s in self.sources.items()}, self.omega_T)

    def __panel__(self):
        return pn.Column(self.header, self.pane, sizing_mode="stretch_width")
