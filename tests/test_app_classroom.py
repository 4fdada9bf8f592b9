"""The explorer under a classroom's load and against bad input (issue 7).

Headless: the compute slots are fair and bounded, a slider spammed 50 times computes few runs,
the limits are server-start settings, widget values at their bounds run or say why.
In a browser (Debian's chromium): sessions are isolated, bad URLs show a message and leave the
server serving, closed sessions leave no state, job or CPU behind, the budget's message shows in
the page, the page holds no file widget and no route serves the server's files, and the launcher
listens on localhost only.
"""

from __future__ import annotations

import json
import re
import sys
import threading
import time
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import param
import pytest
from conftest import free_port, start_server, stop_server, wait_for, wait_for_http

from app import compute, server
from app import state as state_module
from app.controls_view import SLIDERS, ControlsView
from app.state import SAMPLES_PER_TAP, ExplorerState

ROOT = Path(__file__).resolve().parents[1]
MODEL = "Bokeh.documents[0].get_model_by_name"
READY = "window.Bokeh && Bokeh.documents.length > 0"
FIRST_TAP = (f"() => {READY} && {MODEL}('column-lines') && "
             f"{MODEL}('column-lines').data.t.length > 0")


# -- compute slots ------------------------------------------------------------------------------

def test_slots_go_to_waiters_in_arrival_order_without_barging():
    gate = server.FairGate(1)
    order, holder_again = [], threading.Event()
    release = threading.Event()

    def holder():
        with gate.slot():
            release.wait()
        holder_again.set()
        with gate.slot():  # asks again at once: must queue behind the waiters
            order.append("holder")

    def waiter(name):
        with gate.slot():
            order.append(name)

    threads = [threading.Thread(target=holder)]
    threads[0].start()
    assert wait_for(lambda: gate.busy == 1)
    for name in "abc":
        threads.append(threading.Thread(target=waiter, args=(name,)))
        threads[-1].start()
        queued = len(threads) - 1
        assert wait_for(lambda: gate.waiting == queued)  # noqa: B023 (called right here)
    release.set()
    for t in threads:
        t.join(5)
    assert order == ["a", "b", "c", "holder"]
    assert gate.busy == 0 and gate.waiting == 0


def test_a_first_chunk_goes_before_later_chunks_already_waiting():
    gate = server.FairGate(1)
    order, release = [], threading.Event()

    def holder():
        with gate.slot():
            release.wait()

    def waiter(name, first):
        with gate.slot(first):
            order.append(name)

    threads = [threading.Thread(target=holder)]
    threads[0].start()
    assert wait_for(lambda: gate.busy == 1)
    for name, first in (("later-a", False), ("later-b", False), ("first-c", True),
                        ("first-d", True)):
        threads.append(threading.Thread(target=waiter, args=(name, first)))
        threads[-1].start()
        queued = len(threads) - 1
        assert wait_for(lambda: gate.waiting == queued)  # noqa: B023 (called right here)
    release.set()
    for t in threads:
        t.join(5)
    assert order == ["first-c", "first-d", "later-a", "later-b"]  # each kind in arrival order
    assert gate.busy == 0 and gate.waiting == 0


def test_no_more_kernels_run_at_once_than_slots():
    gate, inside, peak, lock = server.FairGate(2), [0], [0], threading.Lock()

    def chunks():
        for _ in range(5):
            with lock:
                inside[0] += 1
                peak[0] = max(peak[0], inside[0])
            time.sleep(0.005)
            with lock:
                inside[0] -= 1
            yield 1

    real = server.GATE
    server.GATE = gate
    try:
        jobs = [server.POOL.submit(lambda: sum(server.gated(chunks(), lambda: True)))
                for _ in range(8)]
        assert [j.result(10) for j in jobs] == [5] * 8
    finally:
        server.GATE = real
    assert peak[0] == 2  # 8 jobs, 2 slots: never more, and the slots were used


class CountingDEM:
    """The real ``iter_dem``, counting the chunks each run computed."""

    def __init__(self, real):
        self.real, self.chunks, self.params = real, [], []

    def __call__(self, params, taps=None, **kw):
        run = len(self.chunks)
        self.chunks.append(0)
        self.params.append(params)
        for chunk in self.real(params, taps, **kw):
            self.chunks[run] += 1
            yield chunk


