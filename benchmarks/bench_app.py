"""Explorer timings measured in a real browser (Debian's chromium through Playwright).

    python benchmarks/bench_app.py [--repeats 5] [--json out.json]

1. First render after the server starts (numba's cache warm: one throw-away server first):
   server launch -> HTTP up, and page request -> first canvas -> first DEM tap in the plot.
2. Slider release -> first new tap drawn (Explore scene, interactive preset): a keyboard step on
   the a/d slider, timed in the page from just before the key press until the column plot holds
   the new run's first tap.
3. Map panels update: a keyboard step on a/d in the period-doubling scene, until both the orbit
   source and the bifurcation marker have changed.
Prints a table and, with --json, writes the numbers.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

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
    arm = f"() => {{ window._old = {MODEL}('column-lines').data.t.length }}"
    done = f"""() => {{ const s = {MODEL}('column-lines');
               return s.data.t.length > 0 && s.data.t.length < window._old }}"""
    out = []
    for _ in range(repeats):
        n = 10 * SAMPLES_PER_TAP
        page.wait_for_function(f"() => {MODEL}('column-lines').data.t.length >= {n}",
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
        page.wait_for_function(f"() => {READY} && {MODEL}('map-orbit').data.v.length > 0",
                               timeout=30000)
        maps = map_update(page, repeats)
        browser.close()
    finally:
        stop_server(proc)
    return {"slider_to_first_tap_s": tap, "map_update_s": maps}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright
    with sync_playwright() as pw:
        first_render(pw, 1)  # warms numba's cache; not reported
        results = {**first_render(pw, max(1, args.repeats // 2)), **interactive(pw, args.repeats)}
    targets = {"first_canvas_s": 3.0, "slider_to_first_tap_s": 0.5, "map_update_s": 0.2}
    print(f"{'measure':<24}{'n':>3}{'median':>9}{'min':>9}{'max':>9}{'target':>9}")
    for name, xs in results.items():
        target = f"{targets[name]:.2f}" if name in targets else "-"
        print(f"{name:<24}{len(xs):>3}{statistics.median(xs):>9.3f}{min(xs):>9.3f}"
              f"{max(xs):>9.3f}{target:>9}")
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))
    return results


if __name__ == "__main__":
    main()
