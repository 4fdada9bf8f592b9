"""Classroom load: k concurrent sessions move a slider; time from release to first plot.

    python benchmarks/load_sessions.py [--driver client browser] [--k 1 5 10 30] [--rounds 5]

For each driver and k, one ``panel serve app/explorer.py`` on 127.0.0.1 (numba's cache warmed by
a throw-away session first) and k sessions, each on the Explore scene at the interactive preset
(N = 20, 10 taps: DEM, reduced model, hard ball, map, diagram).  A round: every session moves
its a/d slider one step (k releases within a few ms of each other, the worst case of a class
moving together), and each times, from just before its release, the seconds until its column
plot's source holds the new run's first tap.  The next round starts when every run has
finished.  Two drivers:

- ``client``: Bokeh's client API (``bokeh.client.ClientSession``), one websocket and one copy of
  the document per session, as a browser holds them but with no drawing: what a class sees when
  each student's browser has its own machine.  It sends what a page sends: ``DocumentReady``
  (Panel's onload, the first run) and the slider's ``value`` and ``value_throttled``.
- ``browser``: one chromium with k contexts, timed in the page.  The k renderers share the
  server's 2 cores, so this is pessimistic for a real classroom.

Prints p50 / p95 / max per driver and k; the server's own timing from its refresh to the first
tap drained to the views ("drn") and written to the socket ("sent", ``/tapcolumn-stats``); the
CPU seconds per round of the server and of the driver; and the load.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import threading
import time
import urllib.request
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from app.runs import SAMPLES_PER_TAP
from app.testing import (
    CHROMIUM,
    CHROMIUM_ARGS,
    cpu_seconds,
    free_port,
    start_server,
    stop_server,
    wait_for_http,
)

MODEL = "Bokeh.documents[0].get_model_by_name"
LINES = f"{MODEL}('column-lines')"
TAPS = 10
QUERY = f"?scene=Explore&taps={TAPS}"
#: Taps the column plot has drawn: its source counts them in ``tags`` where the samples are
#: decimated, else every tap is SAMPLES_PER_TAP samples (either code can be measured).
DRAWN = f"(s => s.tags.length ? s.tags[0] : s.data.t.length / {SAMPLES_PER_TAP})({LINES})"
DONE = f"() => window.Bokeh && Bokeh.documents.length > 0 && {LINES} && {DRAWN} >= {TAPS}"
#: Arms the page: the latency is taken when the plot first holds fewer taps than before (the
#: new run's first tap), checked on every change of the source (no polling, no timers).
ARM = f"""() => {{
  const s = {LINES};
  const old = {DRAWN};
  window._latency = null;
  window._check = () => {{
    const n = {DRAWN};
    if (window._latency === null && n > 0 && n < old)
      window._latency = (performance.now() - window._t0) / 1000;
  }};
  if (!window._hooked) {{
    window._hooked = true;
    const fire = () => window._check();
    s.change.connect(fire); s.streaming.connect(fire); s.properties.data.change.connect(fire);
    s.properties.tags.change.connect(fire);
  }}
  window._t0 = performance.now();
}}"""


def server_first_taps(root: str, rounds: int, key: str) -> list[float]:
    """The server's own timing of each session's last ``rounds`` runs (``/tapcolumn-stats``),
    from the refresh (the release's message handled) to the first tap handed to the views
    (``first_tap_s``) or written to the page's socket (``first_tap_sent_s``)."""
    with urllib.request.urlopen(root + "/tapcolumn-stats", timeout=60) as r:
        sessions = json.load(r)["sessions"]
    return [x for s in sessions if not s["closed"] for x in s[key][-rounds:]]


class Browser:
    """k browser contexts on one chromium, timed in the page."""

    name = "browser"

    def __init__(self, pw):
        self.browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)

    def open(self, url: str, k: int) -> list:
        pages = []
        for _ in range(k):
            context = self.browser.new_context(viewport={"width": 1300, "height": 900})
            page = context.new_page()
            page.goto(url + QUERY, timeout=120000)
            pages.append((context, page))
        for _, page in pages:
            page.wait_for_function(DONE, polling=200, timeout=300000)
        return pages

    def one_round(self, pages) -> list[float]:
        handles = []
        for _, page in pages:
            handle = page.locator(".slider-a_over_d .noUi-handle").first
            handle.focus()
            handles.append(handle)
        for (_, page), handle in zip(pages, handles):  # every release as close together as we can
            page.evaluate(ARM)
            handle.press("ArrowRight")
        out = []
        for _, page in pages:
            page.wait_for_function("() => window._latency !== null", polling=100, timeout=300000)
            out.append(page.evaluate("() => window._latency"))
        for _, page in pages:  # the runs finish before the next round
            page.wait_for_function(DONE, polling=200, timeout=300000)
        return out

    def close(self, pages) -> None:
        for context, _ in pages:
            context.close()

    def quit(self) -> None:
        self.browser.close()


