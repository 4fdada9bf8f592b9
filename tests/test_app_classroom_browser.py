"""The served explorer under a classroom's load and against bad input, in a browser (Debian's
chromium): sessions are isolated, bad URLs show a message and leave the server serving, a
spammed slider computes a few runs and ends at its last value, closed sessions leave no state,
job or CPU behind, the page holds no file widget and no route serves the server's files."""

from __future__ import annotations

import json
import re
import time
import urllib.error
import urllib.request
from pathlib import Path

import pytest

from app.testing import cpu_seconds, free_port, start_server, stop_server, wait_for, wait_for_http
from app.workers import JOB_THREADS

ROOT = Path(__file__).resolve().parents[1]
MODEL = "Bokeh.documents[0].get_model_by_name"
READY = "window.Bokeh && Bokeh.documents.length > 0"
FIRST_TAP = (f"() => {READY} && {MODEL}('column-lines') && "
             f"{MODEL}('column-lines').data.t.length > 0")


# -- the served app --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def classroom_server():
    """``panel serve`` with the stats route; yields (explorer URL, root URL, process)."""
    port = free_port()
    proc = start_server(port, extra=["--plugins", "app.stats"])
    root = f"http://127.0.0.1:{port}"
    try:
        wait_for_http(root + "/tapcolumn-stats", proc)
        yield root + "/explorer", root, proc
    finally:
        log = stop_server(proc)
        # Bokeh logs tracebacks of its own for messages in flight when a tab closes; ours not
        ours = re.findall(r'File "[^"]*/(?:app|tapcore)/[^"]*"', log)
        assert ours == [], log[-3000:]


def get_stats(root: str) -> dict:
    with urllib.request.urlopen(root + "/tapcolumn-stats", timeout=60) as r:
        return json.load(r)


def open_page(browser, url: str):
    context = browser.new_context(viewport={"width": 1300, "height": 900})
    page = context.new_page()
    page.goto(url, timeout=120000)  # the machine is shared: generous timeouts
    return context, page


def wait_first_tap(page):
    page.wait_for_function(FIRST_TAP, polling=100, timeout=120000)


def press(page, slider: str, key="ArrowRight", times=1):
    handle = page.locator(f".slider-{slider} .noUi-handle").first
    handle.focus()
    for _ in range(times):
        handle.press(key)


def burst(page, slider: str, times: int):
    """``times`` keyboard steps on ``slider`` dispatched in one go inside the page (each is a
    release: Bokeh sends ``value_throttled``), independent of how loaded the machine is."""
    page.locator(f".slider-{slider} .noUi-handle").first.evaluate(
        """(h, n) => { for (let i = 0; i < n; i++) h.dispatchEvent(new KeyboardEvent(
             "keydown", {key: "ArrowRight", keyCode: 39, which: 39, bubbles: true})) }""", times)


def column_data(page) -> dict:
    return page.evaluate(f"""() => {{ const d = {MODEL}('column-lines').data;
        return {{n: Object.keys(d).filter(k => /^y\\d+$/.test(k)).length,
                 len: d.t.length, y0max: Math.max(...d.y0)}} }}""")


#: The text of an element, into its shadow roots (Bokeh renders widgets inside them).
DEEP_TEXT = """e => { const walk = n => (n.shadowRoot ? walk(n.shadowRoot) : "") +
    [...n.childNodes].map(c => c.nodeType === 3 ? c.textContent :
                          c.nodeName === "STYLE" ? "" : walk(c)).join("");
    return walk(e) }"""


def message_text(page) -> str:
    alert = page.locator(".app-message")
    alert.wait_for(state="visible", timeout=60000)
    return alert.evaluate(DEEP_TEXT)


def slider_value(page, label: str) -> float:
    return page.evaluate(f"""() => [...Bokeh.documents[0].all_models].find(
        m => m.type === "Slider" && m.title === "{label}").value""")


def settled(page, taps: int):
    """Wait until the column plot has drawn ``taps`` taps (the run finished)."""
    page.wait_for_function(f"() => {MODEL}('column-lines').tags[0] >= {taps}",
                           polling=100, timeout=120000)


