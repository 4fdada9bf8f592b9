"""Shared Bokeh figure style for the views (one look across panels and exported HTML)."""

from __future__ import annotations

from bokeh.palettes import Category20_20
from bokeh.plotting import figure

#: Sphere colours cycle through a palette that stays readable with 20 lines.
SPHERE_COLORS = Category20_20

MODEL_COLORS = {"dem": "#222222", "reduced": "#e6550d", "hard_ball": "#3182bd",
                "N y_1": "#31a354", "map": "#756bb1"}


def new_figure(name: str, title: str, x_label: str, y_label: str, **kw):
    """A figure with the app's tools; ``name`` lets browser tests find it."""
    fig = figure(name=name, title=title, x_axis_label=x_label, y_axis_label=y_label,
                 tools="pan,wheel_zoom,box_zoom,reset,save", active_scroll="wheel_zoom",
                 sizing_mode="stretch_width", height=kw.pop("height", 380), **kw)
    fig.toolbar.logo = None
    fig.title.text_font_size = "12pt"
    return fig


def clone_source(source):
    """A new ``ColumnDataSource`` with a copy of ``source``'s data (for standalone export)."""
    from bokeh.models import ColumnDataSource
    return ColumnDataSource({k: list(v) if not hasattr(v, "copy") else v.copy()
                             for k, v in source.data.items()})
