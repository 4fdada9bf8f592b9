"""The explorer's page: one ``Session`` (logic, no Panel) shown by thin views, built by
``serve_session`` for ``app/explorer.py``, the script ``panel serve`` runs.

Worker threads deliver their events through the session's event loop (``_on_loop``), where a
next-tick callback runs them holding the document lock: the Bokeh sources are only ever touched
there.  Everything here lives in this imported module, not in the served script: Bokeh runs the
script as a module of the session's document and clears that module's globals when the session
ends (``bokeh.document.modules.DocumentModuleManager.destroy``), while a worker still finishing
its run may call back into the page's code.
"""

from __future__ import annotations

import io
import sys
from functools import partial
from typing import ClassVar

import panel as pn
from panel.io.state import set_curdoc
from panel.theme import fast
from tornado.ioloop import IOLoop

from app import STATIC, stats, urlstate, writes
from app.accuracy_view import AccuracyView
from app.atlas_view import AtlasView
from app.bifurcation_view import BifurcationView
from app.claims_view import ClaimsView
from app.column_view import ColumnView
from app.controls_view import ControlsView
from app.export import describe_html, figures_html, run_csv
from app.fig5_view import Fig5View
from app.limits import Limits
from app.map_view import MapView
from app.overlay_view import OverlayView
from app.plotting import TOGGLE, markdown_html
from app.scenes import SCENES
from app.session import Session
from app.status_view import RESULTS, PanelMessage, StatusView

TITLES = {"column": "Column trajectories", "reference": "Reference run",
          "overlay": "Mass-centre overlay",
          "map": "Impact-map orbit", "bifurcation": "Bifurcation diagram",
          "fig5": "Fig. 5: mass centre at two frequencies", "claims": "The paper's claims",
          "accuracy": "Accuracy against run time", "atlas": "Parameter atlas"}
VIEWS = {"column": ColumnView, "reference": partial(ColumnView, reference=True),
         "overlay": OverlayView, "map": MapView,
         "bifurcation": BifurcationView, "fig5": Fig5View, "claims": ClaimsView,
         "accuracy": AccuracyView,
         "atlas": AtlasView}

#: Views built only when a scene first shows them (most sessions never open them; they need
#: no run events, reading the state's parameters and files when built).
LAZY = ("claims", "accuracy", "atlas")
#: The panels below the column's join the page with its first result, or after this long (ms).
COMPLETE_MS = 3000
#: The models whose failure each panel reports in its own message.
FAILS_IN = {"column": ("dem",), "reference": ("dem",),
            "overlay": ("dem", "reduced", "reduced_column", "hard_ball"), "map": ("map",),
            "bifurcation": ("bifurcation",), "fig5": ("dem",)}

class Fast(fast.Fast):
    """Panel's Fast design without its web font: the page asks no host but its server (a
    classroom may have no internet), and the system's sans-serif reads as well.  (Panel finds
    the design's bundled files by the class's name, so the name stays.)"""

    _resources: ClassVar[dict] = {**fast.Fast._resources, "font": {}}


