"""The Accuracy scene's panel: the shipped work-precision report, log-log, with the
presets as markers and the current step as a vertical line, and the error estimated for the
current settings (``tapcore.accuracy``: a table look-up, no model is run).

``accuracy_summary`` is the logic (no Panel); ``AccuracyView`` only draws it.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, Span

from tapcore.accuracy import (
    PRESETS,
    estimate_error,
    load_report,
    preset_dt,
    work_precision_curves,
)

from .plotting import TOGGLE, LiveText, clone_source, legend_outside, new_figure

#: Plot axes: the step (transferable between parameters) or the measured cost.
X_AXES = {"dt": ("dt_over_stable", "dt / dt_stable"),
          "wall": ("wall_per_tap", "wall time per simulated tap (s, report's N = 20)")}
CASES = {"fig1": ("Fig. 1", "#222222"), "fig2": ("Fig. 2", "#e6550d")}
MEASURES = {"first_tap": ("first tap", "solid"), "pulse": ("pulse", "dashed")}
PRESET_MARKERS = {"interactive": "triangle", "paper": "square"}
#: Marker sizes (px): a preset's ring holds the star when the current step is that preset's
#: (a triangle's inscribed circle has a third of its height, ~0.29 of its size; a square's half).
STAR_SIZE = 12
PRESET_SIZES = {"interactive": 26, "paper": 18}
WATCHED = ("a_over_d", "f", "e", "N", "tau_r", "e_f", "contact_law", "d", "K1", "preset",
           "scene")


@functools.lru_cache(maxsize=1)
def shipped_report() -> dict:
    """The committed report (``assets/accuracy/accuracy.json``), read once per process."""
    return load_report()


def loglog_interp(x: float, xs, ys) -> float:
    """``ys`` at ``x`` by linear interpolation in log-log (nearest value outside ``xs``)."""
    xs, ys = np.asarray(xs, float), np.asarray(ys, float)
    ok = (xs > 0) & (ys > 0)
    if not ok.any() or not x > 0:
        return math.nan
    return float(np.exp(np.interp(math.log(x), np.log(xs[ok]), np.log(ys[ok]))))


def accuracy_summary(params, dt: float, report: dict) -> dict:
    """What the panel shows for ``params`` run at step ``dt``: the report's DEM curves for the
    contact law in use, the error estimated at ``dt`` and at each preset's step."""
    curves = {c["case"]: c for c in work_precision_curves(report)
              if c["model"] == "dem" and c["law"] == params.contact_law}
    steps = {"current": dt, **{name: preset_dt(params, name) for name in PRESETS}}
    estimates = {k: {"dt": step, "x": step / params.dt_stable,
                     **estimate_error(params, step, report)} for k, step in steps.items()}
    for est in estimates.values():  # cost: the report's wall time at this dt / dt_stable
        est["wall_per_tap"] = {case: loglog_interp(est["x"], c["dt_over_stable"],
                                                   c["wall_per_tap"])
                               for case, c in curves.items()}
    return {"law": params.contact_law, "curves": curves, "estimates": estimates,
            "N_report": report["settings"]["N"]}


def _fmt(x: float) -> str:
    return "n/a" if x is None or not math.isfinite(x) else f"{x:.2g}"


def describe(summary: dict, preset: str) -> str:
    """The text under the plot: the current step, its estimated error, the presets' numbers."""
    cur = summary["estimates"]["current"]
    unresolved = [CASES[c][0] for c, ok in cur["resolved"].items() if not ok]
    per_case = ", ".join(f"{CASES[c][0]} {_fmt(v)} d" for c, v in cur["cases"].items())
    lines = [(f"**Current step** (preset *{preset}*, law {summary['law']}): dt = "
             f"{cur['dt']:.3g} s = {cur['x']:.3g} dt_stable. Estimated error over the first "
             f"tap **{_fmt(cur['error'])} d** ({per_case}); over the launch pulse "
             f"**{_fmt(cur['pulse_error'])} d**.")]
    if unresolved:
        lines.append(f"For {' and '.join(unresolved)} the report's reference does not resolve the "
                     "whole first tap: that number is the landing cascade's spread between "
                     "steps, not a step error.")
    if cur["extrapolated"]:
        lines.append("This step lies outside the report's measured steps: the nearest value "
                     "is quoted.")
    rows = [("| preset | dt (s) | dt / dt_stable | first tap (d) | pulse (d) | s per tap "
            f"(N = {summary['N_report']}) |"), "|---|---|---|---|---|---|"]
    for name in PRESETS:
        est = summary["estimates"][name]
        walls = [w for w in est["wall_per_tap"].values() if math.isfinite(w)]
        cost = f"{min(walls):.2g}-{max(walls):.2g}" if walls else "n/a"
        rows.append(f"| {name} | {est['dt']:.3g} | {est['x']:.3g} | {_fmt(est['error'])} | "
                    f"{_fmt(est['pulse_error'])} | {cost} |")
    return "\n\n".join(lines) + "\n\n" + "\n".join(rows)


