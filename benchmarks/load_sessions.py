"""Classroom load: k concurrent browser sessions move a slider; time from release to first plot.

    python benchmarks/load_sessions.py [--k 1 5 10 30] [--rounds 5] [--json out.json]

For each k, one ``panel serve app/explorer.py`` on 127.0.0.1 (numba's cache warmed by a
throw-away page first) and one chromium with k browser contexts, each on the Explore scene at
the interactive preset (N = 20, 10 taps: DEM, reduced model, hard ball, map, diagram).  A round:
every session presses ArrowRight on its a/d slider (k releases within a few ms of each other,
the worst case of a class moving together), then each page reports, timed in the page, the
seconds from just before its key press until its column plot holds the new run's first tap.
The next round starts when every run has finished.  Prints p50 / p95 / max per k, the server's
CPU seconds per round, and the load average (the browser shares the 2 cores with the server, so
the figures are pessimistic for a real classroom, where each student's browser has its own).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import urllib.request
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
sys.path.insert(0, str(ROOT))
from conftest import CHROMIUM, CHROMIUM_ARGS, free_port, start_server, stop_server, wait_for_http

from app.state import SAMPLES_PER_TAP

MODEL = "Bokeh.documents[0].get_model_by_name"
LINES = f"{MODEL}('column-lines')"
TAPS = 10
QUERY = f"?scene=Explore&taps={TAPS}"
DONE = f"() => window.Bokeh && Bokeh.documents.length > 0 && {LINES} && " \
       f"{LINES}.data.t.length >= {TAPS * SAMPLES_PER_TAP}"
#: Arms the page: the latency is taken when the source first holds fewer samples than before
#: (the new run's first tap), checked on every change of the source (no polling, no timers).
ARM = f"""() => {{
  const s = {LINES};
  const old = s.data.t.length;
  window._latency = null;
  window._check = () => {{
    const n = s.data.t.length;
    if (window._latency === null && n > 0 && n < old)
      window._latency = (performance.now() - window._t0) / 1000;
  }};
  if (!window._hooked) {{
    window._hooked = true;
    const fire = () => window._check();
    s.change.connect(fire); s.streaming.connect(fire); s.properties.data.change.connect(fire);
  }}
  window._t0 = performance.now();
}}"""


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def server_first_taps(root: str, rounds: int) -> list[float]:
    """The server's own timing of each session's last ``rounds`` runs: from the refresh (the
    release's message handled) to the first tap handed to the views (``/tapcolumn-stats``)."""
    with urllib.request.urlopen(root + "/tapcolumn-stats", timeout=60) as r:
        sessions = json.load(r)["sessions"]
    return [x for s in sessions if not s["closed"] for x in s["first_tap_s"][-rounds:]]


def open_sessions(browser, url: str, k: int):
    pages = []
    for _ in range(k):
        context = browser.new_context(viewport={"width": 1300, "height": 900})
        page = context.new_page()
        page.goto(url + QUERY, timeout=120000)
        pages.append((context, page))
    for _, page in pages:
        page.wait_for_function(DONE, polling=200, timeout=300000)
    return pages


def one_round(pages) -> list[float]:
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


def measure(pw, k: int, rounds: int) -> dict:
    port = free_port()
    proc = start_server(port, extra=["--plugins", "app.server"])
    url = f"http://127.0.0.1:{port}/explorer"
    browser = None
    try:
        wait_for_http(url, proc)
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        warm = open_sessions(browser, url, 1)  # numba cache and first-session imports
        warm[0][0].close()
        pages = open_sessions(browser, url, k)
        latencies, cpu0, t0 = [], cpu_seconds(proc.pid), time.perf_counter()
        for _ in range(rounds):
            latencies += one_round(pages)
        wall = time.perf_counter() - t0
        cpu = cpu_seconds(proc.pid) - cpu0
        server_side = server_first_taps(f"http://127.0.0.1:{port}", rounds)
        for context, _ in pages:
            context.close()
    finally:
        if browser is not None:
            browser.close()
        stop_server(proc)
    xs, ss = np.array(latencies), np.array(server_side)
    return {"server_p50_s": float(np.percentile(ss, 50)),
            "server_p95_s": float(np.percentile(ss, 95)), "k": k, "n": len(xs), "p50_s": float(np.percentile(xs, 50)),
            "p95_s": float(np.percentile(xs, 95)), "max_s": float(xs.max()),
            "server_cpu_s_per_round": cpu / rounds, "wall_s_per_round": wall / rounds,
            "loadavg_1min": os.getloadavg()[0], "latencies_s": latencies}


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--k", type=int, nargs="+", default=[1, 5, 10, 30])
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    rows = []
    with sync_playwright() as pw:
        for k in args.k:
            rows.append(measure(pw, k, args.rounds))
            r = rows[-1]
            print(f"k={k}: p50 {r['p50_s']:.3f} s, p95 {r['p95_s']:.3f} s", file=sys.stderr)
    print(f"{'k':>4}{'n':>5}{'p50 s':>9}{'p95 s':>9}{'max s':>9}{'srv p50':>9}{'srv p95':>9}"
          f"{'srv cpu/rnd':>13}{'wall/rnd':>10}{'load1':>7}")
    for r in rows:
        print(f"{r['k']:>4}{r['n']:>5}{r['p50_s']:>9.3f}{r['p95_s']:>9.3f}{r['max_s']:>9.3f}"
              f"{r['server_p50_s']:>9.3f}{r['server_p95_s']:>9.3f}"
              f"{r['server_cpu_s_per_round']:>13.2f}{r['wall_s_per_round']:>10.2f}"
              f"{r['loadavg_1min']:>7.2f}")
    print("target: p95 < 2 s at k = 10 (interactive preset, Explore scene)")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=2))
    return rows


if __name__ == "__main__":
    main()