def quiet(page, for_s=1.0):
    """Wait until the page's document has not changed for ``for_s`` seconds, then record
    every later change of it in ``window._changes`` (model type and attribute)."""
    page.evaluate("""() => { window._changes = []; window._last = performance.now();
        Bokeh.documents[0].on_change(e => { window._last = performance.now();
            window._changes.push(`${e.model?.type}.${e.attr ?? e.kind ?? ""}`) }) }""")
    page.wait_for_function(f"() => performance.now() - window._last > {for_s * 1000}",
                           polling=100, timeout=60000)
    page.evaluate("() => { window._changes = [] }")


@pytest.mark.browser
def test_concurrent_sessions_keep_their_own_parameters_and_data(classroom_server, browser):
    url, root, _ = classroom_server
    own = [{"N": 5, "a_over_d": 0.3}, {"N": 8, "a_over_d": 0.6}, {"N": 12, "a_over_d": 0.9}]
    pages = [open_page(browser, f"{url}?scene=Fig.+1&taps=3&N={o['N']}&a_over_d={o['a_over_d']}")
             for o in own]
    try:
        for _, page in pages:
            wait_first_tap(page)
            settled(page, 3)
        before = [column_data(page) for _, page in pages]
        assert [b["n"] for b in before] == [o["N"] for o in own]
        for _, page in pages[1:]:
            quiet(page)
        page0 = pages[0][1]
        press(page0, "a_over_d", times=20)  # only session 0 changes: a/d 0.3 -> 0.5
        time.sleep(2.0)  # the last release's run (3 taps of 5 spheres) is done well before
        settled(page0, 3)
        time.sleep(1.0)  # time for a leak to arrive in the other pages
        after = [column_data(page) for _, page in pages]
        assert after[1:] == before[1:]  # the others' plots are untouched
        # and nothing else reached them (Panel's busy spinner is process-wide: it used to)
        assert [page.evaluate("() => window._changes") for _, page in pages[1:]] == [[], []]
        # the server timed each run's first tap to the views and then to the socket
        live = [x for x in get_stats(root)["sessions"] if not x["closed"] and x["N"] in (5, 8, 12)]
        assert sorted(x["N"] for x in live) == [5, 8, 12]
        for x in live:
            assert len(x["first_tap_s"]) == len(x["first_tap_sent_s"]) >= 1
            assert all(0 < a <= b < 60 for a, b in zip(x["first_tap_s"], x["first_tap_sent_s"]))
        assert after[0]["n"] == 5 and after[0]["y0max"] > before[0]["y0max"]
        for (_, page), o in zip(pages, own):
            query = page.evaluate("() => window.location.search")
            assert f"N={o['N']}" in query
            value = slider_value(page, "a/d")  # session 0 moved (some key steps may coalesce)
            assert value > 0.3 if o is own[0] else value == pytest.approx(o["a_over_d"])
    finally:
        for context, _ in pages:
            context.close()


@pytest.mark.browser
@pytest.mark.parametrize("query, words", [
    ("N=-5", ["N", "-5", "[1, inf)"]),
    ("e=2", ["e_p", "2", "[0.01, 1]"]),
    ("a_over_d=nan", ["a_over_d", "nan", "not finite"]),
    ("taps=100000000", ["taps", "100000000", "[1, 500]"]),
    ("N=100&taps=500", ["N x taps", "50000", "budget"]),
    ("d=-1", ["d", "-1"]),
    ("f=inf", ["f", "inf"]),
])
def test_bad_url_values_show_a_message_and_the_server_serves_on(classroom_server, browser,
                                                               query, words):
    url, _, proc = classroom_server
    base = "scene=Fig.+1" if "taps" in query else "scene=Fig.+1&taps=2"  # the first value counts
    context, page = open_page(browser, f"{url}?{base}&{query}")
    try:
        text = message_text(page)
        assert all(w in text for w in words), text
        assert "Traceback" not in page.content()
        if "budget" not in words:
            wait_first_tap(page)  # the good values still run
    finally:
        context.close()
    assert proc.poll() is None
    with urllib.request.urlopen(url, timeout=30) as r:  # and a new page is served
        assert r.status == 200


