"""Leaks: open and close 100 sessions; the server's memory, threads and leftover work after.

    python benchmarks/leak_sessions.py [--sessions 100] [--batch 10] [--json out.json]

One ``panel serve app/explorer.py --plugins app.stats`` on 127.0.0.1 (the plugin adds the
``/tapcolumn-stats`` route).  Warm-up: 2 batches opened and closed (imports, numba's cache,
Bokeh's first documents), then the baseline.  Then ``--sessions`` sessions in batches of
``--batch`` browser contexts: each loads the Fig. 1 scene with a long run (200 taps), waits for
its first tap and is closed mid-run.  After each batch, once the server has reaped the batch's
sessions: the server's RSS and thread count (psutil), and from the stats route the
session states still in memory, jobs still running and compute slots held; at the end the
server's CPU seconds over 3 s of quiet.  RSS is read as it is and after ``malloc_trim`` (the
stats route's ``?trim=1``): glibc keeps freed heap, so the untrimmed figure swings by hundreds of
MB between batches without any object surviving.  Margins (README): trimmed RSS within 64 MB of
the baseline, no
state, job or slot left, threads other than the (bounded, idle) job pool back to the baseline,
under 0.3 s of CPU in the 3 quiet seconds.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import urllib.request
from pathlib import Path

import psutil

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # run from a checkout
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
FIRST_TAP = (f"() => window.Bokeh && Bokeh.documents.length > 0 && {MODEL}('column-lines') && "
             f"{MODEL}('column-lines').data.t.length > 0")
RSS_MARGIN_MB = 64
JOB_THREADS = 64  # app.workers.JOB_THREADS: the pool's threads idle between runs, bounded


def proc_status(pid: int) -> dict:
    proc = psutil.Process(pid)
    return {"rss_mb": proc.memory_info().rss / 2**20, "threads": proc.num_threads()}


def stats(root: str, types: bool = False, trim: bool = False) -> dict:
    query = "&".join(k + "=1" for k, on in (("types", types), ("trim", trim)) if on)
    with urllib.request.urlopen(f"{root}/tapcolumn-stats?{query}", timeout=120) as r:
        return json.load(r)


def grown_types(before: dict, after: dict, top: int = 12) -> list[tuple[str, int]]:
    """The object types whose live count grew most (the stats route's ``top_types``)."""
    b, a = dict(before["top_types"]), dict(after["top_types"])
    return sorted(((k, a[k] - b.get(k, 0)) for k in a), key=lambda kv: -kv[1])[:top]


def reaped(root: str, timeout=120.0) -> dict:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        s = stats(root)  # Bokeh drops a session before its destroy hook stops the state's run
        if s["bokeh_sessions"] == 0 and s["states_alive"] == 0 and s["jobs_active"] == 0:
            return s
        time.sleep(0.5)
    raise RuntimeError(f"sessions not reaped within {timeout} s: {s}")


def batch(browser, url: str, n: int, first_n: int) -> None:
    contexts = []
    for i in range(n):
        context = browser.new_context(viewport={"width": 1200, "height": 800})
        page = context.new_page()
        page.goto(f"{url}?scene=Fig.+1&taps=200&N={10 + (first_n + i) % 30}", timeout=300000)
        contexts.append((context, page))
    for _, page in contexts:
        page.wait_for_function(FIRST_TAP, polling=200, timeout=300000)
    for context, _ in contexts:
        context.close()


def row(label: str, opened: int, pid: int, s: dict, root: str) -> dict:
    """The server after a batch: RSS as it is, then after ``malloc_trim`` (the freed heap the
    allocator kept is not a leak; live memory is what must come back)."""
    out = {"phase": label, "opened": opened, **proc_status(pid)}
    stats(root, trim=True)
    out["rss_trimmed_mb"] = proc_status(pid)["rss_mb"]
    return {**out, **{k: s[k] for k in ("states_alive", "jobs_active", "slots_busy",
                                        "slots_waiting", "job_threads", "session_callbacks")}}


def main(argv=None) -> list[dict]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sessions", type=int, default=100)
    ap.add_argument("--batch", type=int, default=10)
    ap.add_argument("--json", type=Path)
    args = ap.parse_args(argv)
    from playwright.sync_api import sync_playwright

    port = free_port()
    proc = start_server(port, extra=["--plugins", "app.stats"])
    root = f"http://127.0.0.1:{port}"
    rows = []
    try:
        wait_for_http(root + "/tapcolumn-stats", proc)
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            for w in range(2):
                batch(browser, root + "/explorer", args.batch, -args.batch * (w + 1))
            rows.append(row("baseline (after warm-up)", 0, proc.pid, reaped(root), root))
            types0 = stats(root, types=True)
            print(rows[-1], file=sys.stderr, flush=True)  # each row as it comes (long run)
            opened = 0
            while opened < args.sessions:
                n = min(args.batch, args.sessions - opened)
                batch(browser, root + "/explorer", n, opened)
                opened += n
                rows.append(row("after batch", opened, proc.pid, reaped(root), root))
                print(rows[-1], file=sys.stderr, flush=True)
            browser.close()
        types1 = stats(root, types=True)
        cpu0 = cpu_seconds(proc.pid)
        time.sleep(3.0)
        quiet_cpu = cpu_seconds(proc.pid) - cpu0
    finally:
        stop_server(proc)
    cols = ["phase", "opened", "rss_mb", "rss_trimmed_mb", "threads", "job_threads", "states_alive", "jobs_active",
            "slots_busy", "slots_waiting", "session_callbacks"]
    print("  ".join(f"{c:>12}" if c != "phase" else f"{c:<26}" for c in cols))
    for r in rows:
        print("  ".join(f"{r[c]:<26}" if c == "phase" else
                        f"{r[c]:>12.1f}" if isinstance(r[c], float) else f"{r[c]:>12}"
                        for c in cols))
    base, last = rows[0], rows[-1]
    growth = last["rss_trimmed_mb"] - base["rss_trimmed_mb"]
    print(f"RSS (trimmed) growth over {last['opened']} sessions: {growth:+.1f} MB (margin "
          f"{RSS_MARGIN_MB} MB; untrimmed {last['rss_mb'] - base['rss_mb']:+.1f} MB);"
          f" threads {base['threads']} -> {last['threads']}; server CPU in 3 s of quiet after: "
          f"{quiet_cpu:.2f} s")
    ok = (growth <= RSS_MARGIN_MB and last["states_alive"] == 0 and last["jobs_active"] == 0
          and last["slots_busy"] == 0 and last["job_threads"] <= JOB_THREADS
          and last["threads"] - last["job_threads"] == base["threads"] - base["job_threads"]
          and quiet_cpu < 0.3)
    print("within the documented margins" if ok else "OUTSIDE the documented margins")
    print("live objects that grew most:", ", ".join(f"{k} {n:+d}"
                                                   for k, n in grown_types(types0, types1)))
    if args.json:
        args.json.write_text(json.dumps({"rows": rows, "quiet_cpu_s": quiet_cpu,
                                         "rss_growth_mb": growth, "ok": ok}, indent=2))
    return rows


if __name__ == "__main__":
    main()
