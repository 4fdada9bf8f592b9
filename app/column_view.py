"""Panel 1: the column's trajectories ``y_i/d`` against ``t`` (the style of the paper's Figs. 1-4).

The DEM streams one chunk per tap; each chunk is decimated to the plot's pixels (``decimate``:
per pixel column the lines' extremes, then only the points that change the drawing) and appended
to the sources, so pan and zoom keep working while the run goes on.  A zoom redraws the record
(kept whole on the server) at the zoomed resolution; a reset goes back to the whole run.  The
x axis spans the run's taps from the start, so the run fills in from left to right; the lines'
source counts the taps drawn in its ``tags`` ``[taps drawn, taps]``.  The mass centre is drawn
in bold dots, the tap starts as triangles on the floor; the legend sits above the frame, off the
data.  The same view draws a scene's reference run (``reference=True``: its ``RefTap`` events,
its own source names), on the ranges of the run beside it.
"""

from __future__ import annotations

import numpy as np
import panel as pn
from bokeh.core.property.descriptors import UnsetValueError
from bokeh.events import RangesUpdate, Reset
from bokeh.models import ColumnDataSource, Range1d

from tapcore.floor import floor_position

from .decimate import DEFAULT_WIDTH_PX, decimate
from .events import DemTap, RefTap, RunStarted
from .plotting import SPHERE_COLORS, clone_source, legend_outside, new_figure

#: One mass-centre dot per this many recorded samples (a dotted line, as in the paper).
DOT_EVERY = 10
#: The plotting area's height in pixels (the figure's 380 less its title and axis).
FRAME_HEIGHT_PX = 300


def title(p) -> str:
    """The run's parameters, restitutions included (Fig. 3 differs from Fig. 2 by e_f only), on
    one short line: Bokeh neither wraps a title nor lays out a multi-line one without clipping."""
    if p is None:
        return "Column trajectories (DEM)"
    return f"DEM: a/d {p.a_over_d:g}, f {p.f:g} Hz, N {p.N}, e_p {p.e_p:g}, e_f {p.e_f:g}"


def explicit_ranges(x_end=1.0, y=(-1.0, 1.0)):
    """Explicit ranges (a plot is never painted without them, even before its data)."""
    return (Range1d(0.0, x_end, reset_start=0.0, reset_end=x_end),
            Range1d(*y, reset_start=y[0], reset_end=y[1]))


