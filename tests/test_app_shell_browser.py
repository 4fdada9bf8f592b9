"""The page's shell in a real browser: signs of work, links that hold only applied values, bad
input refused with its range, one failing model reported in its own panel, narrow screens, and
the offline classroom (self-contained exports, no host but the server, no console warnings)."""

from __future__ import annotations

import re
import sys
import time
import urllib.parse
from pathlib import Path

import numpy as np
import pytest

from app.scenes import SCENES
from app.state import ExplorerState
from app.testing import free_port, start_server, stop_server, wait_for_http
from tapcore import ColumnParams

pytestmark = pytest.mark.browser

MODEL = "Bokeh.documents[0].get_model_by_name"
READY = "window.Bokeh && Bokeh.documents.length > 0"
STATUS = f"{MODEL}('run-status').text"
DONE = f"{READY} && {MODEL}('run-status') && /done|not run/.test({STATUS})"
#: The text of an element, into its shadow roots (Bokeh renders widgets inside them).
DEEP_TEXT = """e => { const walk = n => (n.shadowRoot ? walk(n.shadowRoot) : "") +
    [...n.childNodes].map(c => c.nodeType === 3 ? c.textContent :
                          c.nodeName === "STYLE" ? "" : walk(c)).join("");
    return walk(e) }"""
#: Every canvas in the page (into the shadow roots) as [left, right, width, height].
CANVASES = """() => { const out = []; const walk = n => { for (const c of n.children || []) {
    if (c.tagName === 'CANVAS') { const r = c.getBoundingClientRect();
      if (r.width > 0 && r.height > 0) out.push([r.left, r.right, r.width, r.height]); }
    if (c.shadowRoot) walk(c.shadowRoot); walk(c); } };
  walk(document.documentElement); return out }"""


def open_page(page, url, query="", width=1400, wait=DONE, timeout=120):
    page.set_viewport_size({"width": width, "height": 900})
    page.goto(url + query)
    page.wait_for_function(f"() => {wait}", timeout=1000 * timeout)
    return page


#: A slider's value in the page, by its key.
SLIDER_JS = """(key => [...Bokeh.documents[0].all_models].find(m =>
    (m.css_classes ?? []).includes('slider-' + key)).value)"""


def slider(page, key):
    return page.evaluate(f"""() => [...Bokeh.documents[0].all_models].filter(m =>
        (m.css_classes ?? []).includes('slider-{key}')).map(m => [m.value, m.start, m.end])[0]""")


def message(page) -> str:
    alert = page.locator(".app-message")
    alert.wait_for(state="visible", timeout=60000)
    return alert.evaluate(DEEP_TEXT)


def query_of(page) -> dict:
    return urllib.parse.parse_qs(urllib.parse.urlparse(page.url).query)


# -- 3. signs of work ---------------------------------------------------------------------------

def test_a_release_is_acknowledged_at_once_and_the_run_shows_its_progress(app_server, page):
    url, _ = app_server
    open_page(page, url, "?scene=Fig.+1&taps=10&N=10")
    page.evaluate(f"""() => {{ const s = {MODEL}('run-status');
        window._log = [];
        s.properties.text.change.connect(() => window._log.push([performance.now(), s.text]));
        new MutationObserver(() => window._log.push([performance.now(),
            document.body.classList.contains('tc-stale') ? 'STALE' : 'FRESH']))
            .observe(document.body, {{attributes: true}}) }}""")
    handle = page.locator(".slider-a_over_d .noUi-handle").first
    handle.focus()
    t0 = page.evaluate("() => performance.now()")
    handle.press("ArrowRight")
    page.wait_for_function(f"() => /done/.test({STATUS}) && window._log.length > 3",
                           timeout=60000)
    log = page.evaluate("() => window._log")
    stale = next(t for t, what in log if what == "STALE")
    computing = next(t for t, what in log if "computing" in what)
    assert max(stale, computing) - t0 < 100  # ms: the page itself answers the release
    taps = [int(m.group(1)) for _, what in log if (m := re.search(r"tap (\d+) of 10", what))]
    assert len(set(taps)) >= 2 and taps == sorted(taps), log  # "tap 4 of 10", in order
    fresh = next(t for t, what in log if what == "FRESH" and t > stale)
    done = next(t for t, what in log if "done" in what)
    assert stale < fresh <= done  # undimmed with the new run's first result, before its end


#: Counts, per root of the page (named by the figures in it), how often BokehJS lays it out.
COUNT_LAYOUTS = """() => { window._layouts = {}; for (const root of Bokeh.index.roots) {
    const figures = [], walk = v => { if (v.model.type === 'Figure') figures.push(v.model.name);
                                      for (const c of v.child_views ?? []) walk(c) };
    walk(root);
    const key = figures.join(',') || root.model.id, layout = root.compute_layout;
    window._layouts[key] = 0;
    root.compute_layout = function (...a) { window._layouts[key]++; return layout.apply(this, a) } } }"""


