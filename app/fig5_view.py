"""The Fig. 5 panel: the DEM mass centre ``ybar/d`` at two frequencies, solid and dotted, with
its tap samples (the map S of eq. 15) as dots and their period class in the header; a toggle
between the paper's Fig. 5 values and the point where this DEM shows a window."""

from __future__ import annotations

import panel as pn
from bokeh.core.property.vectorization import value
from bokeh.models import ColumnDataSource

from tapcore.analysis.periods import MIN_SAMPLES

from .decimate import decimated_line
from .events import Fig5Classes, Fig5Taps, RunStarted
from .plotting import TOGGLE, LiveText, clone_source, legend_outside, new_figure
from .scenes import FIG5_WINDOW

KEYS = ("f", "f2")
COLORS = {"f": "#222222", "f2": "#e6550d"}
#: The toggle: label -> the scene it shows.
SCENES = {"the paper's Fig. 5": "Fig. 5", "this DEM's window": FIG5_WINDOW}


def fig5_figure(sources: dict, labels: dict):
    fig = new_figure("fig5-figure", "Mass centre (DEM) at two frequencies", "t (s)", "ybar / d")
    for key, dash in zip(KEYS, ("solid", "dotted")):
        fig.line("t", "y", source=sources[key], color=COLORS[key], line_width=2,
                 line_dash=dash, legend_label=labels[key])
        fig.scatter("t", "y", source=sources[f"taps-{key}"], color=COLORS[key], size=6,
                    legend_label=f"{labels[key]}: tap samples")
    fig.legend.click_policy = "hide"
    legend_outside(fig, ncols=2)
    return fig


def describe(event: Fig5Classes, labels: dict, samples: dict) -> str:
    """Each run's class after its transient: to within ``atol`` and strictly (or why not)."""
    if not event.classes:
        return (f"*Not classified: the runs are classified after their first {event.transient} "
                f"taps, from at least {MIN_SAMPLES} tap samples after them; run {event.needs} "
                f"taps or more.*")
    lines = [(f"Tap samples after the first {event.transient} taps, classified strictly and to "
             f"within {event.atol:g} d:")]
    for key in KEYS:
        strict, loose = event.classes[key]
        y = samples[key]
        if loose.kind in ("periodic", "rest"):
            k = loose.period
            gap = max((abs(a - b) for a, b in zip(y[k:], y)), default=0.0)
            text = (f"period **{k}** to within {event.atol:g} d (|s(n+{k}) − s(n)| ≤ "
                    f"{gap:.2g} d)")
            if loose.kind == "rest":
                text += (", back at rest at every tap start" if k == 1 else
                         f", back at rest once every {k} tap starts")
            text += "" if strict.kind in ("periodic", "rest") and strict.period == k else \
                f"; strictly **{strict.kind}**"
        else:
            text = f"**{loose.kind}**: no period, even to within {event.atol:g} d"
        spread = f"{max(y) - min(y):.2g} d" if y else "–"
        lines.append(f"- {labels[key]}: {text}; the samples span {spread}.")
    return "\n".join(lines)


class Fig5View(pn.viewable.Viewer):
    def __init__(self, session, **params):
        super().__init__(**params)
        self.state = session.state
        self.sources = {k: ColumnDataSource({"t": [], "y": []}, name=f"fig5-{k}")
                        for k in (*KEYS, *(f"taps-{k}" for k in KEYS))}
        p = session.state.column_params()  # drawn before a run: at rest (never without ranges)
        self.sources["f"].data = {"t": [0.0], "y": [session.state.models.rest_height(p) / p.d]}
        self.d, self.taps = p.d, session.state.taps
        self.labels = {"f": "f", "f2": "f2"}
        self.header = LiveText("", name="fig5-header", margin=(0, 10))
        self.pane = pn.pane.Bokeh(fig5_figure(self.sources, self.labels),
                                  sizing_mode="stretch_width")
        self.toggle = pn.widgets.RadioButtonGroup(options=list(SCENES), css_classes=["fig5-toggle"],
                                                  **TOGGLE)
        self._show_toggle()
        self.toggle.param.watch(self._on_toggle, "value")
        self.state.param.watch(self._show_toggle, "scene")
        session.outbox.listeners.append(self.on_event)

    def _show_toggle(self, *_):
        shown = [k for k, v in SCENES.items() if v == self.state.scene]
        if shown:
            self.toggle.value = shown[0]

    def _on_toggle(self, event):
        self.state.apply_scene(SCENES[event.new])

    def on_event(self, event):
        if isinstance(event, RunStarted) and event.fig5:  # other runs leave the hidden plot be
            self.d, self.taps = event.params.d, event.taps
            for s in self.sources.values():
                s.data = {"t": [], "y": []}
            self.header.object = "*Classified when the run is done.*"
            self.sources["f"].data = {"t": [0.0], "y": [event.ybar0 / self.d]}  # at rest
            labels = {"f": f"f = {self.state.f:g} Hz", "f2": f"f = {self.state.f2:g} Hz"}
            if labels != self.labels:  # relabel in place: building a figure costs ~0.3 s
                self.labels = labels
                for item in self.pane.object.legend[0].items:
                    key = item.renderers[0].data_source.name.removeprefix("fig5-")
                    item.label = value(f"{labels[key.removeprefix('taps-')]}"
                                       f"{': tap samples' if key.startswith('taps') else ''}")
        elif isinstance(event, Fig5Taps):
            for key, chunk in event.chunks.items():
                T = 0.5 / chunk.params["f"] + chunk.params["tau_r"]  # its run's tap period
                self.sources[key].stream(decimated_line(chunk.t, chunk.ybar / self.d,
                                                        (0.0, self.taps * T)))
                taps = chunk.tap_samples[chunk.tap_samples["k"] >= len(self.sources[
                    f"taps-{key}"].data["t"])]
                self.sources[f"taps-{key}"].stream({"t": taps["t"], "y": taps["ybar"] / self.d})
        elif isinstance(event, Fig5Classes):
            samples = {k: list(self.sources[f"taps-{k}"].data["y"])[event.transient:]
                       for k in KEYS}
            self.header.object = describe(event, self.labels, samples)

    def export_figure(self):
        return fig5_figure({k: clone_source(s) for k, s in self.sources.items()}, self.labels)

    def __panel__(self):
        return pn.Column(self.toggle, self.header, self.pane, sizing_mode="stretch_width")
