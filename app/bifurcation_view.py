"""Panel 4: the impact map's orbit diagram over ``gamma``, ``a/d`` or ``f``, rasterised, with a
marker at the current parameter.  Clicking the diagram sets the parameter.
"""

from __future__ import annotations

import numpy as np
import panel as pn
from bokeh.events import RangesUpdate, Reset, Tap
from bokeh.models import ColumnDataSource, LogColorMapper, Range1d, Span

from .plotting import LiveText, clone_source, new_figure

#: Raster size (bins along the parameter and along v).
BINS_X, BINS_V = 300, 220
AXIS_LABELS = {"gamma": "γ", "a_over_d": "a/d", "f": "f (Hz)"}


def rasterise(data: dict) -> dict:
    """Counts of the diagram's points on a grid: dense orbits drawn as one image."""
    lo, hi = data["range"]
    v = data["v"]
    top = float(np.quantile(v, 0.999)) if len(v) else 1.0
    top = max(top, 1e-9) * 1.05
    counts, _, _ = np.histogram2d(data["x"], v, bins=(BINS_X, BINS_V),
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


def describe(payload: dict, axis: str) -> str:
    """The header: which diagram, how far it has filled in, and the marker."""
    marker = f"marker at {AXIS_LABELS[axis]} = **{payload['marker']:.4g}**"
    which = "γ_N = N γ" if payload["mode"] == "gamma_N" else "γ"
    if payload["model"] == "map":
        return f"Map (eq. 13) with {which}, from rest at a tap start; {marker}"
    done, n = payload["filled"]
    state = "done" if done == n else "filling in"
    return (f"{payload['model']}: ybar/d at the tap starts (the map S, eq. 15), continued from "
            f"value to value; {done} of {n} values ({state}); {marker}")


class BifurcationView(pn.viewable.Viewer):
    def __init__(self, state, **params):
        super().__init__(**params)
        self.state = state
        self.sources = {"raster": ColumnDataSource(
            {"image": [], "x": [], "y": [], "dw": [], "dh": []}, name="bif-raster")}
        self.axis = state.bif_axis
        self._shown = None
        self._shown_range = (0.0, 1.0)
        self.header = LiveText("", margin=(0, 10))
        self.pane = pn.pane.Bokeh(sizing_mode="stretch_width")
        self._build(0.0)
        self.axis_select = pn.widgets.RadioButtonGroup.from_param(
            state.param.bif_axis, name="axis", width=240)
        self.model_select = pn.widgets.RadioButtonGroup.from_param(
            state.param.bif_model, name="diagram of", width=220, css_classes=["bif-model"])
        state.listeners.append(self.on_event)

    def _build(self, marker):
        fig = bifurcation_figure(self.sources, self.axis, marker)
        fig.on_event(Tap, self._on_tap)
        fig.on_event(RangesUpdate, self._on_ranges)
        fig.on_event(Reset, lambda _ev: self.state.zoom_bifurcation(None))
        self.pane.object = fig

    @property
    def marker(self):
        return next(r for r in self.pane.object.center if getattr(r, "name", "") == "bif-marker")

    def _on_tap(self, event):
        self.state.set_from_bifurcation(event.x)

    def _on_ranges(self, event):
        """A zoom or pan: recompute over the new parameter range when it differs."""
        lo, hi = self._shown_range
        if event.x0 is None or event.x1 is None:
            return
        tol = 1e-3 * (hi - lo)
        if abs(event.x0 - lo) > tol or abs(event.x1 - hi) > tol:
            self.state.zoom_bifurcation(event.x0, event.x1)

    def on_event(self, event, payload):
        if event != "bifurcation":
            return
        if payload is None:
            self.header.object = "*The impact map is not available yet.*"
            return
        if payload["axis"] != self.axis:
            self.axis = payload["axis"]
            self._shown = None
            self._build(payload["marker"])
        if payload.get("raster") is None:
            payload["raster"] = rasterise(payload)  # once per diagram, not per marker move
        if payload["raster"] is not self._shown:
            self._shown = payload["raster"]
            self.sources["raster"].data = payload["raster"]
            fig = self.pane.object
            self._shown_range = payload["range"]
            fig.x_range.start, fig.x_range.end = payload["range"]
            fig.y_range.start, fig.y_range.end = 0.0, payload["raster"]["dh"][0]
        self.marker.location = payload["marker"]
        self.header.object = describe(payload, self.axis)
        fig, sim = self.pane.object, payload["model"] != "map"
        fig.yaxis.axis_label = "ybar/d at the tap starts (last taps)" if sim else \
            "v (last iterates)"
        fig.title.text = (f"{payload['model']} orbit diagram" if sim else
                          "Impact-map orbit diagram") + " (click to set, zoom to refine)"

    def export_figure(self):
        return bifurcation_figure({k: clone_source(s) for k, s in self.sources.items()},
                                  self.axis, self.marker.location)

    def __panel__(self):
        return pn.Column(pn.Row(self.header, self.model_select, self.axis_select), self.pane,
                         sizing_mode="stretch_width")
