"""The explorer in a real browser: it loads, the five sliders change the plots' data, scenes
switch the panels, the bifurcation marker follows a/d, bad URLs are explained, and a closed
tab leaves no work running on the server.  Screenshots of every scene go to a temporary folder
(or to $TAPCOLUMN_SCREENSHOTS)."""

from __future__ import annotations

import os
import time
import urllib.parse
from pathlib import Path

import pytest

from app.runs import SAMPLES_PER_TAP
from app.scenes import SCENES
from app.testing import cpu_seconds
from tapcore import ColumnParams

pytestmark = pytest.mark.browser

MODEL = "Bokeh.documents[0].get_model_by_name"
READY = "window.Bokeh && Bokeh.documents.length > 0"
#: Taps the column plot has drawn (its lines' source counts them: the samples are decimated).
TAPS_DRAWN = f"{MODEL}('column-lines').tags[0]"
#: The column plot's data in a few numbers: sphere count, samples, a checksum, tap times.
FINGERPRINT = f"""() => {{
  const s = {MODEL}('column-lines'), taps = {MODEL}('column-taps');
  const y = s.data.y0 || [];
  let sum = 0; for (const v of y) sum += v;
  return JSON.stringify([Object.keys(s.data).length, s.data.t.length, sum,
                         Array.from(taps.data.t)]) }}"""


def open_page(page, url, query="", wait=f"{MODEL}('column-lines').data.t.length > 0"):
    page.set_viewport_size({"width": 1400, "height": 1000})
    page.goto(url + query)
    page.wait_for_function(f"() => {READY} && {wait}", timeout=120000)  # 2 loaded cores
    return page


def press(page, key: str, times=1):
    handle = page.locator(f".slider-{key} .noUi-handle").first
    handle.focus()
    for _ in range(times):
        handle.press("ArrowRight")


def test_page_loads_with_controls_plots_and_no_traceback(app_server, page):
    url, _ = app_server
    open_page(page, url)
    assert "tapcolumn" in page.title()
    for key in ("a_over_d", "f", "e", "N", "tau_r", "taps"):
        assert page.locator(f".slider-{key} .noUi-handle").count() == 1
    for panel in ("column", "overlay", "map", "bifurcation"):  # those below join after a tap
        page.locator(f".panel-{panel}").wait_for(state="visible", timeout=30000)
    assert "Traceback" not in page.content()


@pytest.mark.parametrize("key", ["a_over_d", "f", "e", "N", "tau_r"])
def test_each_slider_moves_and_the_plot_data_change(app_server, page, key):
    url, _ = app_server
    open_page(page, url, "?taps=2&N=8")
    page.wait_for_function(f"() => {TAPS_DRAWN} >= 2")
    before = page.evaluate(FINGERPRINT)
    press(page, key, times=2 if key == "e" else 1)  # e starts at 0.95: two steps stay <= 1
    page.wait_for_function(
        f"() => {{ const f = ({FINGERPRINT})(); return f !== {before!r} && "
        f"{TAPS_DRAWN} >= 2 }}", timeout=30000)
    query = urllib.parse.parse_qs(urllib.parse.urlparse(page.url).query)
    assert key in query  # the URL follows the slider


def test_scene_switch_changes_the_panels_shown(app_server, page):
    url, _ = app_server
    open_page(page, url)
    page.locator(".scene-select select").select_option("Period-doubling route")
    page.wait_for_function("() => true")
    page.locator(".panel-column").wait_for(state="hidden", timeout=30000)
    for panel in ("bifurcation", "map"):
        page.locator(f".panel-{panel}").wait_for(state="visible", timeout=30000)
    assert not page.locator(".panel-overlay").is_visible()
    assert "scene=Period-doubling" in page.url
    page.locator(".scene-select select").select_option("Fig. 2")
    page.locator(".panel-column").wait_for(state="visible", timeout=30000)
    assert not page.locator(".panel-bifurcation").is_visible()


def test_bifurcation_marker_follows_the_slider(app_server, page):
    url, _ = app_server
    open_page(page, url, "?scene=Period-doubling+route&a_over_d=0.2",
              wait=f"{MODEL}('bif-marker') && {MODEL}('bif-marker').location > 0")
    marker = f"() => {MODEL}('bif-marker').location"
    scene = SCENES["Period-doubling route"].values
    p = ColumnParams(f=scene["f"], tau_r=scene["tau_r"], a_over_d=0.2)
    assert page.evaluate(marker) == pytest.approx(p.gamma, rel=1e-9)
    press(page, "a_over_d", times=3)
    expected = p.copy(a_over_d=0.23).gamma
    page.wait_for_function(f"() => Math.abs(({marker})() - {expected}) < 1e-6 * {expected}",
                           timeout=30000)


