"""The Fig. 5 panel: the DEM mass centre ``ybar/d`` at two frequencies, solid and dotted."""

from __future__ import annotations

import panel as pn
from bokeh.core.property.vectorization import value
from bokeh.models import ColumnDataSource

from .events import Fig5Taps, RunStarted
from .plotting import clone_source, new_figure


def fig5_figure(sources: dict, labels: dict):
    fig = new_figure("fig5-figure", "Mass centre (DEM) at two frequencies", "t (s)", "ybar / d")
    fig.line("t", "y", source=sources["f"], color="#222222", line_width=2,
             legend_label=labels["f"])
    fig.line("t", "y", source=sources["f2"], color="#e6550d", line_width=2,
             line_dash="dotted", legend_label=labels["f2"])
    fig.legend.location = "top_left"
    return fig


class Fig5View(pn.viewable.Viewer):
    def __init__(self, session, **params):
        super().__init__(**params)
        self.state = session.state
        self.sources = {k: ColumnDataSource({"t": [], "y": []}, name=f"fig5-{k}")
                        for k in ("f", "f2")}
        self.labels = {"f": "f", "f2": "f2"}
        self.pane = pn.pane.Bokeh(fig5_figure(self.sources, self.labels),
                                  sizing_mode="stretch_width")
        session.outbox.listeners.append(self.on_event)

    def on_event(self, event):
        if isinstance(event, RunStarted):
            self.d = event.params.d
            for s in self.sources.values():
                s.data = {"t": [], "y": []}
            labels = {"f": f"f = {self.state.f:g} Hz", "f2": f"f = {self.state.f2:g} Hz"}
            if labels != self.labels:  # relabel in place: building a figure costs ~0.3 s
                self.labels = labels
                for item, key in zip(self.pane.object.legend[0].items, ("f", "f2")):
                    item.label = value(labels[key])
        elif isinstance(event, Fig5Taps):
            for key, chunk in event.chunks.items():
                self.sources[key].stream({"t": chunk.t, "y": chunk.ybar / self.d})

    def export_figure(self):
        return fig5_figure({k: clone_source(s) for k, s in self.sources.items()}, self.labels)

    def __panel__(self):
        return pn.Column(self.pane, sizing_mode="stretch_width")