def accuracy_figure(sources: dict, axis: str, current_x: float):
    fig = new_figure("accuracy-figure", "DEM error against the step (report)",
                     X_AXES[axis][1], "max |ybar − ybar_ref| / d", height=380,
                     x_axis_type="log", y_axis_type="log")
    for case, (case_label, color) in CASES.items():
        for measure, (m_label, dash) in MEASURES.items():
            fig.line("x", "y", source=sources[f"{case}-{measure}"], color=color, line_width=2,
                     line_dash=dash, legend_label=f"{case_label}: {m_label}")
            fig.scatter("x", "y", source=sources[f"{case}-{measure}"], color=color, size=4)
    for name, marker in PRESET_MARKERS.items():  # hollow rings, wide enough for the star inside
        fig.scatter("x", "y", source=sources[f"preset-{name}"], marker=marker,
                    size=PRESET_SIZES[name], fill_alpha=0, line_color="#3182bd", line_width=1.5,
                    legend_label=f"preset: {name}")
    fig.scatter("x", "y", source=sources["current"], marker="star", size=STAR_SIZE,
                color="#31a354", line_color="#00441b", legend_label="current step",
                name="accuracy-star")  # drawn last: on top of the preset rings
    fig.add_layout(Span(location=current_x, dimension="height", line_color="#31a354",
                        line_width=2, line_dash="dotdash", name="accuracy-step-line",
                        visible=axis == "dt", level="underlay"))
    fig.legend.click_policy = "hide"
    legend_outside(fig, ncols=3)  # off the frame, which the curves fill; above, so that a
    # narrow page keeps the plot's width
    return fig


class AccuracyView(pn.viewable.Viewer):
    """Redraws when the parameters, the preset or the x axis change, while the scene shows it."""

    def __init__(self, session, report: dict | None = None, **params):
        super().__init__(**params)
        self.state = state = session.state
        self._report = report
        self.axis = "dt"
        self.summary = None
        keys = [f"{c}-{m}" for c in CASES for m in MEASURES] + \
            [f"preset-{n}" for n in PRESETS] + ["current"]
        self.sources = {k: ColumnDataSource({"x": [], "y": []}, name=f"accuracy-{k}")
                        for k in keys}
        self.text = LiveText("", name="accuracy-text", margin=(0, 10))
        self.axis_toggle = pn.widgets.RadioButtonGroup(
            label="x axis", options={"dt / dt_stable": "dt", "wall time per tap": "wall"},
            value="dt", width=300, **TOGGLE)
        self.axis_toggle.param.watch(self._on_axis, "value")
        self.pane = pn.pane.Bokeh(accuracy_figure(self.sources, self.axis, 1.0),
                                  sizing_mode="stretch_width")
        state.param.watch(self.update, list(WATCHED))
        self.update()

    @property
    def shown(self) -> bool:
        return "accuracy" in self.state.scene_obj.panels

    @property
    def current_line(self):
        return next(r for r in self.pane.object.center
                    if getattr(r, "name", "") == "accuracy-step-line")

    def _on_axis(self, event):
        self.axis = event.new
        fig = self.pane.object
        fig.xaxis.axis_label = X_AXES[self.axis][1]
        self.current_line.visible = self.axis == "dt"
        self.update()

    def update(self, *_events):
        """Recompute from the report (a look-up: no model runs), only while shown."""
        if not self.shown:
            return
        try:
            report = self._report if self._report is not None else shipped_report()
            p = self.state.column_params()
            self.summary = accuracy_summary(p, self.state.dt(p), report)
        except (ValueError, FileNotFoundError, KeyError) as exc:
            self.summary = None
            self.text.object = f"**The accuracy estimate is not available:** {exc}"
            for s in self.sources.values():
                s.data = {"x": [], "y": []}
            return
        self._draw(self.summary)
        self.text.object = describe(self.summary, self.state.preset)

    def _x(self, case: str, est: dict) -> float:
        return est["x"] if self.axis == "dt" else est["wall_per_tap"][case]

    def _draw(self, summary: dict) -> None:
        xkey = X_AXES[self.axis][0]
        for case, curve in summary["curves"].items():
            for measure in MEASURES:
                keep = np.isfinite(curve[xkey]) & (curve[measure] > 0)
                self.sources[f"{case}-{measure}"].data = {"x": curve[xkey][keep],
                                                          "y": curve[measure][keep]}
        for key in [f"preset-{n}" for n in PRESETS] + ["current"]:
            est = summary["estimates"][key.removeprefix("preset-")]
            pts = [(self._x(case, est), self._y(summary, case, measure, est))
                   for case in summary["curves"] for measure in MEASURES]
            self.sources[key].data = {"x": [x for x, _ in pts], "y": [y for _, y in pts]}
        self.current_line.location = summary["estimates"]["current"]["x"]

    @staticmethod
    def _y(summary, case, measure, est) -> float:
        """The error of ``case`` at the step of ``est`` (the curve, log-log interpolated)."""
        if measure == "first_tap":
            return est["cases"][case]
        curve = summary["curves"][case]
        return loglog_interp(est["x"], curve["dt_over_stable"], curve[measure])

    def export_figure(self):
        fig = accuracy_figure({k: clone_source(s) for k, s in self.sources.items()}, self.axis,
                              self.current_line.location)
        fig.xaxis.axis_label = X_AXES[self.axis][1]
        return fig

    def __panel__(self):
        return pn.Column(self.axis_toggle, self.pane, self.text, sizing_mode="stretch_width")
