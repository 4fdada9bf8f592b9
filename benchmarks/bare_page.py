"""A bare Panel page with one Bokeh figure: ``bench_app.py`` times the explorer's first figure
against this page's, served by the same server in the same run."""

import panel as pn
from bokeh.plotting import figure

fig = figure(title="one figure", height=380, sizing_mode="stretch_width")
fig.line([0, 1, 2, 3], [0, 1, 0, 1])
pn.pane.Bokeh(fig, sizing_mode="stretch_width").servable()
