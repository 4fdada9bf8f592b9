"""Explorer timings measured in a real browser (Debian's chromium through Playwright).

    python benchmarks/bench_app.py [--repeats 5] [--json out.json]

1. First render after the server starts (numba's cache warm: one throw-away server first):
   server launch -> HTTP up, and page request -> first canvas -> first DEM tap in the plot.
2. Slider release -> first new tap drawn (Explore scene, interactive preset): a keyboard step on
   the a/d slider, timed in the page from just before the key press until the column plot holds
   the new run's first tap.
3. Map panels update: a keyboard step on a/d in the period-doubling scene, until both the orbit
   source and the bifurcation marker have changed.
4. What a 10-tap Explore run sends the page: a keyboard step on a/d, and from just before it until
   the run has drawn its taps and the page has been quiet for a second, the numbers in every
   array the server's messages carry (all columns of all data sources, in JSON or binary
   buffers), the bytes received on the websocket, and the page's long tasks (main-thread tasks
   over 50 ms, Chromium's PerformanceObserver) summed.
5. First figure: the explorer's first painted canvas, against a bare Panel page with one Bokeh
   figure (``benchmarks/bare_page.py``) served by the same server, each in a fresh browser
   context (cold cache), alternately; seconds from navigation start.
Prints a table and, with --json, writes the numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from app.runs import SAMPLES_PER_TAP
from app.testing import (
    CHROMIUM,
    CHROMIUM_ARGS,
    free_port,
    start_server,
    stop_server,
    wait_for_http,
)

MODEL = "Bokeh.documents[0].get_model_by_name"
READY = "window.Bokeh && Bokeh.documents.length > 0"
FIRST_TAP = f"() => {READY} && {MODEL}('column-lines') && {MODEL}('column-lines').data.t.length > 0"
#: Taps the column plot has drawn: its source counts them in ``tags`` where the samples are
#: decimated, else every tap is SAMPLES_PER_TAP samples (either code can be measured).
TAPS_DRAWN = f"""(() => {{ const s = {MODEL}('column-lines');
  return s.tags.length ? s.tags[0] : s.data.t.length / {SAMPLES_PER_TAP} }})()"""
#: The first canvas painted anywhere in the page (into the shadow roots).
CANVAS = """() => { const walk = n => { for (const c of n.children || []) {
    if (c.tagName === 'CANVAS' && c.width > 0) return true;
    if ((c.shadowRoot && walk(c.shadowRoot)) || walk(c)) return true; } return false; };
  return walk(document.documentElement) }"""
LONG_TASKS = """() => { window._long = []; new PerformanceObserver(l => { for (const e of
  l.getEntries()) window._long.push([e.startTime, e.duration]) }).observe({type: 'longtask'}) }"""


def press_and_time(page, key_target: str, arm_js: str, done_js: str) -> float:
    """Seconds from just before a key press on ``key_target``'s handle until ``done_js``."""
    page.evaluate(arm_js)
    handle = page.locator(f"{key_target} .noUi-handle").first
    handle.focus()
    page.evaluate("() => { window._t0 = performance.now(); window._t1 = null }")
    handle.press("ArrowRight")
    # timed in the page, at the first animation frame that sees it done (not after the
    # round trips back to this script)
    page.wait_for_function(f"""() => {{ if (window._t1 === null && ({done_js})())
                                           window._t1 = performance.now();
                                       return window._t1 !== null }}""",
                           polling="raf", timeout=30000)
    return page.evaluate("() => (window._t1 - window._t0) / 1000")


def first_render(pw, repeats: int) -> dict:
    rows = {"server_up_s": [], "first_canvas_s": [], "first_tap_s": []}
    for _ in range(repeats):
        port = free_port()
        t0 = time.perf_counter()
        proc = start_server(port)
        url = f"http://127.0.0.1:{port}/explorer"
        try:
            wait_for_http(url, proc)
            rows["server_up_s"].append(time.perf_counter() - t0)
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            t1 = time.perf_counter()
            page.goto(url)
            page.wait_for_selector("canvas", timeout=30000)
            rows["first_canvas_s"].append(time.perf_counter() - t1)
            page.wait_for_function(FIRST_TAP, polling="raf", timeout=30000)
            rows["first_tap_s"].append(time.perf_counter() - t1)
            browser.close()
        finally:
            stop_server(proc)
    return rows