def test_a_run_lays_out_only_the_panels_whose_plots_change_size(app_server, page):
    """BokehJS lays out a changed plot's whole root: a run's texts and legends must not lay out
    the page (each layout measures and repaints every figure in the root)."""
    url, _ = app_server
    open_page(page, url, "?scene=Explore&taps=5")
    page.wait_for_function(f"() => {MODEL}('bifurcation-figure')", timeout=60000)
    page.evaluate(COUNT_LAYOUTS)
    handle = page.locator(".slider-a_over_d .noUi-handle").first
    for _ in range(2):
        handle.focus()
        handle.press("ArrowRight")
        time.sleep(0.5)
        page.wait_for_function(f"() => {DONE}", timeout=60000)
    layouts = page.evaluate("() => window._layouts")
    bif = next(k for k in layouts if "bifurcation-figure" in k)
    assert layouts[bif] == 0, layouts  # its marker moves: a repaint, not a layout
    column = next(k for k in layouts if "column-figure" in k)
    assert "reference-figure" not in column, layouts  # Explore has no reference run
    assert layouts[column] <= 2, layouts  # its ranges move: two releases, a layout each at most
    assert sum(layouts.values()) <= 2 * 6, layouts


def test_the_page_is_styled_from_its_first_paint(app_server, page):
    """Held before its websocket connects (and before the template's web components load),
    the page shows a styled loading line, and no bare tooltip text."""
    url, _ = app_server
    held, sent, pipe = [], [], {}

    def hold_the_document(ws):  # connected, but what the server sends waits here
        server = ws.connect_to_server()
        pipe["ws"] = ws
        server.on_message(lambda m: ws.send(m) if pipe.get("open") else sent.append(m))

    page.route("**/fast-components.js", lambda route: held.append(route))
    page.route_web_socket(re.compile(r".*/ws(\?.*)?$"), hold_the_document)
    page.set_viewport_size({"width": 1400, "height": 900})
    page.goto(url + "?scene=Fig.+1", wait_until="commit")
    page.wait_for_selector("#main [data-root-id]", state="attached", timeout=60000)
    loading = page.evaluate("""() => [...document.querySelectorAll('#main [data-root-id]')]
        .map(e => getComputedStyle(e, '::before').content)""")
    assert any("Loading" in c for c in loading), loading
    assert not page.get_by_text("Toggle the Sidebar").is_visible()
    for route in held:
        route.continue_()
    pipe["open"] = True
    for m in sent:
        pipe["ws"].send(m)
    page.wait_for_function(f"() => {DONE}", timeout=120000)
    assert page.evaluate("""() => [...document.querySelectorAll('#main [data-root-id]')]
        .every(e => getComputedStyle(e, '::before').content === 'none')""")


# -- 4. links that tell the truth ---------------------------------------------------------------

def test_switching_scene_sets_its_values_and_a_clean_url(app_server, page):
    url, _ = app_server
    open_page(page, url, "?scene=Explore&taps=2&N=5")
    handle = page.locator(".slider-a_over_d .noUi-handle").first
    handle.focus()
    for _ in range(6):
        handle.press("ArrowRight")
    page.wait_for_function("""() => { const s = [...Bokeh.documents[0].all_models].find(m =>
        (m.css_classes ?? []).includes('slider-a_over_d'));
        const shown = new URLSearchParams(window.location.search).get('a_over_d');
        return s.value > 0.5 && shown !== null && Math.abs(shown - s.value) < 1e-9 }""",
                           timeout=30000)
    shown = query_of(page)["a_over_d"][0]
    assert re.fullmatch(r"0\.\d{1,2}", shown), shown  # held to the slider's step, 0.01
    page.locator(".scene-select select").select_option("Fig. 1")
    page.wait_for_function("() => window.location.search === '?scene=Fig.+1'", timeout=30000)
    fig1 = SCENES["Fig. 1"].values  # the scene's own values, the others at their defaults
    page.wait_for_function(f"""() => {SLIDER_JS}('a_over_d') === {fig1['a_over_d']} &&
                                     {SLIDER_JS}('taps') === {ExplorerState.param.taps.default}""",
                           timeout=30000)
    open_page(page, url, "?scene=Fig.+1")  # the link reopens Fig. 1 itself
    assert slider(page, "a_over_d")[0] == 0.5 and slider(page, "N")[0] == 20


