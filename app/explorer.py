"""The tapcolumn explorer: ``panel serve app/explorer.py``.

One session = one ``ExplorerState`` (logic, no Panel) shown by thin views.  Worker threads
deliver their chunks through ``doc.add_next_tick_callback``, which runs them on the session's
event loop holding the document lock: the Bokeh sources are only ever touched there.
"""

from __future__ import annotations

import io
import sys
from functools import partial
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:  # run from a checkout without installing
    sys.path.insert(0, str(ROOT))

import panel as pn
from bokeh.embed import file_html
from bokeh.layouts import column as bokeh_column
from bokeh.resources import CDN
from panel.io.state import set_curdoc

from app import server
from app.accuracy_view import AccuracyView
from app.atlas_view import AtlasView
from app.bifurcation_view import BifurcationView
from app.column_view import ColumnView
from app.controls_view import ControlsView
from app.fig5_view import Fig5View
from app.map_view import MapView
from app.overlay_view import OverlayView
from app.scenes import SCENES
from app.state import URL_KEYS, ExplorerState

ASSETS = ROOT / "assets"
TITLES = {"column": "Column trajectories", "overlay": "Mass-centre overlay",
          "map": "Impact-map orbit", "bifurcation": "Bifurcation diagram",
          "fig5": "Fig. 5: mass centre at two frequencies",
          "accuracy": "Accuracy against run time", "atlas": "Parameter atlas"}
VIEWS = {"column": ColumnView, "overlay": OverlayView, "map": MapView,
         "bifurcation": BifurcationView, "fig5": Fig5View, "accuracy": AccuracyView,
         "atlas": AtlasView}

#: Views built only when a scene first shows them (most sessions never open them; they need
#: no run events, reading the state's parameters and files when built).
LAZY = ("accuracy", "atlas")

pn.extension(raw_css=[(ASSETS / "style.css").read_text()])


class Explorer:
    """Builds one session's page around its state."""

    def __init__(self, state: ExplorerState):
        self.state = state
        self.views = {k: cls(state) for k, cls in VIEWS.items() if k not in LAZY}
        self.cards = {k: pn.Card(*([self.views[k]] if k in self.views else []),
                                 title=TITLES[k], collapsible=False,
                                 css_classes=[f"panel-{k}"], sizing_mode="stretch_width")
                      for k in VIEWS}
        self.scene_text = pn.pane.Markdown("", css_classes=["scene-text"])
        self.alert = pn.pane.Alert("", alert_type="danger", visible=False,
                                   css_classes=["app-message"])
        self.gamma_toggle = pn.widgets.RadioButtonGroup.from_param(
            state.param.gamma_mode, name="map parameter")
        state.param.watch(self._show_scene, "scene")
        state.param.watch(self._show_message, "message")
        self._show_scene()
        self._show_message()

    def _show_scene(self, *_):
        scene = SCENES[self.state.scene]
        self.scene_text.object = f"**{scene.name}.** {scene.text}"
        for key, card in self.cards.items():
            card.visible = key in scene.panels
            if card.visible and key not in self.views:  # first shown: built now
                self.views[key] = VIEWS[key](self.state)
                card.append(self.views[key])

    def _show_message(self, *_):
        self.alert.object = self.state.message
        self.alert.visible = bool(self.state.message)

    def csv(self):
        return io.StringIO(self.state.csv())

    def html(self):
        shown = [k for k in self.views if k in SCENES[self.state.scene].panels]
        figs = [self.views[k].export_figure() for k in shown]
        return io.StringIO(file_html(bokeh_column(figs, sizing_mode="stretch_width"), CDN,
                                     title=f"tapcolumn: {self.state.scene}"))

    def downloads(self):
        return pn.Column(
            pn.widgets.FileDownload(callback=self.csv, filename="tapcolumn_run.csv",
                                    label="Download run (CSV)", button_type="primary"),
            pn.widgets.FileDownload(callback=self.html, filename="tapcolumn_figures.html",
                                    label="Download figures (HTML)"),
            sizing_mode="stretch_width")

    def main(self):
        map_card = self.cards["map"]
        map_card.insert(0, self.gamma_toggle)
        # One column: hidden panels then take no room (the template frames each main item).
        return [pn.Column(self.scene_text, self.alert, *self.cards.values(),
                          sizing_mode="stretch_width")]


def _held(doc, fn, sent) -> None:
    """Run a drain of the state's events on the document's loop (``add_next_tick_callback`` is
    thread-safe and runs it under the document lock) with the document's events held: the
    drain's changes reach the page in one message, drawn once, not one message per change.
    ``sent()`` follows, once the message is written to the socket."""
    with set_curdoc(doc), pn.io.hold(doc):  # Panel's own idea of the current document may be
        fn()  # another session's here (seen: a page that stopped receiving mid-run at k = 10)
    sent()


def url_query() -> dict:
    args = pn.state.session_args or {}
    return {k: v[0].decode() if isinstance(v[0], bytes) else v[0] for k, v in args.items() if v}


def serve_session():
    state = ExplorerState()
    server.open_session(state)  # the server's limits (--args / env); counted in the stats
    doc = pn.state.curdoc
    if doc is not None and doc.session_context is not None:
        state.dispatch = lambda fn: doc.add_next_tick_callback(partial(_held, doc, fn, state.sent))
        pn.state.on_session_destroyed(lambda _ctx: state.close())
    state.apply_query(url_query())
    explorer = Explorer(state)
    controls = ControlsView(state)
    # No busy spinner: Panel syncs every template's spinner to one process-wide busy flag, so
    # each event of any session sent a change to every page (k^2 messages for k sessions).
    template = pn.template.FastListTemplate(
        title="tapcolumn: the tapped granular column", favicon=str(ASSETS / "icon.svg"),
        sidebar=[controls, explorer.downloads()], main=explorer.main(),
        accent="#3182bd", sidebar_width=330, busy_indicator=None)

    def sync_url(*_):
        if pn.state.location is not None:
            pn.state.location.update_query(**state.query())

    state.param.watch(sync_url, [k for k in URL_KEYS if k != "e_p"])  # e_p is e

    def start():
        state.start()
        sync_url()

    pn.state.onload(start)
    return template


if __name__.startswith("bokeh"):
    serve_session().servable()
