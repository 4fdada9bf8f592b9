"""The tapcolumn explorer: ``panel serve app/explorer.py`` (or ``tapcolumn-explorer``).

Bokeh runs this script once per session, as a module it clears when the session ends, so it
holds no code: the page is ``app.page``'s.
"""

import panel as pn

from app import STATIC
from app.page import serve_session

pn.extension(raw_css=[(STATIC / "style.css").read_text()])

if __name__.startswith("bokeh"):
    serve_session().servable()