def test_the_url_holds_only_the_values_applied(app_server, page):
    url, _ = app_server
    open_page(page, url, "?scene=Fig.+1&taps=2&N=-5&a_over_d=0.512345678&tau_r=0.2")
    assert "N = -5" in message(page)
    page.wait_for_function("() => !window.location.search.includes('N=')", timeout=30000)
    q = query_of(page)
    # a/d held to two digits finer than its slider's step of 0.01 (a diagram click's)
    assert q == {"scene": ["Fig. 1"], "taps": ["2"], "a_over_d": ["0.5123"], "tau_r": ["0.2"]}


# -- 5. bad input -------------------------------------------------------------------------------

def test_an_unresolvable_tap_is_refused_with_its_range_and_the_slider_keeps_its_bounds(
        app_server, page):
    url, _ = app_server
    f_max = ColumnParams().f_max
    open_page(page, url, "?scene=Fig.+1&taps=2&f=1e9")
    text = message(page)
    assert "f = 1000000000.0" in text and f"(0, {f_max:.4g}]" in text, text
    value, start, end = slider(page, "f")
    assert (value, start, end) == (15.0, 1.0, 60.0)  # not stretched to 1e9
    assert "f=" not in page.url
    page.get_by_text("Advanced").first.click()  # a typed value is refused the same way
    k1 = page.locator(".input-K1 input").first
    k1.fill("10")
    k1.press("Enter")
    page.wait_for_function(f"() => /K1 = 10 /.test(({DEEP_TEXT})("
                           "document.querySelector('.app-message') || document.body))",
                           timeout=30000)
    text = message(page)
    p = ColumnParams()  # the contact time goes as 1/sqrt(K1): f_max = f at K1 (f/f_max)^2
    k1_min = p.K1 * (p.f / p.f_max) ** 2
    low = re.search(r"K1 = 10 is outside the range that resolves the tap, \[([0-9.e+]+), inf\)",
                    text)
    assert low and float(low.group(1)) == pytest.approx(k1_min, rel=1e-3), text
    assert page.evaluate("""() => [...Bokeh.documents[0].all_models].find(m =>
        m.title === 'K1 (N/m)').value""") == 2.8e5  # the input shows the state's value again


@pytest.fixture(scope="module")
def failing_server():
    """The explorer with a reduced model that fails (tests/apps/failing_reduced.py)."""
    port = free_port()
    cmd = [sys.executable, "-m", "panel", "serve", "tests/apps/failing_reduced.py", "--port",
           str(port), "--address", "127.0.0.1", "--allow-websocket-origin", f"127.0.0.1:{port}"]
    proc = start_server(port, cmd=cmd)
    url = f"http://127.0.0.1:{port}/failing_reduced"
    try:
        wait_for_http(url, proc)
        yield url
    finally:
        stop_server(proc)


def test_a_failing_model_says_so_in_its_panel_and_the_others_work(failing_server, page):
    open_page(page, failing_server, "?scene=Explore&taps=2&N=-5")
    assert "N = -5" in message(page)  # the link's complaint stays shown
    problem = page.locator(".panel-overlay .panel-problem")
    problem.wait_for(state="visible", timeout=60000)
    text = problem.evaluate(DEEP_TEXT)
    assert "The reduced model could not finish this run" in text and "passed through" in text
    assert "Traceback" not in text and "SimulationError" not in text
    assert page.locator(".panel-column .panel-problem").is_hidden()
    assert "N = -5" in message(page)
    data = page.evaluate(f"""() => ['overlay-dem', 'overlay-hard_ball', 'overlay-reduced',
        'map-orbit'].map(n => {{ const d = {MODEL}(n).data; return d[Object.keys(d)[0]].length }})""")
    assert data[0] > 1 and data[1] > 1 and data[2] == 0 and data[3] > 1, data


# -- 6. narrow screens --------------------------------------------------------------------------

@pytest.mark.parametrize("width", [800, 1400])
def test_every_plot_fits_the_screen_and_the_sliders_are_reachable(app_server, page, width):
    url, _ = app_server
    open_page(page, url, "?scene=Explore&taps=2&N=5", width=width)
    canvases = page.evaluate(CANVASES)
    assert len(canvases) >= 4
    assert all(right <= width + 0.5 for _, right, _, _ in canvases), canvases
    handle = page.locator(".slider-a_over_d .noUi-handle").first
    if width <= 900:  # the sidebar is a drawer: closed, its button opens it
        assert not handle.is_visible()
        page.locator("#sidebar-button").click()
    handle.wait_for(state="visible", timeout=10000)
    handle.focus()
    handle.press("ArrowRight")
    page.wait_for_function("() => window.location.search.includes('a_over_d=0.51')",
                           timeout=30000)


# -- 8. exports and the offline classroom -------------------------------------------------------

