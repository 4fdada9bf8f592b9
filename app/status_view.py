"""Signs of work: the run's status line and each panel's own failure message.

The status line says what the run computes ("the DEM: tap 4 of 10", "the reduced model") and
when it is done.  The page dims the plots from a control's release until the new run's first
result arrives: the release is acknowledged in the page itself (``STALE_JS``, attached to every
control), the server clears the flag through the status line's ``tags``.
"""

from __future__ import annotations

import html
import time

import panel as pn
from bokeh.models import CustomJS
from panel.models.markup import HTML

from .events import (
    Asked,
    DemTap,
    Diagram,
    Fig5Taps,
    MapOrbit,
    ModelFailed,
    ModelRun,
    Problem,
    Progress,
    RunDone,
    RunStarted,
)
from .plotting import LiveText, html_text

#: The class that marks a control whose change starts a run.
ACK = "tc-ack"
#: Run in the page once it is drawn: a release of any marked control (a slider's
#: ``value_throttled``, a button group's ``active``, an input's ``value``) dims the plots and
#: reads "computing" at once, before any round trip to the server.
ACK_JS = f"""
const stale = () => {{
  document.body.classList.add('tc-stale');
  status.text = '&lt;span class="tc-status"&gt;computing …&lt;/span&gt;';
}};
for (const m of status.document.all_models) {{
  if (!(m.css_classes ?? []).includes('{ACK}')) continue;
  const p = m.properties.value_throttled ?? m.properties.active ?? m.properties.value;
  if (p) p.change.connect(stale);
}}"""
#: Run in the page when the server sets the status line's flag.
FLAG_JS = "document.body.classList.toggle('tc-stale', cb_obj.tags[0] === 'stale');"
#: The DEM's energy balance residual over a tap (``stats["energy_residual"]``, of the floor's
#: work) above which the status line says so: about 1e-5 at the presets, 1e-3 and more where the
#: contacts reach the penalty region (``K1`` of order 1e2 N/m) and the step no longer resolves
#: them.
ENERGY_NOTE = 1e-3
#: Results that replace a stale plot.
RESULTS = (DemTap, Fig5Taps, ModelRun, MapOrbit, Diagram, ModelFailed, Problem, RunDone)


class StatusView(pn.viewable.Viewer):
    def __init__(self, session, **params):
        super().__init__(**params)
        # Panel's HTML model, not a Bokeh Div: the page sets a new text in place, where a Div
        # is rendered again and its root laid out (see ``plotting.LiveText``)
        self.div = HTML(name="run-status", css_classes=["run-status"], text="",
                        sizing_mode="stretch_width", tags=["fresh", 0], margin=(0, 10))
        self.div.js_on_change("tags", CustomJS(code=FLAG_JS))
        self.taps, self.done, self.started = 0, 0, None
        self.failed: list[str] = []
        self.energy = self.overlap = 0.0  # the DEM's worst tap this run
        session.outbox.listeners.append(self.on_event)
        session.state.param.watch(self._refused, "refused")

    def _refused(self, _event) -> None:
        self._say("not run: see the message above")
        self._flag("fresh", always=True)  # the page dimmed itself: the server did not

    @staticmethod
    def acknowledge(widget) -> None:
        """Dim the plots in the page as soon as ``widget`` is released there."""
        widget.css_classes = [*widget.css_classes, ACK]

    def bind(self, doc) -> None:
        """Listen to the marked controls in the page ``doc`` is drawn in."""
        doc.js_on_event("document_ready", CustomJS(args={"status": self.div}, code=ACK_JS))

    def on_event(self, event) -> None:
        match event:
            case Asked():
                self._flag("stale")
                self._say("computing …")
            case RunStarted(taps=taps):
                self.taps, self.done, self.started, self.failed = taps, 0, time.monotonic(), []
                self.energy = self.overlap = 0.0
                self._say("computing …")
            case Progress(text=text):
                self._say(f"computing {text} …")
            case DemTap() | Fig5Taps():
                self._balance(event)
                self.done += 1
                self._say(f"computing the DEM: tap {self.done} of {self.taps} …")
            case Diagram(filled=(k, n)) if k < n:
                self._say(f"computing the orbit diagram: {k} of {n} values …")
            case ModelFailed(kind=kind):
                self.failed.append(kind)
            case RunDone():
                took = "" if self.started is None else \
                    f" in {time.monotonic() - self.started:.1f} s"
                failed = f" ({', '.join(self.failed)} failed: see its panel)" if \
                    self.failed else ""
                self._say(f"done{took}{failed}{self._energy_note()}")
            case Problem():
                self._say("not run: see the message above")
        if isinstance(event, RESULTS):
            self._flag("fresh")

    def _balance(self, event) -> None:
        chunks = event.chunks.values() if isinstance(event, Fig5Taps) else [event.chunk]
        for c in chunks:
            self.energy = max(self.energy, c.stats.get("energy_residual", 0.0))
            self.overlap = max(self.overlap, c.stats.get("max_overlap", 0.0))

    def _energy_note(self) -> str:
        if not self.energy > ENERGY_NOTE:
            return ""
        return (f"; the DEM's energy balance misses by {100 * self.energy:.2g}% of the floor's "
                f"work in a tap (overlaps up to {self.overlap:.2g} d): its curves carry an "
                f"error of that order")

    def _flag(self, value: str, always=False) -> None:
        if always or self.div.tags[0] != value:
            self.div.tags = [value, self.div.tags[1] + 1]

    def _say(self, text: str) -> None:
        self.div.text = html_text(f'<span class="tc-status">{text}</span>')

    @property
    def text(self) -> str:
        return html.unescape(self.div.text)

    def __panel__(self):
        return pn.pane.Bokeh(self.div, sizing_mode="stretch_width")


class PanelMessage(pn.viewable.Viewer):
    """A panel's own message: why one of its models (``kinds``) could not finish this run."""

    def __init__(self, session, kinds, **params):
        super().__init__(**params)
        self.kinds = set(kinds)
        self.text = LiveText("", css_classes=["panel-problem"], margin=(0, 10))
        self.text.div.visible = False
        session.outbox.listeners.append(self.on_event)

    def on_event(self, event) -> None:
        match event:
            case RunStarted():
                self.text.object = ""
                self.text.div.visible = False
            case ModelFailed(kind=kind, text=text) if kind in self.kinds:
                shown = self.text.object
                self.text.object = f"{shown}\n\n**{text}**" if shown else f"**{text}**"
                self.text.div.visible = True

    def __panel__(self):
        return self.text.__panel__()