def column_figure(sources: dict, n_spheres: int, name="column", params=None, ranges=None):
    """The figure; ``ranges`` ``(x, y)`` shared with another column's, to compare them."""
    x_range, y_range = explicit_ranges() if ranges is None else ranges
    fig = new_figure(f"{name}-figure", title(params), "t (s)", "y / d", x_range=x_range,
                     y_range=y_range)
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
        self.record = lambda: session.record
        p = session.state.column_params()
        self.ranges = explicit_ranges(session.state.taps * p.T, (-1.0, p.N + 1.0))
        #: What the views on these ranges span, by view: x end and y extent (the ranges show
        #: the union).
        self.spans = {"x": {}, "y": {}}
        self.n_spheres = 0
        self.params = None
        self.taps = 0
        self._fresh = True
        self._zoomed = None  # the x window drawn at full resolution, if zoomed
        self._zoom_span = None  # the zoomed window's height (y/d), if known
        self.sources = {}
        self.pane = pn.pane.Bokeh(sizing_mode="stretch_width")
        self._reset(session.state.N, None, session.state.taps, p.T)
        session.outbox.listeners.append(self.on_event)

    @property
    def fig(self):
        return self.pane.object

    @property
    def chunks(self) -> list:
        record = self.record()
        return record.reference if self.reference else record.dem

    def _reset(self, n_spheres, params, taps, T):
        taps_t = [k * T for k in range(taps)] if params is not None else []
        cols = {"t": [], "floor": [], **{f"y{i}": [] for i in range(n_spheres)}}
        name = self.name_
        if not self.sources:  # the same sources for the whole session (the page finds them)
            self.sources = {"lines": ColumnDataSource(cols, name=f"{name}-lines", tags=[0, taps]),
                            "dots": ColumnDataSource({"t": [], "ybar": []}, name=f"{name}-dots"),
                            "taps": ColumnDataSource({"t": [], "y": []}, name=f"{name}-taps")}
        self._fresh = True  # the old run stays on screen until the new one's first tap
        self.taps, self._zoomed = taps, None
        self.spans["y"][name] = None
        self.sources["taps"].data = {"t": taps_t, "y": [0.0] * len(taps_t)}
        if n_spheres != self.n_spheres:  # one line per sphere: a new figure
            self.sources["lines"].data = cols
            self.n_spheres = n_spheres
            self.pane.object = column_figure(self.sources, n_spheres, name, params, self.ranges)
            self.fig.on_event(RangesUpdate, self._on_ranges)
            self.fig.on_event(Reset, lambda _ev: self._redraw(None))
        elif params is not None:
            self.fig.title.text = title(params)
        self.spans["x"][name] = taps * T
        end = max(self.spans["x"].values())
        self.ranges[0].update(start=0.0, end=end, reset_start=0.0, reset_end=end)

    def share_ranges(self, other: ColumnView) -> None:
        """Pan, zoom and scale together with ``other`` (a run and its reference)."""
        self.ranges, self.spans = other.ranges, other.spans
        fig = self.pane.object
        fig.x_range, fig.y_range = self.ranges

    def on_event(self, event):
        match event:
            case RunStarted(params=p, taps=taps):
                if self.reference:  # the run beside it, at the scene's changes
                    if "reference" not in self.state.scene_obj.panels:
                        self.spans["x"].pop(self.name_, None)
                        self.spans["y"].pop(self.name_, None)
                        return
                    p = self.state.column_params(**self.state.scene_obj.reference)
                self.params = p
                self._reset(p.N, p, taps, p.T)
            case DemTap(chunk=chunk) | RefTap(chunk=chunk) if (
                    isinstance(event, self.tap_event) and chunk.positions is not None):
                self._append(chunk)

    # -- what is sent -----------------------------------------------------------------------------
    @property
    def width_px(self) -> int:
        """The plotting area's width as the page reports it (before that: a 1400 px screen's)."""
        try:
            return self.fig.inner_width or DEFAULT_WIDTH_PX
        except UnsetValueError:
            return DEFAULT_WIDTH_PX

    @property
    def _y(self):
        """The data's vertical extent so far (y/d)."""
        return self.spans["y"].get(self.name_)

    def _series(self, t, positions, ybar):
        p = self.params
        y = positions / p.d
        return {"t": t, "floor": floor_position(t, p.a, p.omega, p.T) / p.d,
                **{f"y{i}": y[:, i] for i in range(y.shape[1])}}, ybar / p.d

    def _decimated(self, cols: dict, x_range, y_span=None) -> dict:
        lines = np.column_stack([cols[k] for k in cols if k != "t"])
        lo, hi = float(lines.min()), float(lines.max())
        if self._y is not None:
            lo, hi = min(lo, self._y[0]), max(hi, self._y[1])
        self.spans["y"][self.name_] = (lo, hi)
        keep = decimate(cols["t"], lines, x_range, self.width_px, FRAME_HEIGHT_PX,
                        y_span=hi - lo if y_span is None else y_span)
        return {k: np.asarray(v)[keep] for k, v in cols.items()}

    def _append(self, chunk):
        cols, ybar = self._series(chunk.t, chunk.positions, chunk.ybar)
        new = self._decimated(cols, (0.0, self.taps * self.params.T))
        dots = {"t": chunk.t[::DOT_EVERY], "ybar": ybar[::DOT_EVERY]}
        lines = self.sources["lines"]
        done = lines.tags[0] + 1 if not self._fresh else 1
        if self._fresh:  # replace in one message rather than clear, then append
            self._fresh = False
            lines.data = new
            self.sources["dots"].data = dots
        elif self._zoomed is None:
            lines.stream(new)
            self.sources["dots"].stream(dots)
        else:  # zoomed in: the new tap joins the full-resolution window's redraw
            self.sources["dots"].stream(dots)
            self._redraw(self._zoomed)
        lines.tags = [done, self.taps]
        self._fit_y()

    def _fit_y(self):
        """The y range follows the data of the views on it (an explicit range: a plot never
        painted without one) unless the reader has zoomed."""
        extents = [e for e in self.spans["y"].values() if e is not None]
        if self._zoomed is not None or not extents:
            return
        lo, hi = min(e[0] for e in extents), max(e[1] for e in extents)
        pad = 0.05 * max(hi - lo, 1.0)
        self.ranges[1].update(start=lo - pad, end=hi + pad, reset_start=lo - pad,
                              reset_end=hi + pad)

    # -- zoom -------------------------------------------------------------------------------------
    def _on_ranges(self, event):
        if event.x0 is None or event.x1 is None or self.params is None:
            return
        full = self.taps * self.params.T
        window = None if event.x1 - event.x0 >= 0.9 * full else (event.x0, event.x1)
        y = (getattr(event, "y0", None), getattr(event, "y1", None))
        self._zoom_span = None if window is None or None in y else abs(y[1] - y[0])
        if window != self._zoomed or self._zoom_span is not None:
            self._redraw(window)

    def _redraw(self, window):
        """The record drawn again: over the zoomed ``window`` (and as much again on each side,
        for a pan) at that window's resolution, or the whole run at the plot's."""
        self._zoomed = window
        chunks = self.chunks
        if self.params is None or not chunks or chunks[0].positions is None:
            return
        t = np.concatenate([c.t for c in chunks])
        full = (0.0, self.taps * self.params.T)
        if window is None:
            inside, x_range = slice(None), full
        else:
            w = window[1] - window[0]
            inside = (t >= window[0] - w) & (t <= window[1] + w)
            x_range = window
        positions = np.concatenate([c.positions for c in chunks])[inside]
        cols, _ = self._series(t[inside], positions, np.zeros(len(positions)))
        self.sources["lines"].data = self._decimated(
            cols, x_range, None if window is None else self._zoom_span)

    def export_figure(self):
        x, y = self.ranges
        return column_figure({k: clone_source(s) for k, s in self.sources.items()},
                             self.n_spheres, self.name_, self.params,
                             explicit_ranges(x.end, (y.start, y.end)))

    def __panel__(self):
        return pn.Column(self.pane, sizing_mode="stretch_width")