def test_the_html_export_opens_offline_and_draws_every_figure_with_the_text(app_server, page,
                                                                           browser, tmp_path):
    url, _ = app_server
    open_page(page, url, "?scene=Explore&taps=2&N=5")
    with page.expect_download(timeout=60000) as info:
        page.get_by_text("Download figures (HTML)").click()
    path = tmp_path / "figures.html"
    info.value.save_as(path)
    context = browser.new_context(offline=True, viewport={"width": 1400, "height": 900})
    asked = []

    def offline(route):
        asked.append(route.request.url)
        if route.request.url.startswith("file:"):
            route.continue_()
        else:
            route.abort()

    context.route("**/*", offline)
    sheet = context.new_page()
    sheet.goto(path.as_uri())
    sheet.wait_for_function(f"() => {READY}", timeout=60000)
    time.sleep(1.0)
    assert [u for u in asked if not u.startswith("file:")] == []
    figures = sheet.evaluate("""() => [...Bokeh.documents[0].all_models]
        .filter(m => m.type === 'Figure').map(m => [m.name, m.x_range.start, m.x_range.end,
          m.renderers.map(r => r.data_source ? Object.values(r.data_source.data)[0].length : 0)
           .reduce((a, b) => a + b, 0)])""")
    names = {f[0] for f in figures}
    assert {"column-figure", "overlay-figure", "map-figure", "bifurcation-figure"} <= names
    assert all(n > 0 for *_, n in figures), figures  # every figure has data
    bif = next(f for f in figures if f[0] == "bifurcation-figure")
    gamma = ColumnParams(N=5).copy(a_over_d=1.0).gamma
    assert bif[2] == pytest.approx(2 * gamma)  # the diagram's own range, not a 0-1 block
    assert len(sheet.evaluate(CANVASES)) >= 4
    text = sheet.evaluate(DEEP_TEXT.join(["(", ")(document.body)"]))
    assert SCENES["Explore"].text[:40] in text and "a_over_d" in text and "gamma" in text
    context.close()


def test_the_csv_carries_the_tap_the_floor_and_the_curves_shown(app_server, page):
    url, _ = app_server
    open_page(page, url, "?scene=Explore&taps=2&N=5&a_over_d=0.8&f=12&tau_r=0.3")
    with page.expect_download(timeout=60000) as info:
        page.get_by_text("Download run (CSV)").click()
    lines = Path(info.value.path()).read_text().splitlines()
    header = lines[1].split(",")
    for column in ("tap", "t_s", "floor_over_d", "ybar_over_d", "y5_over_d",
                   "reduced_z_over_d", "hard_ball_over_d", "N_y1_over_d"):
        assert column in header, header
    rows = np.array([[float(x) for x in line.split(",")] for line in lines[2:]])
    col = {name: rows[:, i] for i, name in enumerate(header)}
    t, pulse, T = col["t_s"], 1 / (2 * 12.0), 1 / (2 * 12.0) + 0.3
    phase = t - col["tap"] * T  # each sample within its own tap
    assert set(col["tap"]) == {0, 1} and np.all((phase > -1e-9) & (phase < T + 1e-9))
    assert np.all(col["floor_over_d"][phase > pulse + 1e-9] == 0)  # the floor rests
    assert col["floor_over_d"].max() == pytest.approx(0.8, rel=0.02)  # the pulse's top, a/d
    spheres = np.column_stack([col[f"y{i}_over_d"] for i in range(1, 6)])
    np.testing.assert_allclose(col["ybar_over_d"], spheres.mean(axis=1), atol=1e-6)
    np.testing.assert_allclose(col["N_y1_over_d"], 5 * col["y1_over_d"], rtol=1e-6)
    for model in ("reduced_z_over_d", "hard_ball_over_d"):  # each model's curve is there
        assert np.isfinite(col[model]).sum() > len(t) // 2, model


def test_no_scene_asks_another_host_or_logs_a_warning(app_server, browser):
    # each scene opened at 800 px, then widened to 1400 px (its runs computed once)
    url, _ = app_server
    server = urllib.parse.urlparse(url).netloc
    for name in SCENES:
        context = browser.new_context(viewport={"width": 800, "height": 900})
        page = context.new_page()
        hosts, said = set(), []
        page.on("request", lambda r, hosts=hosts: hosts.add(urllib.parse.urlparse(r.url).netloc)
                if not r.url.startswith(("blob:", "data:")) else None)  # the page's own
        page.on("console", lambda m, said=said: said.append(f"{m.type}: {m.text}")
                if m.type in ("warning", "error") else None)
        open_page(page, url, "?scene=" + urllib.parse.quote_plus(name), width=800, timeout=300)
        time.sleep(1.0)
        narrow = list(said)
        page.set_viewport_size({"width": 1400, "height": 900})
        time.sleep(1.0)
        assert hosts == {server}, (name, hosts)
        assert said == [], (name, "at 800 px" if narrow else "widened to 1400 px", said)
        context.close()