class ClientPage:
    """One session through Bokeh's client API: its websocket on an IOLoop in a thread of its
    own.  It pulls the document once (to find the slider), then reads each patch the server
    sends without applying it (no model updates, no drawing): it counts the column plot's
    samples from the shapes of the arrays the patch carries."""

    def __init__(self, url: str):
        from tornado.ioloop import IOLoop

        self.url = url.replace("http://", "ws://") + "/ws"
        self.loop = IOLoop()
        self.ready, self.released = threading.Event(), threading.Event()
        self.hit, self.done = threading.Event(), threading.Event()
        self.error = None
        self.n, self.old, self.t0, self.latency = 0, None, None, None
        self.samples, self.taps = 0, None
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        import panel.models  # noqa: F401  (registers Panel's model types for the document)
        from bokeh.client import ClientSession
        from bokeh.document.events import MessageSentEvent
        from bokeh.events import DocumentReady
        from bokeh.models import Slider

        try:
            self.session = ClientSession(websocket_url=self.url, io_loop=self.loop,
                                         arguments={"scene": "Explore", "taps": str(TAPS)})
            self.session.pull()
            doc = self.doc = self.session.document
            self.lines_id = doc.get_model_by_name("column-lines").id
            self.slider = next(m for m in doc.models if isinstance(m, Slider)
                               and "slider-a_over_d" in m.css_classes)
            self.session._handle_patch = self._patched  # read, not applied
            # What BokehJS sends once the page is shown; Panel runs its onload (the first run).
            doc.callbacks.trigger_on_change(MessageSentEvent(doc, "bokeh_event", DocumentReady()))
            self.ready.set()
            self.session._loop_until_closed()  # Bokeh keeps the client's loop private
        except BaseException as exc:  # noqa: BLE001  (reported by the waiting thread)
            self.error = exc
            for ev in (self.ready, self.released, self.hit, self.done):
                ev.set()

    def _patched(self, message) -> None:
        for ev in message.content.get("events", ()):
            if not isinstance(ev.get("model"), dict) or ev["model"].get("id") != self.lines_id:
                continue
            if ev.get("attr") == "tags":  # the taps drawn (decimated samples)
                self.taps = ev["new"][0]
            elif ev["kind"] == "ColumnsStreamed":
                self.samples += samples(ev["data"])
            elif ev["kind"] == "ColumnDataChanged" or ev.get("attr") == "data":
                self.samples = samples(ev.get("data", ev.get("new")))
        self.n = self.taps if self.taps is not None else self.samples / SAMPLES_PER_TAP
        if self.old is not None and self.latency is None:
            if 0 < self.n < self.old:  # the new run's first tap
                self.latency = time.perf_counter() - self.t0
                self.hit.set()
        elif self.n >= TAPS:  # the first run, or a timed one, finished
            self.done.set()

    def press(self) -> None:
        """The slider's release, one step right, as a page sends it."""
        from bokeh.document.events import ModelChangedEvent

        def release():  # on the loop, as every change of the document: no event is missed
            self.hit.clear()
            self.done.clear()
            self.old, self.latency = self.n, None
            self.t0 = time.perf_counter()
            self.slider.value = value = round(self.slider.value + self.slider.step, 10)
            # value_throttled is read-only in Python; the page sends it as a model change
            self.doc.callbacks.trigger_on_change(
                ModelChangedEvent(self.doc, self.slider, "value_throttled", value))
            self.released.set()

        self.released.clear()
        self.loop.add_callback(release)

    def wait(self, event: threading.Event, timeout=300.0) -> None:
        if not event.wait(timeout) or self.error is not None:
            raise RuntimeError(f"client session failed or timed out: {self.error!r}")

    def close(self) -> None:
        self.loop.add_callback(self.session.close)
        self.thread.join(30)


def samples(rep) -> int:
    """The length of the ``t`` column in a serialized column-data dict (Bokeh's wire form)."""
    entries = rep["entries"] if rep.get("type") == "map" else rep.items()
    t = dict(entries)["t"]
    return t["shape"][0] if isinstance(t, dict) else len(t)


