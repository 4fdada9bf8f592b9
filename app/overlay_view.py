"""Panel 2: the mass centre by every model on one plot, with the discrepancy as numbers.

The DEM's ``ybar``, the reduced model's ``z`` (eqs. 8-11), the hard ball's equivalent height
(gravity ``g/N``) and ``N y_1``, the paper's postulate ``y_1 ~ ybar/N``.
"""

from __future__ import annotations

import panel as pn
from bokeh.models import ColumnDataSource

from .events import DemTap, ModelRun, RunStarted
from .plotting import MODEL_COLORS, LiveText, clone_source, new_figure

LABELS = {"dem": "DEM ybar/d", "reduced": "reduced model z/d", "hard_ball": "hard ball (g/N)",
          "N y_1": "N y_1/d (DEM)"}

GAP_LABELS = {"reduced": "z", "hard_ball": "hard ball", "N y_1": "N y_1"}


def overlay_figure(sources: dict):
    fig = new_figure("overlay-figure", "Mass centre: DEM, reduced model, hard ball, N y_1",
                     "t (s)", "height / d")
    fig.line("t", "y", source=sources["N y_1"], color=MODEL_COLORS["N y_1"], line_width=1,
             legend_label=LABELS["N y_1"])
    fig.line("t", "y", source=sources["dem"], color=MODEL_COLORS["dem"], line_width=2.5,
             legend_label=LABELS["dem"])
    for kind in ("reduced", "hard_ball"):
        fig.line("t", "y", source=sources[kind], color=MODEL_COLORS[kind], line_width=1.5,
                 line_dash="dashed", legend_label=LABELS[kind])
    fig.legend.location = "top_left"
    fig.legend.click_policy = "hide"
    return fig


class OverlayView(pn.viewable.Viewer):
    def __init__(self, session, **params):
        super().__init__(**params)
        self.record = lambda: session.record
        self.params = None
        self.sources = {k: ColumnDataSource({"t": [], "y": []},
                                            name=f"overlay-{k.replace(' ', '')}")
                        for k in LABELS}
        self.numbers = LiveText("", name="overlay-numbers", margin=(0, 10))
        self.pane = pn.pane.Bokeh(overlay_figure(self.sources), sizing_mode="stretch_width")
        session.outbox.listeners.append(self.on_event)

    def on_event(self, event):
        match event:
            case RunStarted(params=p):
                self.params = p
                for s in self.sources.values():
                    s.data = {"t": [], "y": []}
            case DemTap(chunk=c):
                p = self.params
                self.sources["dem"].stream({"t": c.t, "y": c.ybar / p.d})
                if c.positions is not None:
                    self.sources["N y_1"].stream({"t": c.t, "y": p.N * c.positions[:, 0] / p.d})
            case ModelRun(kind=kind, result=r) if r.t is not None:
                self.sources[kind].data = {"t": r.t, "y": r.ybar / self.params.d}
            case _:
                return
        self._show_numbers()

    def _show_numbers(self):
        gaps = self.record().discrepancy()
        parts = [f"max |ybar − {GAP_LABELS[k]}| = **{v:.3g} d**"
                 for k, v in gaps.items() if v is not None]
        self.numbers.object = " · ".join(parts) or "*waiting for the first tap…*"

    def export_figure(self):
        return overlay_figure({k: clone_source(s) for k, s in self.sources.items()})

    def __panel__(self):
        return pn.Column(self.numbers, self.pane, sizing_mode="stretch_width")
