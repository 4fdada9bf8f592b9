"""Panel 2: the mass centre by every model, with the discrepancy as numbers, on two plots that
share their time axis, so that the DEM's curves stay readable whatever the models do.

Near: the DEM's mass centre ``ybar``, on an axis of its own, with the reduced model under the
column closure (``closure="column"``: one ball of mass ``N m`` under ``g``), which tracks it.  Far (log scale): the paper's
postulate ``N y_1`` (``y_1 ~ ybar/N``) and closure, the reduced model's ``z`` (eqs. 8-11), and
the hard ball's equivalent height (gravity ``g/N``), which fly about ``N^2`` times higher than
the column; the DEM's ``ybar`` again, thin, for reference.  Each plot's y axis follows the
curves shown in it (hidden ones in the legend drop out).
"""

from __future__ import annotations

import panel as pn
from bokeh.models import ColumnDataSource, DataRange1d, Range1d

from .decimate import decimated_line
from .events import DemTap, ModelFailed, ModelRun, RunDone, RunStarted
from .plotting import MODEL_COLORS, LiveText, clone_source, legend_outside, new_figure

LABELS = {"dem": "DEM ybar/d", "reduced_column": "reduced z/d (column closure)",
          "reduced": "reduced z/d (eq. 10)",
          "hard_ball": "hard ball (g/N)", "N y_1": "N y_1/d (DEM)"}

GAP_LABELS = {"reduced_column": "z (column closure)", "reduced": "z (eq. 10)",
              "hard_ball": "hard ball", "N y_1": "N y_1"}
#: The curves of each plot (the DEM's ybar also in the far plot, for reference): near, the
#: closure that tracks the column; far, those that fly off it.
NEAR, FAR = ("dem", "reduced_column"), ("N y_1", "reduced", "hard_ball")
#: The models computed after the DEM's first tap: a new run mutes their curves until it
#: replaces them (clearing them would rescale both plots twice per run, and each new axis lays
#: the panel out again).
LATER = ("reduced_column", "reduced", "hard_ball")


def _line(fig, source, kind, **kw):
    dashed = {} if kind in ("dem", "N y_1") else {"line_dash": "dashed"}
    return fig.line("t", "y", source=source, color=MODEL_COLORS[kind],
                    legend_label=LABELS[kind], **{"line_width": 1.5, **dashed, **kw})


def overlay_figures(sources: dict):
    """The near and the far plot, sharing their time axis."""
    y_near = DataRange1d(only_visible=True, range_padding=0.08)
    near = new_figure("overlay-figure", "DEM mass centre and the column closure", "t (s)",
                      "ybar / d", height=300, x_range=Range1d(0.0, 1.0), y_range=y_near)
    y_near.renderers = [_line(near, sources["dem"], "dem", line_width=2.5),
                        _line(near, sources["reduced_column"], "reduced_column")]
    y_far = DataRange1d(only_visible=True)
    far = new_figure("overlay-far-figure", "Eq. 10, hard ball, N y_1 (log scale)", "t (s)",
                     "height / d", height=300,
                     x_range=near.x_range, y_range=y_far, y_axis_type="log")
    y_far.renderers = [_line(far, sources["dem"], "dem", line_width=1, alpha=0.7)] + \
        [_line(far, sources[k], k) for k in FAR]
    for fig in (near, far):
        fig.legend.click_policy = "hide"
        legend_outside(fig, ncols=2)
    return near, far


class OverlayView(pn.viewable.Viewer):
    def __init__(self, session, **params):
        super().__init__(**params)
        self.record = lambda: session.record
        self.params, self.x_range = None, (0.0, 1.0)
        self.sources = {k: ColumnDataSource({"t": [], "y": []},
                                            name=f"overlay-{k.replace(' ', '')}")
                        for k in LABELS}
        p = session.state.column_params()  # drawn before a run: at rest (never without ranges)
        self._at_rest(session.state.models.rest_height(p) / p.d)
        self.numbers = LiveText("", name="overlay-numbers", margin=(0, 10))
        near, far = overlay_figures(self.sources)
        self.renderers = {k: [r for f in (near, far) for r in f.renderers
                              if r.data_source is self.sources[k]] for k in LATER}
        self.stale: set[str] = set()
        self.panes = [pn.pane.Bokeh(f, sizing_mode="stretch_width") for f in (near, far)]
        session.outbox.listeners.append(self.on_event)

    @property
    def pane(self):
        return self.panes[0]

    def on_event(self, event):
        match event:
            case RunStarted(params=p, taps=taps):
                self.params, self.x_range = p, (0.0, taps * p.T)  # the run fills it in
                x = self.pane.object.x_range
                x.update(start=0.0, end=taps * p.T, reset_start=0.0, reset_end=taps * p.T)
                for k, s in self.sources.items():
                    if k not in LATER:
                        s.data = {"t": [], "y": []}
                self._mute(k for k in LATER if len(self.sources[k].data["t"]))
                self._at_rest(event.ybar0 / p.d)
            case DemTap(chunk=c):
                p = self.params
                self.sources["dem"].stream(decimated_line(c.t, c.ybar / p.d, self.x_range))
                if c.positions is not None:
                    self.sources["N y_1"].stream(decimated_line(
                        c.t, p.N * c.positions[:, 0] / p.d, self.x_range))
            case ModelRun(kind=kind, result=r) if r.t is not None:
                self.sources[kind].data = decimated_line(r.t, r.ybar / self.params.d,
                                                         self.x_range)
                self._unmute([kind])
            case ModelFailed(kind=kind) if kind in LATER:
                self._clear([kind])
            case RunDone():  # what this run did not replace is not this run's
                self._clear(list(self.stale))
            case _:
                return
        self._show_numbers()

    def _mute(self, kinds) -> None:
        for k in kinds:
            self.stale.add(k)
            for r in self.renderers[k]:
                r.muted = True

    def _unmute(self, kinds) -> None:
        for k in kinds:
            if k in self.stale:
                self.stale.discard(k)
                for r in self.renderers[k]:
                    r.muted = False

    def _clear(self, kinds) -> None:
        for k in kinds:
            self.sources[k].data = {"t": [], "y": []}
        self._unmute(kinds)

    def _at_rest(self, ybar0) -> None:
        """The DEM's curve starts at rest: a plot never drawn without data (nor ranges)."""
        self.sources["dem"].data = {"t": [0.0], "y": [ybar0]}

    def _show_numbers(self):
        gaps = self.record().discrepancy()
        parts = [f"max |ybar − {label}| = **{gaps[k]:.3g} d**"
                 for k, label in GAP_LABELS.items() if gaps.get(k) is not None]
        self.numbers.object = " · ".join(parts) or "*waiting for the first tap…*"

    def export_figure(self):
        from bokeh.layouts import column
        figures = overlay_figures({k: clone_source(s) for k, s in self.sources.items()})
        shown = self.pane.object.x_range  # the run's span (the new figure's is a placeholder)
        figures[0].x_range.update(start=shown.start, end=shown.end)
        return column(list(figures), sizing_mode="stretch_width")

    def __panel__(self):
        return pn.Column(self.numbers, *self.panes, sizing_mode="stretch_width")