def slider_to_tap(page, repeats: int) -> list[float]:
    arm = f"() => {{ window._old = {TAPS_DRAWN} }}"
    done = f"() => {{ const n = {TAPS_DRAWN}; return n > 0 && n < window._old }}"
    out = []
    for _ in range(repeats):
        page.wait_for_function(f"() => {TAPS_DRAWN} >= 10",
                               timeout=60000)  # the previous run (10 taps) has finished
        time.sleep(0.5)
        out.append(press_and_time(page, ".slider-a_over_d", arm, done))
    return out


def map_update(page, repeats: int) -> list[float]:
    arm = f"""() => {{ window._orbit = {MODEL}('map-orbit').data;
              window._marker = {MODEL}('bif-marker').location }}"""
    done = f"""() => {MODEL}('map-orbit').data !== window._orbit &&
               {MODEL}('bif-marker').location !== window._marker"""
    out = []
    for _ in range(repeats):
        out.append(press_and_time(page, ".slider-a_over_d", arm, done))
        time.sleep(0.3)
    return out


def interactive(pw, repeats: int) -> dict:
    port = free_port()
    proc = start_server(port)
    base = f"http://127.0.0.1:{port}/explorer"
    try:
        wait_for_http(base, proc)
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        page.goto(base + "?scene=Explore")
        page.wait_for_function(FIRST_TAP, polling="raf", timeout=30000)
        tap = slider_to_tap(page, repeats)
        page.goto(base + "?scene=Period-doubling+route")
        page.wait_for_function(f"() => {READY} && {MODEL}('map-orbit') && "
                               f"{MODEL}('map-orbit').data.v.length > 0",
                               timeout=30000)
        maps = map_update(page, repeats)
        browser.close()
    finally:
        stop_server(proc)
    return {"slider_to_first_tap_s": tap, "map_update_s": maps}


def numbers_in(message) -> int:
    """The numbers in the arrays of one message's JSON content (``ndarray`` references to
    binary buffers count their shape; plain lists of numbers their length)."""
    if isinstance(message, dict):
        if message.get("type") == "ndarray":
            return int(np.prod(message.get("shape") or [0]))
        return sum(numbers_in(v) for v in message.values())
    if isinstance(message, list):
        if message and all(isinstance(x, int | float) and not isinstance(x, bool)
                           for x in message):
            return len(message)
        return sum(numbers_in(v) for v in message)
    return 0


def watch_socket(page) -> dict:
    """Counts what the page receives on its websocket (from now on; ``reset`` zeroes)."""
    seen = {"numbers": 0, "bytes": 0, "messages": 0}

    def frame(payload):
        seen["bytes"] += len(payload)
        if isinstance(payload, str) and payload.startswith("{") and '"events"' in payload:
            seen["messages"] += 1
            seen["numbers"] += numbers_in(json.loads(payload))

    page.on("websocket", lambda ws: ws.on("framereceived", frame))
    return seen