class Client:
    """k sessions through Bokeh's client API, no browser."""

    name = "client"

    def open(self, url: str, k: int) -> list:
        pages = []
        for _ in range(k):  # one at a time, as a class arriving
            pages.append(ClientPage(url))
            pages[-1].wait(pages[-1].ready)
        for page in pages:
            page.wait(page.done)
        return pages

    def one_round(self, pages) -> list[float]:
        for page in pages:
            page.press()
        for page in pages:
            page.wait(page.released)
            page.wait(page.hit)
        for page in pages:  # the runs finish before the next round
            page.wait(page.done)
        return [page.latency for page in pages]

    def close(self, pages) -> None:
        for page in pages:
            page.close()

    def quit(self) -> None:
        pass


def measure(driver, k: int, rounds: int) -> dict:
    port = free_port()
    proc = start_server(port, extra=["--plugins", "app.stats"])
    root = f"http://127.0.0.1:{port}"
    url = root + "/explorer"
    try:
        wait_for_http(url, proc)
        driver.close(driver.open(url, 1))  # numba cache and first-session imports
        pages = driver.open(url, k)
        latencies, t0 = [], time.perf_counter()
        cpu0, own0 = cpu_seconds(proc.pid), time.process_time()
        for _ in range(rounds):
            latencies += driver.one_round(pages)
        wall = time.perf_counter() - t0
        cpu, own = cpu_seconds(proc.pid) - cpu0, time.process_time() - own0
        drained = server_first_taps(root, rounds, "first_tap_s")
        sent = server_first_taps(root, rounds, "first_tap_sent_s")
        driver.close(pages)
    finally:
        stop_server(proc)
    percentiles = {f"{prefix}p{q}_s": float(np.percentile(xs, q))
                   for prefix, xs in (("", latencies), ("drained_", drained), ("sent_", sent))
                   for q in (50, 95)}
    return {"driver": driver.name, "k": k, "n": len(latencies), **percentiles,
            "max_s": max(latencies), "server_cpu_s_per_round": cpu / rounds, "driver_cpu_s_per_round": own / rounds,
            "wall_s_per_round": wall / rounds, "loadavg_1min": os.getloadavg()[0],
            "latencies_s": latencies}


def measure_all(driver, ks, rounds, rows: list, save) -> None:
    for k in ks:
        rows.append(r := measure(driver, k, rounds))
        save(rows)  # a later failure loses nothing measured
        print(f"{driver.name} k={k}: p50 {r['p50_s']:.3f} s, p95 {r['p95_s']:.3f} s",
              file=sys.stderr, flush=True)


def run(names, ks, rounds, save=lambda rows: None) -> list[dict]:
    rows = []
    for name in names:
        if name == "browser":
            from playwright.sync_api import sync_playwright

            with sync_playwright() as pw:
                driver = Browser(pw)
                try:
                    measure_all(driver, ks, rounds, rows, save)
                finally:
                    driver.quit()
        else:
            measure_all(Client(), ks, rounds, rows, save)
    return rows


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--driver", nargs="+", choices=["client", "browser"],
                    default=["client", "browser"])
    ap.add_argument("--k", type=int, nargs="+", default=[1, 5, 10, 30])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    if min(args.k) < 1 or args.rounds < 1:
        ap.error("--k and --rounds must be at least 1")
    save = (lambda rows: args.json.write_text(json.dumps(rows, indent=2))) if args.json else \
        (lambda rows: None)
    rows = run(args.driver, args.k, args.rounds, save)
    print(f"{'driver':>8}{'k':>4}{'n':>5}{'p50 s':>9}{'p95 s':>9}{'max s':>9}{'drn p95':>9}"
          f"{'sent p50':>9}{'sent p95':>9}{'srv cpu/rnd':>13}{'drv cpu/rnd':>13}{'wall/rnd':>10}"
          f"{'load1':>7}")
    for r in rows:
        print(f"{r['driver']:>8}{r['k']:>4}{r['n']:>5}{r['p50_s']:>9.3f}{r['p95_s']:>9.3f}"
              f"{r['max_s']:>9.3f}{r['drained_p95_s']:>9.3f}{r['sent_p50_s']:>9.3f}"
              f"{r['sent_p95_s']:>9.3f}"
              f"{r['server_cpu_s_per_round']:>13.2f}{r['driver_cpu_s_per_round']:>13.2f}"
              f"{r['wall_s_per_round']:>10.2f}{r['loadavg_1min']:>7.2f}")
    print("target: p95 < 3 s at k = 10 in the browser (interactive preset, Explore scene)")
    return rows


if __name__ == "__main__":
    main()
