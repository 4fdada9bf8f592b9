"""The explorer's first page on a fresh machine, with and without ``tapcore compile`` first.

    python benchmarks/bench_first_page.py [--query "scene=Explore&N=4"] [--repeats 1]

Each case starts from an empty numba cache (a new ``NUMBA_CACHE_DIR``). "cold": serve the app and
open one page. "after tapcore compile": run ``tapcore compile`` into that cache first (its wall
time is printed), then the same. Seconds from the page request until the status line reads
"done" (every panel drawn), in Debian's chromium. The machine should be otherwise idle.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from app.testing import CHROMIUM, CHROMIUM_ARGS, free_port, start_server, stop_server, wait_for_http

MODEL = "Bokeh.documents[0].get_model_by_name"
DONE = (f"() => window.Bokeh && Bokeh.documents.length > 0 && {MODEL}('run-status') && "
        f"/done/.test({MODEL}('run-status').text)")


def first_page(browser, query: str) -> float:
    """Seconds from the request of one page until its run is done (a fresh server)."""
    port = free_port()
    proc = start_server(port)
    try:
        wait_for_http(f"http://127.0.0.1:{port}/", proc, timeout=120)
        page = browser.new_context().new_page()
        t0 = time.perf_counter()
        page.goto(f"http://127.0.0.1:{port}/explorer?{query}", timeout=600_000)
        page.wait_for_function(DONE, timeout=900_000, polling=200)
        took = time.perf_counter() - t0
        page.context.close()
        return took
    finally:
        stop_server(proc)


def compile_into_cache() -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "tapcore.cli", "compile"], cwd=ROOT, check=True,
                   capture_output=True)
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--query", default="scene=Explore", help="the page's URL query")
    ap.add_argument("--repeats", type=int, default=1)
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    rows = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        for _ in range(args.repeats):
            for case in ("cold", "after tapcore compile"):
                with tempfile.TemporaryDirectory() as cache:
                    os.environ["NUMBA_CACHE_DIR"] = cache
                    before = compile_into_cache() if case != "cold" else 0.0
                    rows.append((case, before, first_page(browser, args.query)))
        browser.close()
    print(f"first page, ?{args.query}, empty numba cache at each start")
    print(f"{'case':<24}{'tapcore compile (s)':>21}{'page to done (s)':>18}")
    for case, before, page in rows:
        print(f"{case:<24}{before:>21.1f}{page:>18.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