class Explorer:
    """Builds one session's page around it."""

    def __init__(self, session: Session):
        self.session = state = session
        self.state = state = session.state
        self.views = {k: cls(session) for k, cls in VIEWS.items() if k not in LAZY}
        self.views["reference"].share_ranges(self.views["column"])
        self.status = StatusView(session)
        self.slots: dict = {}  # one per panel below the column's (``main``)
        self.pair = None  # the column and, where the scene shows it, its reference (``main``)
        self._completed = False
        self.cards = {k: pn.Card(*([PanelMessage(session, FAILS_IN[k])] if k in FAILS_IN
                                   else []),
                                 *([self.views[k]] if k in self.views else []),
                                 title=TITLES[k], collapsible=False,
                                 css_classes=[f"panel-{k}"], sizing_mode="stretch_width")
                      for k in VIEWS}
        self.scene_text = pn.pane.Markdown("", css_classes=["scene-text"])
        self.alert = pn.pane.Alert("", alert_type="danger", visible=False,
                                   css_classes=["app-message"])
        self.gamma_toggle = pn.widgets.RadioButtonGroup.from_param(
            state.param.gamma_mode, name="map parameter", **TOGGLE)
        bif = self.views["bifurcation"]
        for widget in (self.gamma_toggle, bif.axis_select, bif.model_select):
            self.status.acknowledge(widget)
        state.param.watch(self._show_scene, "scene")
        state.param.watch(self._show_message, "message")
        self._show_scene()
        self._show_message()

    def _show_scene(self, *_):
        scene = SCENES[self.state.scene]
        self.scene_text.object = f"**{scene.name}.** {scene.text}"
        self.cards["reference"].title = scene.reference_title or TITLES["reference"]
        self.cards["column"].title = TITLES["column"] + (" (the scene's run)"
                                                         if scene.reference else "")
        for key, card in self.cards.items():
            card.visible = key in scene.panels
            if card.visible and key not in self.views:  # first shown: built now
                self.views[key] = VIEWS[key](self.session)
                card.append(self.views[key])
        self._show_slots()
        self._place_reference()

    def _show_message(self, *_):
        self.alert.object = self.state.message
        self.alert.visible = bool(self.state.message)

    def csv(self):
        return io.StringIO(run_csv(self.session))

    def html(self):
        scene = SCENES[self.state.scene]
        shown = [k for k in self.views if k in scene.panels]
        text = describe_html(self.state, markdown_html(scene.text))
        return io.StringIO(figures_html([self.views[k].export_figure() for k in shown],
                                        f"tapcolumn: {self.state.scene}", text))

    def downloads(self):
        return pn.Column(
            pn.widgets.FileDownload(callback=self.csv, filename="tapcolumn_run.csv",
                                    label="Download run (CSV)", color="primary"),
            pn.widgets.FileDownload(callback=self.html, filename="tapcolumn_figures.html",
                                    label="Download figures (HTML)"),
            sizing_mode="stretch_width")

    def main(self):
        """The page's main items, each its own Bokeh root: the status line (it stays in view),
        the scene's text with the run and its reference (side by side where the page is wide
        enough), and one slot per panel below.  BokehJS lays out a root whole whenever a plot in
        it changes size (an axis's labels, a legend), so a panel that redraws lays out only
        itself, not the page's seven figures."""
        self.cards["map"].insert(0, self.gamma_toggle)
        self.pair = pair = pn.FlexBox(self.cards["column"], flex_wrap="wrap",
                                      sizing_mode="stretch_width", gap="10px")
        self._place_reference()
        for key in ("column", "reference"):
            self.cards[key].styles = {"flex": "1 1 440px", "min-width": "0"}
        self.plots = pn.Column(self.scene_text, self.alert, pair, css_classes=["tc-plots"],
                               sizing_mode="stretch_width")
        self.slots = {key: pn.Column(sizing_mode="stretch_width") for key in self.cards
                      if key not in ("column", "reference")}
        self._show_slots()
        return [pn.Column(self.status, css_classes=["tc-status-bar"],
                          sizing_mode="stretch_width"), self.plots, *self.slots.values()]

    def _show_slots(self) -> None:
        """A slot shows its card's visibility, and says it in a class the page's CSS reads: the
        template frames each main item, and a hidden panel's frame takes no room."""
        for key, slot in self.slots.items():
            shown = self.cards[key].visible
            slot.visible = shown
            slot.css_classes = ["tc-plots"] if shown else ["tc-plots", "tc-off"]

    def _place_reference(self) -> None:
        """The reference run is in the column's root only while the scene shows it: hidden
        there, its plot, which shares the column's ranges, would be laid out again with the
        whole root whenever those ranges move (2-3 times a release)."""
        card = self.cards["reference"]
        if self.pair is None or card.visible == (card in self.pair.objects):
            return
        if card.visible:
            self.pair.append(card)
        else:
            self.pair.remove(card)

    def complete(self) -> None:
        """The panels below the column's, added once the page has drawn its first result (a
        document is laid out whole before its first canvas, and the page builds panels added
        later before it draws the next message: the first figure, then the first tap, would
        wait for them all)."""
        if self._completed:
            return
        self._completed = True
        for key, slot in self.slots.items():
            slot.append(self.cards[key])

    def complete_after_first_result(self, later) -> None:
        """``later(self.complete)`` once the first result has been handed to the page."""
        def on_event(event):
            if isinstance(event, RESULTS) and on_event in self.session.outbox.listeners:
                self.session.outbox.listeners.remove(on_event)
                later(self.complete)
        self.session.outbox.listeners.append(on_event)


