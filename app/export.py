"""The downloads: the run as CSV, the shown figures as a standalone HTML file."""

from __future__ import annotations

import numpy as np
from bokeh.embed import file_html
from bokeh.layouts import column
from bokeh.resources import CDN


def run_csv(session) -> str:
    """The current DEM run as CSV (``t`` in s, heights over ``d``), or the map orbit."""
    record, orbit = session.record, session.diagrams.map_data
    dem, p = record.dem_series(), record.params
    lines = [f"# tapcolumn {session.state.scene}: " + ", ".join(
        f"{k}={v}" for k, v in (p.values() if p else {}).items())]
    if dem is not None:
        cols = {"t_s": dem["t"], "ybar_over_d": dem["ybar"] / p.d}
        if dem.get("positions") is not None:
            for i in range(dem["positions"].shape[1]):
                cols[f"y{i + 1}_over_d"] = dem["positions"][:, i] / p.d
    elif orbit is not None:
        cols = {"theta": orbit.theta, "v": orbit.v}
    else:
        cols = {}
    lines.append(",".join(cols))
    rows = np.column_stack(list(cols.values())) if cols else np.zeros((0, 0))
    lines += [",".join(f"{x:.9g}" for x in row) for row in rows]
    return "\n".join(lines) + "\n"


def figures_html(figures, title: str) -> str:
    """``figures`` (Bokeh figures) in one standalone page."""
    return file_html(column(figures, sizing_mode="stretch_width"), CDN, title=title)
