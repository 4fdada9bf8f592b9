"""Panel 1: the column's trajectories ``y_i/d`` against ``t`` (the style of the paper's Figs. 1-4).

The DEM streams one chunk per tap; each chunk is appended to the sources, so pan and zoom keep
working while the run goes on.  The mass centre is drawn in bold dots, the tap starts as
triangles on the floor; the legend sits above the frame, off the data.  The same view draws a
scene's reference run (``reference=True``: its ``RefTap`` events, its own source names).
"""

from __future__ import annotations

import panel as pn
from bokeh.models import ColumnDataSource, DataRange1d

from tapcore.floor import floor_position

from .events import DemTap, RefTap, RunStarted
from .plotting import SPHERE_COLORS, clone_source, legend_outside, new_figure

#: One mass-centre dot per this many recorded samples (a dotted line, as in the paper).
DOT_EVERY = 10


def title(p) -> str:
    """The run's parameters, restitutions included (Fig. 3 differs from Fig. 2 by e_f only), on
    two lines: a narrow plot cuts a title off (Bokeh does not wrap it)."""
    if p is None:
        return "Column trajectories (DEM)"
    return (f"DEM: a/d = {p.a_over_d:g}, f = {p.f:g} Hz, N = {p.N},\n"
            f"e_p = {p.e_p:g}, e_f = {p.e_f:g}")


def column_figure(sources: dict, n_spheres: int, name="column", params=None, ranges=None):
    """The figure; ``ranges`` ``(x, y)`` shared with another column's, to compare them."""
    shared = {} if ranges is None else {"x_range": ranges[0], "y_range": ranges[1]}
    fig = new_figure(f"{name}-figure", title(params), "t (s)", "y / d", **shared)
    fig.line("t", "floor", source=sources["lines"], color="#999999", line_width=1,
             legend_label="floor y0")
    for i in range(n_spheres):
        fig.line("t", f"y{i}", source=sources["lines"],
                 color=SPHERE_COLORS[i % len(SPHERE_COLORS)], line_width=1)
    fig.scatter("t", "ybar", source=sources["dots"], color="black", size=4,
                legend_label="mass centre ybar/d")
    fig.scatter("t", "y", source=sources["taps"], marker="triangle", size=10, color="#444444",
                legend_label="tap start")
    fig.legend.click_policy = "hide"
    legend_outside(fig)
    return fig


class ColumnView(pn.viewable.Viewer):
    def __init__(self, session, reference=False, **params):
        super().__init__(**params)
        self.name_ = "reference" if reference else "column"
        self.tap_event = RefTap if reference else DemTap
        self.reference = reference
        self.state = session.state
        self.ranges = (DataRange1d(), DataRange1d())
        self.n_spheres = 0
        self.params = None
        self._fresh = True
        self.sources = {}
        self.pane = pn.pane.Bokeh(sizing_mode="stretch_width")
        self._reset(session.state.N, None, 0)
        session.outbox.listeners.append(self.on_event)

    def _reset(self, n_spheres, params, taps):
        taps_t = [k * params.T for k in range(taps)] if params is not None else []
        cols = {"t": [], "floor": [], **{f"y{i}": [] for i in range(n_spheres)}}
        name = self.name_
        if not self.sources:  # the same sources for the whole session (the page finds them)
            self.sources = {"lines": ColumnDataSource(cols, name=f"{name}-lines"),
                            "dots": ColumnDataSource({"t": [], "ybar": []}, name=f"{name}-dots"),
                            "taps": ColumnDataSource({"t": [], "y": []}, name=f"{name}-taps")}
        self._fresh = True  # the old run stays on screen until the new one's first tap
        self.sources["taps"].data = {"t": taps_t, "y": [0.0] * len(taps_t)}
        if n_spheres != self.n_spheres:  # one line per sphere: a new figure
            self.sources["lines"].data = cols
            self.n_spheres = n_spheres
            self.pane.object = column_figure(self.sources, n_spheres, name, params, self.ranges)
        elif params is not None:
            self.pane.object.title.text = title(params)

    def share_ranges(self, other: ColumnView) -> None:
        """Pan, zoom and scale together with ``other`` (a run and its reference)."""
        self.ranges = other.ranges
        fig = self.pane.object
        fig.x_range, fig.y_range = self.ranges

    def on_event(self, event):
        match event:
            case RunStarted(params=p, taps=taps):
                if self.reference:  # the run beside it, at the scene's changes
                    if "reference" not in self.state.scene_obj.panels:
                        return
                    p = self.state.column_params(**self.state.scene_obj.reference)
                self.params = p
                self._reset(p.N, p, taps)
            case DemTap(chunk=chunk) | RefTap(chunk=chunk) if (
                    isinstance(event, self.tap_event) and chunk.positions is not None):
                self._append(chunk)

    def _append(self, chunk):
        p = self.params
        y = chunk.positions / p.d
        new = {"t": chunk.t, "floor": floor_position(chunk.t, p.a, p.omega, p.T) / p.d,
               **{f"y{i}": y[:, i] for i in range(y.shape[1])}}
        dots = {"t": chunk.t[::DOT_EVERY], "ybar": chunk.ybar[::DOT_EVERY] / p.d}
        if self._fresh:  # replace in one message rather than clear, then append
            self._fresh = False
            self.sources["lines"].data = new
            self.sources["dots"].data = dots
        else:
            self.sources["lines"].stream(new)
            self.sources["dots"].stream(dots)

    def export_figure(self):
        return column_figure({k: clone_source(s) for k, s in self.sources.items()},
                             self.n_spheres, self.name_, self.params)

    def __panel__(self):
        return pn.Column(self.pane, sizing_mode="stretch_width")
