"""The tapcolumn explorer (placeholder until the app lands): ``panel serve app/explorer.py``."""

import panel as pn

pn.extension()
pn.pane.Markdown("# tapcolumn\nThe explorer is being built.").servable(title="tapcolumn")