@pytest.mark.browser
def test_a_spammed_slider_computes_a_few_runs_and_ends_at_its_last_value(classroom_server, browser):
    url, root, _ = classroom_server
    context, page = open_page(browser, f"{url}?scene=Fig.+1&taps=4&N=7")
    try:
        wait_first_tap(page)
        settled(page, 4)

        def mine():
            return [s for s in get_stats(root)["sessions"] if s["N"] == 7 and not s["closed"]]

        assert len(mine()) == 1
        before = mine()[0]["calls"].get("dem_taps", 0)
        burst(page, "a_over_d", 50)  # 50 releases within milliseconds
        time.sleep(2.0)
        settled(page, 4)
        assert wait_for(lambda: mine()[0]["calls"].get("dem_taps", 0) >= before + 4, 30)
        time.sleep(1.0)
        computed = mine()[0]["calls"]["dem_taps"] - before
        # at most three runs' work (the last value's, and the few jobs that began before the
        # burst was seen), against 50 x 4 taps uncancelled and ~25 taps measured unsettled
        assert 4 <= computed <= 3 * 4, computed
        # and no echo of a mid-burst value from the server overwrote the slider (seen at 0.72-0.88)
        assert slider_value(page, "a/d") == pytest.approx(1.0)  # 50 steps: 0.5 -> 1.0
    finally:
        context.close()


@pytest.mark.browser
def test_closed_sessions_leave_no_state_job_thread_or_work(classroom_server, browser):
    url, root, proc = classroom_server
    assert wait_for(lambda: get_stats(root)["bokeh_sessions"] == 0, 60)
    base = get_stats(root)
    pages = [open_page(browser, f"{url}?scene=Fig.+1&taps=400&N={40 + i}") for i in range(6)]
    # every session's run is submitted and going on (read on the server: six pages drawing 40
    # spheres on two cores lag their runs by minutes, so a first tap seen in each page can
    # come after the runs have ended)
    def all_running():
        st = get_stats(root)
        return st["sessions_open"] >= 6 and st["jobs_active"] >= 6

    assert wait_for(all_running, 120), get_stats(root)
    for context, _ in pages:
        context.close()  # mid-run: 6 x 400 taps of 40 spheres take minutes
    assert wait_for(lambda: get_stats(root)["bokeh_sessions"] == 0, 60)
    # every session's state is freed: one is sometimes released a few seconds after the others
    assert wait_for(lambda: get_stats(root)["states_alive"] == 0, 30), get_stats(root)
    after = get_stats(root)
    assert after["jobs_active"] == 0 and after["slots_busy"] == 0 and after["slots_waiting"] == 0
    assert after["session_callbacks"] == 0
    assert after["job_threads"] <= JOB_THREADS  # pooled, bounded; they idle
    assert after["threads"] - after["job_threads"] == base["threads"] - base["job_threads"]
    cpu0 = cpu_seconds(proc.pid)
    time.sleep(2.0)
    assert cpu_seconds(proc.pid) - cpu0 < 0.2  # no work continues after the sessions


# -- exposure -----------------------------------------------------------------------------------

FILE_MODELS = re.compile(r"File|Folder|Upload|Dropper", re.IGNORECASE)


@pytest.mark.browser
def test_the_page_has_no_widget_that_reads_or_writes_files(classroom_server, browser):
    url, _, _ = classroom_server
    context, page = open_page(browser, f"{url}?scene=Explore&taps=1")
    try:
        wait_first_tap(page)
        types = page.evaluate("() => [...Bokeh.documents[0].all_models].map(m => m.type)")
        downloads = [t for t in types if t.endswith("FileDownload")]
        assert len(downloads) == 2  # the session's own CSV and HTML, generated in memory
        assert [t for t in types if FILE_MODELS.search(t) and t not in downloads] == []
        assert page.locator("input[type=file]").count() == 0
    finally:
        context.close()


PROBES = ["/static/../app/state.py", "/static/%2e%2e/app/state.py",
          "/static/extensions/panel/../../../../app/state.py", "/app/state.py",
          "/explorer/../app/state.py", "/components/app/state/ExplorerState/__css__/state.py",
          "/components/panel/template/FastListTemplate/_css/..%2F..%2F..%2F..%2Fetc%2Fpasswd",
          "/static/extensions/../../../../etc/passwd", "/assets/../app/state.py",
          "/tests/conftest.py", "/autoload.js?file=app/state.py"]


@pytest.mark.slow
def test_no_route_serves_the_servers_files(classroom_server):
    _, root, _ = classroom_server
    secrets = [(ROOT / "app/state.py").read_text().splitlines()[0], "root:x:0:0"]
    for path in PROBES:
        try:
            with urllib.request.urlopen(root + path, timeout=30) as r:
                body = r.read().decode(errors="replace")
        except urllib.error.HTTPError as err:
            assert 400 <= err.code < 500, (path, err.code)
            continue
        assert not any(s in body for s in secrets), path
