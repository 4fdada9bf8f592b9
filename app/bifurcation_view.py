"""Panel 4: the impact map's orbit diagram over ``gamma``, ``a/d`` or ``f``: from rest at a tap
start (the physical start) rasterised with a colour bar of its counts, the period-1 branch
(``app.branches``) as points over it, and a marker at the current parameter.  Clicking the
diagram sets the parameter.

Plain Bokeh rather than HoloViews' ``DynamicMap`` + ``rasterize``: every update runs on the
event loop all sessions share, and there a new diagram costs ~10x and a marker move ~100x more
through HoloViews (``benchmarks/bench_hv_panels.py``).
"""

from __future__ import annotations

import numpy as np
import panel as pn
from bokeh.events import RangesUpdate, Reset, Tap
from bokeh.models import ColorBar, ColumnDataSource, LogColorMapper, Range1d, Span

from .branches import distinct, rest_ends
from .events import Diagram
from .plotting import TOGGLE, LiveText, clone_source, legend_outside, new_figure

#: Raster size (bins along the parameter and along v).
BINS_X, BINS_V = 300, 220
AXIS_LABELS = {"gamma": "γ", "a_over_d": "a/d", "f": "f (Hz)"}
BRANCH_COLOR = "#de2d26"


def axis_label(axis: str, mode: str) -> str:
    """What the diagram's x axis runs over (the map's gamma or gamma_N on the gamma axis)."""
    if axis == "gamma" and mode == "gamma_N":
        return "γ_N = N γ (the map with gravity g/N)"
    return AXIS_LABELS[axis]


def branch_points(data: Diagram) -> dict:
    """The branch's distinct points per value (a period-k orbit is k points)."""
    b = data.branch
    if b is None or not b.x:
        return {"x": [], "v": []}
    pts = [(x, w) for x, v in zip(b.x, b.v) for w in distinct(v)]
    return {"x": [x for x, _ in pts], "v": [w for _, w in pts]}


def rasterise(data: Diagram, also=()) -> dict:
    """Counts of the diagram's points on a grid: dense orbits drawn as one image, its height
    taking in the values ``also`` (the branch drawn over it)."""
    lo, hi = data.range
    v = data.v
    top = float(np.quantile(v, 0.999)) if len(v) else 1.0
    top = max(top, float(np.max(also)) if len(also) else 0.0, 1e-9) * 1.05
    counts, _, _ = np.histogram2d(data.x, v, bins=(BINS_X, BINS_V),
                                  range=((lo, hi), (0.0, top)))
    image = np.where(counts.T > 0, counts.T, np.nan)
    return {"image": [image], "x": [lo], "y": [0.0], "dw": [hi - lo], "dh": [top]}


def bifurcation_figure(sources: dict, axis: str, marker: float, mode: str = "gamma"):
    # Explicit ranges: a zoom recomputes exactly the box shown (no auto padding feedback).
    fig = new_figure("bifurcation-figure", "Impact-map orbit diagram (click to set, zoom to "
                     "refine)", axis_label(axis, mode), "v (last iterates)", height=360,
                     x_range=Range1d(0, 1), y_range=Range1d(0, 1))
    # An explicit top (set from each raster): computed from an empty image it is log(0).
    mapper = LogColorMapper(palette="Viridis256", low=1, high=10, nan_color=(0, 0, 0, 0),
                            name="bif-mapper")
    fig.image(image="image", x="x", y="y", dw="dw", dh="dh", source=sources["raster"],
              color_mapper=mapper, legend_label="from rest (the physical start): counts")
    fig.scatter("x", "v", source=sources["branch"], color=BRANCH_COLOR, size=3,
                legend_label="period-1 branch (continued)")
    fig.add_layout(ColorBar(color_mapper=mapper, title="iterates per bin, from rest",
                            name="bif-colorbar", width=10, padding=4), "right")
    fig.add_layout(Span(location=marker, dimension="height", line_color="#e6550d",
                        line_width=2, name="bif-marker"))
    fig.legend.click_policy = "hide"
    legend_outside(fig)
    return fig


def describe(data: Diagram, axis: str) -> str:
    """The header: which diagram, how far it has filled in, and the marker."""
    name = "γ_N" if axis == "gamma" and data.mode == "gamma_N" else AXIS_LABELS[axis]
    marker = f"marker at {name} = **{data.marker:.4g}**"
    which = "γ_N = N γ" if data.mode == "gamma_N" else "γ"
    if data.model == "map":
        return f"Map (eq. 13) with {which}; {marker}. " + describe_branch(data.branch, name)
    done, n = data.filled
    state = "done" if done == n else "filling in"
    return (f"{data.model}: ybar/d at the tap starts (the map S, eq. 15), continued from "
            f"value to value; {done} of {n} values ({state}); {marker}")


