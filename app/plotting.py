"""Shared Bokeh figure style for the views (one look across panels and exported HTML)."""

from __future__ import annotations

import html

from bokeh.palettes import Category20_20
from bokeh.plotting import figure

#: Sphere colours cycle through a palette that stays readable with 20 lines.
SPHERE_COLORS = Category20_20

#: Toggle buttons (``RadioButtonGroup``): the chosen one filled, the others outlined, so the
#: choice reads at a glance (the default style differs by a few grey levels).
TOGGLE = {"color": "primary", "variant": "outline"}

MODEL_COLORS = {"dem": "#222222", "reduced": "#e6550d", "reduced_column": "#d6308e",
                "hard_ball": "#3182bd",
                "N y_1": "#31a354", "map": "#756bb1"}


def new_figure(name: str, title: str, x_label: str, y_label: str, **kw):
    """A figure with the app's tools; ``name`` lets browser tests find it."""
    fig = figure(name=name, title=title, x_axis_label=x_label, y_axis_label=y_label,
                 tools="pan,wheel_zoom,box_zoom,reset,save", active_scroll="wheel_zoom",
                 sizing_mode="stretch_width", height=kw.pop("height", 380), **kw)
    fig.toolbar.logo = None
    fig.title.text_font_size = "12pt"
    return fig


def legend_outside(fig, place="above", ncols=None):
    """Move ``fig``'s legend out of the frame (the data stay uncovered), horizontally, in
    ``ncols`` columns."""
    legend = fig.legend[0]
    legend.orientation = "horizontal"
    if ncols:
        legend.ncols = ncols
    legend.margin = 4
    legend.padding = 4
    legend.spacing = 10
    legend.border_line_alpha = 0
    fig.add_layout(legend, place)
    return legend


def show_filled_items(fig) -> None:
    """Show only the legend items whose curves hold data (a scene without a model lists no
    empty entry for it)."""
    for legend in fig.legend:
        for item in legend.items:
            filled = any(len(next(iter(r.data_source.data.values()), ())) for r in item.renderers)
            if item.visible != filled:
                item.visible = filled


def clone_source(source):
    """A new ``ColumnDataSource`` with a copy of ``source``'s data (for standalone export)."""
    from bokeh.models import ColumnDataSource
    return ColumnDataSource({k: list(v) if not hasattr(v, "copy") else v.copy()
                             for k, v in source.data.items()})


class LiveText:
    """Markdown that changes while a run streams (numbers, headers), drawn as Panel's ``HTML``
    model.

    A Panel ``Markdown`` pane resends its stylesheets with every new text, and Bokeh then walks
    every model of the page (~750 in the explorer) to find new references: 4 ms headless, tens
    of ms in a served page with many sessions.  A Bokeh ``Div`` sends one small event, but the
    page then lays out its whole root again (BokehJS re-renders a changed ``Div`` and invalidates
    the layout up to the root: every figure beside it is measured and repainted, 40-120 ms per
    text in the explorer).  Panel's ``HTML`` model is both: one small event, and the page sets
    the element's content, with no layout pass.  Only the sidebar's table needs styles, given
    once.
    """

    CSS = ("table { border-collapse: collapse; width: 100%; font-size: 0.9em; }"
           "td, th { padding: 1px 6px; border-bottom: 1px solid #ddd; text-align: left; }"
           "td:last-child { text-align: right; font-family: monospace; }"
           "p { margin: 0.3em 0; }")

    def __init__(self, text: str = "", name: str | None = None, css_classes=(),
                 margin=(0, 10)):
        from bokeh.models import InlineStyleSheet
        from panel.models.markup import HTML

        self._text = None
        self.div = HTML(name=name, css_classes=list(css_classes), margin=margin,
                        sizing_mode="stretch_width", stylesheets=[InlineStyleSheet(css=self.CSS)])
        self.object = text

    @property
    def object(self) -> str:
        """The Markdown source (what the headless tests read)."""
        return self._text

    @object.setter
    def object(self, text: str) -> None:
        if text != self._text:
            self._text = text
            self.div.text = html_text(_markdown().render(text))

    def __panel__(self):
        import panel as pn
        return pn.pane.Bokeh(self.div, sizing_mode="stretch_width")


def html_text(markup: str) -> str:
    """``markup`` as the text of Panel's ``HTML`` model, which decodes what it shows (the page
    may have changed the model meanwhile, so it is sent encoded)."""
    return html.escape(markup, quote=False)


def markdown_html(text: str) -> str:
    """Markdown as HTML, with the renderer the page uses."""
    return _markdown().render(text)


def _markdown():
    from markdown_it import MarkdownIt  # Panel's own Markdown renderer
    global _MD
    if _MD is None:
        _MD = MarkdownIt("commonmark", {"html": False}).enable("table")
    return _MD


_MD = None
