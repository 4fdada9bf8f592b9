"""Panel 4: the impact map's orbit diagram over ``gamma``, ``a/d`` or ``f``, rasterised, with a
marker at the current parameter.  Clicking the diagram sets the parameter.

Plain Bokeh rather than HoloViews' ``DynamicMap`` + ``rasterize``: every update runs on the
event loop all sessions share, and there a new diagram costs ~10x and a marker move ~100x more
through HoloViews (``benchmarks/bench_hv_panels.py``).
"""

from __future__ import annotations

import numpy as np
import panel as pn
from bokeh.events import RangesUpdate, Reset, Tap
from bokeh.models import ColumnDataSource, LogColorMapper, Range1d, Span

from .events import Diagram
from .plotting import LiveText, clone_source, new_figure

#: Raster size (bins along the parameter and along v).
BINS_X, BINS_V = 300, 220
AXIS_LABELS = {"gamma": "γ", "a_over_d": "a/d", "f": "f (Hz)"}


def rasterise(data: Diagram) -> dict:
    """Counts of the diagram's points on a grid: dense orbits drawn as one image."""
    lo, hi = data.range
    v = data.v
    top = float(np.quantile(v, 0.999)) if len(v) else 1.0
    top = max(top, 1e-9) * 1.05
    counts, _, _ = np.histogram2d(data.x, v, bins=(BINS_X, BINS_V),
                                  range=((lo, hi), (0.0, top)))
    image = np.where(counts.T > 0, counts.T, np.nan)
    return {"image": [image], "x": [lo], "y": [0.0], "dw": [hi - lo], "dh": [top]}


def bifurcation_figure(sources: dict, axis: str, marker: float):
    # Explicit ranges: a zoom recomputes exactly the box shown (no auto padding feedback).
    fig = new_figure("bifurcation-figure", "Impact-map orbit diagram (click to set, zoom to "
                     "refine)", AXIS_LABELS[axis], "v (last iterates)", height=340,
                     x_range=Range1d(0, 1), y_range=Range1d(0, 1))
    mapper = LogColorMapper(palette="Viridis256", low=1, nan_color=(0, 0, 0, 0))
    fig.image(image="image", x="x", y="y", dw="dw", dh="dh", source=sources["raster"],
              color_mapper=mapper)
    fig.add_layout(Span(location=marker, dimension="height", line_color="#e6550d",
                        line_width=2, name="bif-marker"))
    return fig


def describe(data: Diagram, axis: str) -> str:
    """The header: which diagram, how far it has filled in, and the marker."""
    marker = f"marker at {AXIS_LABELS[axis]} = **{data.marker:.4g}**"
    which = "γ_N = N γ" if data.mode == "gamma_N" else "γ"
    if data.model == "map":
        return f"Map (eq. 13) with {which}, from rest at a tap start; {marker}"
    done, n = data.filled
    state = "done" if done == n else "filling in"
    return (f"{data.model}: ybar/d at the tap starts (the map S, eq. 15), continued from "
            f"value to value; {done} of {n} values ({state}); {marker}")


class BifurcationView(pn.viewable.Viewer):
    def __init__(self, session, **params):
        super().__init__(**params)
        self.state, self.diagrams = session.state, session.diagrams
        self.sources = {"raster": ColumnDataSource(
            {"image": [], "x": [], "y": [], "dw": [], "dh": []}, name="bif-raster")}
        self.axis = self.state.bif_axis
        self._shown = None  # the points whose raster is shown
        self._shown_range = (0.0, 1.0)
        self.header = LiveText("", margin=(0, 10))
        self.pane = pn.pane.Bokeh(sizing_mode="stretch_width")
        self._build(0.0)
        self.axis_select = pn.widgets.RadioButtonGroup.from_param(
            self.state.param.bif_axis, name="axis", width=240)
        self.model_select = pn.widgets.RadioButtonGroup.from_param(
            self.state.param.bif_model, name="diagram of", width=220, css_classes=["bif-model"])
        session.outbox.listeners.append(self.on_event)

    def _build(self, marker):
        fig = bifurcation_figure(self.sources, self.axis, marker)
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
            raster = rasterise(data)
            self.sources["raster"].data = raster
            fig = self.pane.object
            self._shown_range = data.range
            fig.x_range.start, fig.x_range.end = data.range
            fig.y_range.start, fig.y_range.end = 0.0, raster["dh"][0]
        self.marker.location = data.marker
        self.header.object = describe(data, self.axis)
        fig, sim = self.pane.object, data.model != "map"
        fig.yaxis.axis_label = "ybar/d at the tap starts (last taps)" if sim else \
            "v (last iterates)"
        fig.title.text = (f"{data.model} orbit diagram" if sim else
                          "Impact-map orbit diagram") + " (click to set, zoom to refine)"

    def export_figure(self):
        return bifurcation_figure({k: clone_source(s) for k, s in self.sources.items()},
                                  self.axis, self.marker.location)

    def __panel__(self):
        return pn.Column(pn.Row(self.header, self.model_select, self.axis_select), self.pane,
                         sizing_mode="stretch_width")