def test_the_diagram_switches_to_the_reduced_model_and_fills_in(app_server, page):
    url, _ = app_server
    open_page(page, url, "?scene=Period-doubling+route",
              wait=f"{MODEL}('bif-raster') && {MODEL}('bif-raster').data.image.length > 0")
    fig = f"{MODEL}('bifurcation-figure')"
    assert "Impact-map" in page.evaluate(f"() => {fig}.title.text")
    page.locator(".bif-model button", has_text="reduced").click()
    page.wait_for_function(f"() => {fig}.title.text.startsWith('reduced')", timeout=60000)
    label = page.evaluate(f"() => {fig}.left[0].axis_label")
    assert label.startswith("ybar/d")
    page.wait_for_function("() => window.location.search.includes('bif_model=reduced')",
                           timeout=30000)  # the link reopens the reduced diagram
    raster = f"{MODEL}('bif-raster').data"
    counts = page.evaluate(f"() => {raster}.image[0].reduce((s, v) => s + (v > 0 ? v : 0), 0)")
    assert counts > 0  # points of the reduced model's diagram are drawn


def test_bad_url_values_show_a_message_and_the_server_keeps_serving(app_server, page):
    url, _ = app_server
    open_page(page, url, "?N=-5&e=2&a_over_d=nan&taps=99999",
              wait=f"{MODEL}('map-orbit') !== null")
    alert = page.locator(".app-message")
    alert.wait_for(state="visible", timeout=30000)
    for words in ("N = -5", "e_p = 2.0", "a_over_d = nan", "taps = 99999"):
        assert alert.get_by_text(words).count() == 1, words  # (pierces the shadow DOM)
    assert "Traceback" not in page.content()
    open_page(page, url)  # the same server still serves a working page
    assert not page.locator(".app-message").is_visible()


def test_the_downloads_hold_the_run_and_the_shown_figures(app_server, page):
    """Click both download buttons: the CSV holds the plotted run (every recorded sample, not
    only those drawn, every sphere, the parameters in its comment line), the HTML the shown
    scene's figures with their data."""
    url, _ = app_server
    taps, n = 2, 5
    open_page(page, url, f"?scene=Fig.+1&taps={taps}&N={n}", wait=f"{TAPS_DRAWN} >= {taps}")
    drawn = page.evaluate(f"() => {MODEL}('column-lines').data.t.length")
    y_last = page.evaluate(f"() => {{ const y = {MODEL}('column-lines').data.y{n - 1};"
                           " return y[y.length - 1] }")
    with page.expect_download(timeout=60000) as info:
        page.get_by_text("Download run (CSV)").click()
    assert info.value.suggested_filename == "tapcolumn_run.csv"
    lines = Path(info.value.path()).read_text().splitlines()
    assert lines[0].startswith("# tapcolumn Fig. 1:") and f"N={n}" in lines[0]
    assert lines[1].split(",") == ["tap", "t_s", "floor_over_d", "ybar_over_d"] + [
        f"y{i}_over_d" for i in range(1, n + 1)]
    assert len(lines) - 2 >= taps * SAMPLES_PER_TAP > drawn  # the record, not what was drawn
    assert float(lines[-1].split(",")[-1]) == pytest.approx(y_last, rel=1e-8)
    with page.expect_download(timeout=60000) as info:
        page.get_by_text("Download figures (HTML)").click()
    assert info.value.suggested_filename == "tapcolumn_figures.html"
    html = Path(info.value.path()).read_text()
    assert "<html" in html and "column-figure" in html and "Bokeh" in html
    assert "map-figure" not in html  # Fig. 1 shows the column only


def test_no_work_continues_after_the_tab_closes(app_server, browser):
    url, proc = app_server
    context = browser.new_context()
    page = context.new_page()
    open_page(page, url, "?scene=Fig.+1&taps=400&N=40")  # a run of a minute or more
    length = f"() => {MODEL}('column-lines').data.t.length"
    n0 = page.evaluate(length)
    page.wait_for_function(f"() => ({length})() > {n0}", timeout=60000)  # the run is going
    context.close()
    time.sleep(6.0)  # the server reaps the session after its unused lifetime (5 s, app.testing)
    # Then the process goes quiet: an orphaned N = 100 run would take a core (or its share of a
    # loaded machine, still > 0.05 s a second) in every window.
    windows = [cpu_window(proc.pid) for _ in range(8)]
    quiet = [w < 0.05 for w in windows]
    assert any(all(quiet[i:i + 3]) for i in range(6)), windows


def cpu_window(pid: int, seconds=1.0) -> float:
    c0 = cpu_seconds(pid)
    time.sleep(seconds)
    return cpu_seconds(pid) - c0


def test_screenshots_of_every_scene(app_server, page, tmp_path_factory):
    url, _ = app_server
    out = Path(os.environ.get("TAPCOLUMN_SCREENSHOTS") or tmp_path_factory.mktemp("scenes"))
    out.mkdir(parents=True, exist_ok=True)
    for name, scene in SCENES.items():
        first = scene.panels[0]
        wait = {"column": f"{TAPS_DRAWN} >= 10",
                "fig5": f"{MODEL}('run-status').text.includes('done')",
                "map": f"{MODEL}('map-orbit') && {MODEL}('map-orbit').data.v.length > 0"}.get(
                    first, "true")
        open_page(page, url, "?scene=" + urllib.parse.quote_plus(name), wait=wait)
        page.locator(f".panel-{first}").wait_for(state="visible", timeout=30000)
        time.sleep(1.0)  # let the canvas paint
        path = out / (name.replace(" ", "_").replace(".", "") + ".png")
        page.screenshot(path=str(path), full_page=True)
        assert path.stat().st_size > 20_000