def describe_branch(b, name: str) -> str:
    """Where the period-1 branch runs, doubles and ends, read from its points."""
    if b is None or b.start is None:
        return "No period-1 branch along this axis."
    if not b.x:
        return f"The period-1 branch (from {name} = {b.start:.4g}) does not reach this range."
    steps = ", ".join(f"period {p} from {x:.4g}" for p, x in b.doublings())
    ends = rest_ends(b.ends, name)
    end = f"; its orbit comes to rest {ends}" if ends else ""
    return f"Period-1 branch (red, followed from {name} = {b.start:.4g}): {steps}{end}."


class BifurcationView(pn.viewable.Viewer):
    def __init__(self, session, **params):
        super().__init__(**params)
        self.state, self.diagrams = session.state, session.diagrams
        self.sources = {"raster": ColumnDataSource(
            {"image": [], "x": [], "y": [], "dw": [], "dh": []}, name="bif-raster"),
            "branch": ColumnDataSource({"x": [], "v": []}, name="bif-branch")}
        self.axis = self.state.bif_axis
        self._shown = None  # the points whose raster is shown
        self._shown_range = (0.0, 1.0)
        self.header = LiveText("", margin=(0, 10))
        self.pane = pn.pane.Bokeh(sizing_mode="stretch_width")
        self._build(0.0)
        self.axis_select = pn.widgets.RadioButtonGroup.from_param(
            self.state.param.bif_axis, name="axis", width=240, **TOGGLE)
        self.model_select = pn.widgets.RadioButtonGroup.from_param(
            self.state.param.bif_model, name="diagram of", width=220, css_classes=["bif-model"],
            **TOGGLE)
        session.outbox.listeners.append(self.on_event)

    def _build(self, marker):
        fig = bifurcation_figure(self.sources, self.axis, marker, self.state.gamma_mode)
        fig.on_event(Tap, self._on_tap)
        fig.on_event(RangesUpdate, self._on_ranges)
        fig.on_event(Reset, lambda _ev: self.diagrams.zoom(None))
        self.pane.object = fig

    @property
    def marker(self):
        return next(r for r in self.pane.object.center if getattr(r, "name", "") == "bif-marker")

    def _on_tap(self, event):
        self.diagrams.set_from_click(event.x)

    def _on_ranges(self, event):
        """A zoom or pan: recompute over the new parameter range when it differs."""
        lo, hi = self._shown_range
        if event.x0 is None or event.x1 is None:
            return
        tol = 1e-3 * (hi - lo)
        if abs(event.x0 - lo) > tol or abs(event.x1 - hi) > tol:
            self.diagrams.zoom(event.x0, event.x1)

    def on_event(self, event):
        if isinstance(event, Diagram):
            self.show(event)

    def show(self, data: Diagram) -> None:
        if data.axis != self.axis:
            self.axis = data.axis
            self._shown = None
            self._build(data.marker)
        if data.v is not self._shown:  # rasterised once per diagram, not per marker move
            self._shown = data.v
            branch = branch_points(data)
            raster = rasterise(data, branch["v"])
            self.sources["raster"].data = raster
            counts = [np.nanmax(im) for im in raster["image"] if np.size(im)]
            self.pane.object.select_one({"name": "bif-mapper"}).high = \
                max(2.0, float(max(counts, default=2.0)))
            self.sources["branch"].data = branch
            fig = self.pane.object
            self._shown_range = data.range
            fig.x_range.start, fig.x_range.end = data.range
            fig.y_range.start, fig.y_range.end = 0.0, raster["dh"][0]
        self.marker.location = data.marker
        self.header.object = describe(data, self.axis)
        fig, sim = self.pane.object, data.model != "map"
        fig.xaxis.axis_label = axis_label(data.axis, data.mode)
        fig.yaxis.axis_label = "ybar/d at the tap starts (last taps)" if sim else \
            "v (last iterates)"
        fig.title.text = (f"{data.model} orbit diagram" if sim else
                          "Impact-map orbit diagram") + " (click to set, zoom to refine)"

    def export_figure(self):
        fig = bifurcation_figure({k: clone_source(s) for k, s in self.sources.items()},
                                 self.axis, self.marker.location, self.state.gamma_mode)
        shown = self.pane.object  # the ranges drawn (the new figure's are a placeholder)
        fig.x_range.start, fig.x_range.end = shown.x_range.start, shown.x_range.end
        fig.y_range.start, fig.y_range.end = shown.y_range.start, shown.y_range.end
        fig.yaxis.axis_label, fig.title.text = shown.yaxis.axis_label, shown.title.text
        return fig

    def __panel__(self):
        return pn.Column(pn.Row(self.model_select, self.axis_select), self.header, self.pane,
                         sizing_mode="stretch_width")