def test_a_slider_spammed_50_times_computes_a_few_runs_not_50(monkeypatch):
    real = compute.model
    dem = CountingDEM(real("dem"))
    monkeypatch.setattr(compute, "model", lambda kind: dem if kind == "dem" else real(kind))
    # the burst below must fit the settling time between each two releases whatever the
    # machine's load (on a loaded machine 0.25 s let it through in 4 pieces)
    monkeypatch.setattr(server, "SETTLE_S", 2.0)
    state = ExplorerState(scene="Fig. 1", taps=3)
    controls = ControlsView(state)
    state.start()
    values = np.round(np.linspace(0.51, 1.0, 50), 2)
    slider = controls.sliders["a_over_d"]
    for value in values:  # what 50 slider releases do
        with param.edit_constant(slider):
            slider.value_throttled = float(value)
    assert state.wait_idle(120)
    computed = [n for n in dem.chunks if n > 0]
    assert len(computed) <= 2, dem.chunks  # perhaps the first, caught mid-chunk; the last
    assert sum(dem.chunks) <= state.taps + 1
    assert dem.chunks[-1] == state.taps and dem.params[-1].a_over_d == values[-1]
    state.close()


# -- limits -------------------------------------------------------------------------------------

def test_limits_come_from_the_environment_and_the_serve_args(monkeypatch):
    monkeypatch.setenv("TAPCOLUMN_MAX_SPHERE_TAPS", "1234")
    assert server.limits([])["max_sphere_taps"] == 1234
    assert server.limits(["--max-sphere-taps", "99"])["max_sphere_taps"] == 99
    for argv, words in [(["--max-taps", "0"], ["--max-taps", "0", "[1, inf)"]),
                        (["--max-sphere-steps", "nan"], ["--max-sphere-steps", "nan"]),
                        (["--taps", "3"], ["unknown", "--taps"])]:
        with pytest.raises(ValueError) as info:
            server.limits(argv)
        assert all(w in str(info.value) for w in words), info.value
    monkeypatch.setenv("TAPCOLUMN_MAX_SPHERE_TAPS", "many")
    with pytest.raises(ValueError, match="TAPCOLUMN_MAX_SPHERE_TAPS='many'"):
        server.limits([])


def test_a_session_takes_the_servers_budget(monkeypatch):
    for name in ("MAX_SPHERE_TAPS", "MAX_TAPS"):
        monkeypatch.setattr(state_module, name, getattr(state_module, name))
    monkeypatch.setattr(server, "LIMITS", dict(server.LIMITS))
    monkeypatch.setattr(sys, "argv", ["explorer.py", "--max-sphere-taps", "100"])
    state = ExplorerState()
    server.open_session(state)
    assert state.set_values({"N": 10}, "control") == []
    assert state.set_values({"taps": 10}, "control") == []  # 100: at the budget
    errors = state.set_values({"taps": 11}, "control")
    assert len(errors) == 1 and "10 x 11 = 110" in errors[0] and "budget of 100" in errors[0]
    assert state.taps == 10


def test_the_step_budget_refuses_a_tiny_d_with_a_message(monkeypatch):
    monkeypatch.setattr(server, "LIMITS", {**server.LIMITS, "max_sphere_steps": 1e9})
    state = ExplorerState(scene="Fig. 1", taps=10)
    p = state.column_params()
    assert server.run_cost(p, 10, state.dt(p)) == pytest.approx(p.N * 10 * p.T / p.dt_default)
    state.start()
    assert state.wait_idle(60) and state.message == ""
    ran = state.calls["dem"]
    state.d = 1e-4  # the step scales as d^1.5: one tap would take half a minute
    assert state.wait_idle(60)
    assert "sphere-steps" in state.message and "budget of 1e+09" in state.message
    assert state.calls["dem"] == ran  # nothing started
    state.d = 0.01
    assert state.wait_idle(60) and state.message == "" and state.calls["dem"] == ran + 1
    state.close()


# -- widget values at their bounds --------------------------------------------------------------

BOUNDS = [(k, v) for k, (lo, hi, _) in SLIDERS.items() for v in (lo, hi)] + [
    ("d", 1e-4), ("K1", 1.0), ("e_f", 0.05), ("e_f", 1.0)]


