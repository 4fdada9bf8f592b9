"""The downloads: the run as CSV, the shown figures as a standalone HTML file.

The CSV holds the whole record (every recorded sample, not only those drawn): the tap each sample
belongs to, the floor, every sphere, and the models' curves the scene shows, on the DEM's times.
The HTML is self-contained (BokehJS inline, no other file or host: it opens offline), with the
scene's text and the parameters above the figures.
"""

from __future__ import annotations

import html

import numpy as np
from bokeh.embed import file_html
from bokeh.layouts import column
from bokeh.models import Div
from bokeh.resources import Resources

from tapcore.floor import floor_position

from .scenes import SCENES


class Inline(Resources):
    """BokehJS inline, without the files other libraries' models declare (Panel's ESM shim is a
    path on the server: the figures here are Bokeh's own and need none of them)."""

    def __init__(self, components=None):
        super().__init__(mode="inline", components=components)

    def clone(self, *, components=None):  # Bokeh clones it to pick the components used
        return Inline(components=components if components is not None else
                      list(self.components))

    def _collect_external_resources(self, resource_attr):
        return []


#: The models' curves of the overlay, as CSV columns.
CURVES = {"reduced": "reduced_z_over_d", "reduced_column": "reduced_column_z_over_d",
          "hard_ball": "hard_ball_over_d"}


def run_csv(session) -> str:
    """The current run as CSV (``t`` in s, heights over ``d``), or the map orbit."""
    record, orbit = session.record, session.diagrams.map_data
    p = record.params
    lines = [f"# tapcolumn {session.state.scene}: " + ", ".join(
        f"{k}={v}" for k, v in (p.values() if p else {}).items())]
    if record.dem and record.dem[0].t is not None:
        cols = dem_columns(record, "overlay" in SCENES[session.state.scene].panels)
    elif record.fig5["f"]:
        cols = fig5_columns(record, session.state.f2)
    elif orbit is not None:
        cols = {"theta": orbit.theta, "v": orbit.v}
    else:
        cols = {}
    lines.append(",".join(cols))
    rows = np.column_stack(list(cols.values())) if cols else np.zeros((0, 0))
    lines += [",".join(f"{x:.9g}" for x in row) for row in rows]
    return "\n".join(lines) + "\n"


def dem_columns(record, overlay: bool) -> dict:
    """The DEM's record by sample: tap, time, floor, mass centre, spheres, and with the overlay
    the other models' curves and ``N y_1`` (each model's own record, on the DEM's times)."""
    p, dem = record.params, record.dem_series()
    t = dem["t"]
    cols = {"tap": np.concatenate([np.full(len(c.t), k) for k, c in enumerate(record.dem)]),
            "t_s": t, "floor_over_d": floor_position(t, p.a, p.omega, p.T) / p.d,
            "ybar_over_d": dem["ybar"] / p.d}
    if dem.get("positions") is not None:
        for i in range(dem["positions"].shape[1]):
            cols[f"y{i + 1}_over_d"] = dem["positions"][:, i] / p.d
    if overlay:
        for kind, name in CURVES.items():
            other = record.light.get(kind)
            if other is not None and other.t is not None:
                inside = t <= other.t[-1] + 1e-9 * p.T  # the same end, up to rounding
                cols[name] = np.where(inside, np.interp(t, other.t, other.ybar) / p.d, np.nan)
        if dem.get("positions") is not None:
            cols["N_y1_over_d"] = p.N * dem["positions"][:, 0] / p.d
    return cols


def fig5_columns(record, f2: float) -> dict:
    """Fig. 5's two mass centres, the second on the first's times (blank past its end)."""
    p = record.params
    first = np.concatenate([c.t for c in record.fig5["f"]])
    cols = {"t_s": first, "ybar_f_over_d": np.concatenate(
        [c.ybar for c in record.fig5["f"]]) / p.d}
    if record.fig5["f2"]:
        t2 = np.concatenate([c.t for c in record.fig5["f2"]])
        y2 = np.concatenate([c.ybar for c in record.fig5["f2"]]) / p.d
        cols[f"ybar_f2_{f2:g}Hz_over_d"] = np.where(first <= t2[-1], np.interp(first, t2, y2),
                                                    np.nan)
    return cols


def figures_html(figures, title: str, text_html: str = "") -> str:
    """``figures`` (Bokeh figures) in one self-contained page, under ``text_html``."""
    parts = [Div(text=text_html, sizing_mode="stretch_width")] if text_html else []
    return file_html(column([*parts, *figures], sizing_mode="stretch_width"), Inline(),
                     title=title)


def describe_html(state, scene_text_html: str) -> str:
    """The scene's name and text, and the parameters of the run shown, as HTML."""
    values = {"scene": state.scene, "taps": state.taps, "preset": state.preset}
    try:
        p = state.column_params()
        values.update(p.values())
        values.update({"gamma": p.gamma, "gamma_N": p.gamma_N, "DEM step (s)": state.dt(p)})
    except ValueError as exc:
        values["parameters"] = str(exc)
    rows = "".join(f"<tr><td>{html.escape(str(k))}</td><td>"
                   f"{html.escape(f'{v:.6g}' if isinstance(v, float) else str(v))}</td></tr>"
                   for k, v in values.items())
    return (f"<h2>tapcolumn: {html.escape(state.scene)}</h2>{scene_text_html}"
            f"<table class='tc-params'>{rows}</table>")