def _held(doc, fn, sent) -> None:
    """Run a drain of the session's events on the document's loop (a next-tick callback: it
    runs under the document lock) with the document's events held: the drain's changes reach
    the page in one message, drawn once, not one message per change.
    ``sent()``, if given, follows once the message is written to the socket."""
    with set_curdoc(doc), pn.io.hold(doc):  # on this thread Panel's current document may be
        fn()  # another session's: its changes would go to that page
    if sent is not None:
        sent()


def _on_loop(loop, doc, fn, sent=None) -> None:
    """``fn`` on the document's loop, its changes held (``_held``), from any thread.

    Tornado's ``add_callback`` is the thread-safe step; Bokeh's ``add_next_tick_callback`` is then
    called on the loop itself.  Called from a worker, Bokeh's notice of the new callback (a
    document event) races with the loop releasing a document hold, and is lost a few times in a
    thousand calls when the two interleave (``tests/test_app_events.py``): that drain never runs,
    and its page waits for its data for ever.
    """
    loop.add_callback(doc.add_next_tick_callback, partial(_held, doc, fn, sent))


def bind_url(state) -> None:
    """The URL follows the applied controls (Panel's ``pn.state.location``), whole: a value
    the state refused, or one a scene replaced, leaves the link."""
    location = pn.state.location

    def write(*_):
        search = urlstate.search(state)
        if location is not None and location.search != search:
            location.search = search

    state.param.watch(write, list(urlstate.SYNCED))
    write()


def serve_session(models=None):
    """This session's page; ``models``: tapcore's (a test may serve a stand-in)."""
    writes.repair()  # no message to the page left unsent (``app.writes``)
    limits = Limits.parse(sys.argv[1:])  # bokeh sets sys.argv to the --args while it runs
    session = Session(limits=limits, models=models)
    stats.register(session)
    doc = pn.state.curdoc
    served = doc is not None and doc.session_context is not None
    loop = IOLoop.current() if served else None  # a session is built on its server's loop
    if served:
        outbox = session.outbox
        outbox.dispatch = partial(_on_loop, loop, doc, sent=outbox.clock.written)
        pn.state.on_session_destroyed(lambda _ctx: session.close())
    location = pn.state.location
    urlstate.apply_query(session.state, location.query_params if location else {})
    explorer = Explorer(session)
    if doc is not None:
        explorer.status.bind(doc)
    controls = ControlsView(session.state)
    for widget in controls.released():
        explorer.status.acknowledge(widget)
    # No busy spinner: Panel syncs every template's spinner to one process-wide busy flag, so
    # each event of any session sent a change to every page (k^2 messages for k sessions).
    template = pn.template.FastListTemplate(
        title="tapcolumn: the tapped granular column", favicon=str(STATIC / "icon.svg"),
        sidebar=[controls, explorer.downloads()], main=explorer.main(),
        accent="#3182bd", sidebar_width=330, busy_indicator=None, design=Fast,
        font="sans-serif")
    template.config.raw_css.append((STATIC / "page.css").read_text())  # in <head>: first paint

    def start():
        if not served:
            explorer.complete()
        else:  # after the first result, or after COMPLETE_MS if none comes (a refused link)
            explorer.complete_after_first_result(partial(_on_loop, loop, doc))
            doc.add_timeout_callback(partial(_held, doc, explorer.complete, None), COMPLETE_MS)
        session.start()
        bind_url(session.state)

    pn.state.onload(start)
    return template