@pytest.mark.parametrize("key, value", BOUNDS, ids=[f"{k}={v}" for k, v in BOUNDS])
def test_widget_values_at_their_bounds_run_or_say_why(key, value, monkeypatch):
    # a classroom budget (~20 s of one core): d = 1e-4 (a 30 s tap) is refused, not run
    monkeypatch.setattr(server, "LIMITS", {**server.LIMITS, "max_sphere_steps": 2e9})
    state = ExplorerState(taps=1)  # Explore: DEM, reduced, hard ball, map and diagram
    state.start()
    assert state.wait_idle(120)
    errors = state.set_values({key: value}, source="control")
    assert state.wait_idle(120)
    assert errors == []  # every bound is an allowed value
    if state.message:  # refused (budget) or failed (unstable): said in words, nothing half-drawn
        assert "Traceback" not in state.message and len(state.message) < 400
        assert re.search(r"budget|SimulationError", state.message), state.message
    else:
        assert len(state.run["dem"]) == state.taps
        for series in (state.dem_series()["ybar"], state.run["reduced"].ybar,
                       state.map_data["v"], state.bif_data["v"]):
            assert np.isfinite(series).all()
    state.set_values({key: ExplorerState.param[key].default}, source="control")
    assert state.wait_idle(120) and state.message == ""  # the session lives on
    state.close()


# -- the served app --------------------------------------------------------------------------

@pytest.fixture(scope="module")
def classroom_server():
    """``panel serve`` with the stats route; yields (explorer URL, root URL, process)."""
    port = free_port()
    proc = start_server(port, extra=["--plugins", "app.server"])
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
    """Wait until the column plot holds ``taps`` taps' samples (the run finished)."""
    n = taps * SAMPLES_PER_TAP
    page.wait_for_function(f"() => {MODEL}('column-lines').data.t.length >= {n}",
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
    ("e=2", ["e_p", "2", "(0, 1]"]),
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


def process_cpu_s(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / 100.0  # utime + stime in clock ticks


@pytest.mark.browser
def test_closed_sessions_leave_no_state_job_thread_or_work(classroom_server, browser):
    url, root, proc = classroom_server
    assert wait_for(lambda: get_stats(root)["bokeh_sessions"] == 0, 60)
    base = get_stats(root)
    pages = [open_page(browser, f"{url}?scene=Fig.+1&taps=400&N={40 + i}") for i in range(6)]
    for _, page in pages:
        wait_first_tap(page)
    during = get_stats(root)
    assert during["sessions_open"] >= 6 and during["jobs_active"] > 0  # runs are going on
    for context, _ in pages:
        context.close()  # mid-run: 6 x 400 taps of 40 spheres take minutes
    assert wait_for(lambda: get_stats(root)["bokeh_sessions"] == 0, 60)
    # every session's state is freed: one is sometimes released a few seconds after the others
    assert wait_for(lambda: get_stats(root)["states_alive"] == 0, 30), get_stats(root)
    after = get_stats(root)
    assert after["jobs_active"] == 0 and after["slots_busy"] == 0 and after["slots_waiting"] == 0
    assert after["session_callbacks"] == 0
    assert after["job_threads"] <= server.JOB_THREADS  # pooled, bounded; they idle
    assert after["threads"] - after["job_threads"] == base["threads"] - base["job_threads"]
    cpu0 = process_cpu_s(proc.pid)
    time.sleep(2.0)
    assert process_cpu_s(proc.pid) - cpu0 < 0.2  # no work continues after the sessions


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


def listening_addresses(port: int) -> set[str]:
    """Local addresses with a listening socket on ``port`` (from /proc/net/tcp and tcp6)."""
    out = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            local, state = line.split()[1], line.split()[3]
            address, hex_port = local.split(":")
            if state == "0A" and int(hex_port, 16) == port:  # 0A: LISTEN
                out.add(address)
    return out


@pytest.mark.browser
def test_the_launcher_listens_on_localhost_and_passes_the_limits(browser):
    assert "0.0.0.0" not in server.serve_command([])
    lan = server.serve_command(["--lan", "192.168.1.20", "--port", "5100"])
    assert lan[lan.index("--address") + 1] == "0.0.0.0" and "192.168.1.20:5100" in lan
    with pytest.raises(SystemExit):
        server.serve_command(["--lan", "127.0.0.1"])
    port = free_port()
    cmd = [sys.executable, "-m", "app.server", "--port", str(port), "--stats",
           "--max-sphere-taps", "100"]
    proc = start_server(port, cmd=cmd)
    try:
        wait_for_http(f"http://127.0.0.1:{port}/tapcolumn-stats", proc)
        assert listening_addresses(port) == {"0100007F"}  # 127.0.0.1, nothing else
        page_url = f"http://localhost:{port}/explorer?scene=Fig.+1&N=5&taps=2"
        context, page = open_page(browser, page_url)
        try:
            wait_first_tap(page)
            alert = page.locator(".app-message")
            assert not alert.is_visible()
            press(page, "taps", times=19)  # 5 spheres x 21 taps is over the budget of 100
            assert "budget of 100" in message_text(page)
        finally:
            context.close()
    finally:
        stop_server(proc)