def run_traffic(pw, repeats: int) -> dict:
    port = free_port()
    proc = start_server(port)
    base = f"http://127.0.0.1:{port}/explorer"
    rows = {"numbers_per_run": [], "kbytes_per_run": [], "messages_per_run": [],
            "long_task_s_per_run": [], "run_wall_s": []}
    try:
        wait_for_http(base, proc)
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        page = browser.new_page(viewport={"width": 1400, "height": 1000})
        seen = watch_socket(page)
        page.goto(base + "?scene=Explore&taps=10")
        page.wait_for_function(f"() => {READY} && {MODEL}('column-lines') && "
                               f"{TAPS_DRAWN} >= 10", timeout=120000)
        page.evaluate(LONG_TASKS)
        for _ in range(repeats):
            time.sleep(1.0)
            seen.update(numbers=0, bytes=0, messages=0)
            page.evaluate(f"() => {{ window._long = []; window._old = {TAPS_DRAWN} }}")
            handle = page.locator(".slider-a_over_d .noUi-handle").first
            handle.focus()
            t0 = time.perf_counter()
            handle.press("ArrowRight")
            page.wait_for_function(f"() => {TAPS_DRAWN} < window._old", timeout=60000)
            page.wait_for_function(f"() => {TAPS_DRAWN} >= 10", timeout=120000)
            rows["run_wall_s"].append(time.perf_counter() - t0)
            quiet = seen["bytes"]
            while True:  # the run's last messages (the light models, the map) have arrived
                time.sleep(1.0)
                if seen["bytes"] == quiet:
                    break
                quiet = seen["bytes"]
            rows["numbers_per_run"].append(seen["numbers"])
            rows["kbytes_per_run"].append(seen["bytes"] / 1024)
            rows["messages_per_run"].append(seen["messages"])
            rows["long_task_s_per_run"].append(
                page.evaluate("() => window._long.reduce((s, e) => s + e[1], 0)") / 1000)
        browser.close()
    finally:
        stop_server(proc)
    return rows


def first_figure(pw, repeats: int) -> dict:
    port = free_port()
    cmd = [sys.executable, "-m", "panel", "serve", "app/explorer.py", "benchmarks/bare_page.py",
           "--port", str(port), "--address", "127.0.0.1", "--allow-websocket-origin",
           f"127.0.0.1:{port}", "--check-unused-sessions", "1000",
           "--unused-session-lifetime", "5000"]
    proc = start_server(port, cmd=cmd)
    root = f"http://127.0.0.1:{port}"
    rows = {"bare_first_figure_s": [], "explorer_first_figure_s": []}
    try:
        wait_for_http(root + "/explorer", proc)
        wait_for_http(root + "/bare_page", proc)
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        for i in range(2 * repeats + 2):  # the first of each warms the server: not reported
            name = ("bare_page", "explorer")[i % 2]
            context = browser.new_context(viewport={"width": 1400, "height": 1000})
            page = context.new_page()
            page.goto(f"{root}/{name}", wait_until="commit")
            page.wait_for_function(CANVAS, polling="raf", timeout=120000)
            took = page.evaluate("() => performance.now()") / 1000
            if i >= 2:
                rows[f"{name.removesuffix('_page')}_first_figure_s"].append(took)
            context.close()
        browser.close()
    finally:
        stop_server(proc)
    return rows


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", type=Path)
    ap.add_argument("--only", nargs="+", choices=["render", "interactive", "traffic", "figure"],
                    default=["render", "interactive", "traffic", "figure"])
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright
    results = {}
    with sync_playwright() as pw:
        first_render(pw, 1)  # warms numba's cache; not reported
        if "render" in args.only:
            results.update(first_render(pw, max(1, args.repeats // 2)))
        if "interactive" in args.only:
            results.update(interactive(pw, args.repeats))
        if "traffic" in args.only:
            results.update(run_traffic(pw, args.repeats))
        if "figure" in args.only:
            results.update(first_figure(pw, args.repeats))
    if "figure" in args.only:
        results["explorer_over_bare"] = [statistics.median(results["explorer_first_figure_s"])
                                         / statistics.median(results["bare_first_figure_s"])]
    targets = {"first_canvas_s": 3.0, "slider_to_first_tap_s": 0.5, "map_update_s": 0.2,
               "explorer_over_bare": 1.5}
    print(f"{'measure':<24}{'n':>3}{'median':>11}{'min':>11}{'max':>11}{'target':>9}")
    for name, xs in results.items():
        target = f"{targets[name]:.2f}" if name in targets else "-"
        print(f"{name:<24}{len(xs):>3}{statistics.median(xs):>11.3f}{min(xs):>11.3f}"
              f"{max(xs):>11.3f}{target:>9}")
    print(f"load average {os.getloadavg()}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return results


if __name__ == "__main__":
    main()
