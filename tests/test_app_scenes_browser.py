"""The scenes in a real browser (Debian's chromium): what each panel received, read from the
page's Bokeh documents, against what the physics or the scene says it shows.

The period-doubling threshold of the impact map (eqs. 13-14) at its period-1 orbit ``v = omega
T`` is ``gamma_PD = sqrt(c^2 + 4 (1 + e)^2)``, ``c = omega T (1 - e)`` (docs/physics.md).
"""

from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest

from tapcore import ColumnParams
from tapcore.sweep import open_atlas

pytestmark = pytest.mark.browser

MODEL = "Bokeh.documents[0].get_model_by_name"
READY = "window.Bokeh && Bokeh.documents.length > 0"
RUN_DONE = f"/done/.test({MODEL}('run-status').text)"  # the run has drawn everything


def open_page(page, url, query, wait, width=1400):
    page.set_viewport_size({"width": width, "height": 900})
    page.goto(url + query)
    page.wait_for_function(f"() => {READY} && {MODEL}('{wait[0]}') && ({wait[1]})",
                           polling=200, timeout=180000)  # two loaded cores
    return page


def source(page, name: str) -> dict:
    return page.evaluate(f"""() => {{ const d = {MODEL}('{name}').data, out = {{}};
        for (const k of Object.keys(d)) out[k] = Array.from(d[k]); return out }}""")


def distinct(values, tol) -> int:
    """How many values differ by more than ``tol`` (clusters along a sorted axis)."""
    v = np.sort(np.asarray(values, dtype=float))
    return int(v.size > 0) + int(np.sum(np.diff(v) > tol))


def gamma_pd(p: ColumnParams) -> float:
    c = p.omega_T * (1 - p.e_f)
    return math.sqrt(c * c + 4 * (1 + p.e_f) ** 2)


# -- issue item 1: the period-doubling route follows the period-1 branch -------------------------

@pytest.mark.parametrize("factor, period", [(0.97, 1), (1.03, 2)])
def test_the_map_panel_follows_the_period_1_branch_through_its_doubling(app_server, page,
                                                                      factor, period):
    url, _ = app_server
    p = ColumnParams(e_p=0.95, e_f=0.95, f=10.0, tau_r=0.4, a_over_d=1.0)
    a = round(factor * gamma_pd(p) / p.gamma, 4)
    open_page(page, url, f"?scene=Period-doubling+route&e=0.95&f=10&tau_r=0.4&a_over_d={a}",
              ("map-branch", (f"{MODEL}('map-branch').data.v.length > 0 && "
                             f"{MODEL}('bif-branch').data.v.length > 0")))
    time.sleep(1.0)  # a run started before the URL's values were applied may still be drawn
    gamma = page.evaluate(f"() => {MODEL}('bif-marker').location")
    assert gamma / gamma_pd(p) == pytest.approx(factor, abs=0.01)
    branch = source(page, "map-branch")
    tol = 1e-3 * p.omega_T  # the branch's points sit near v = omega T
    assert distinct(branch["v"], tol) == period
    assert distinct(np.asarray(branch["theta"]) % p.omega_T, tol) == period
    # The diagram's branch: one point per value below gamma_PD, two just above it.
    bif = source(page, "bif-branch")
    x, v = np.asarray(bif["x"]), np.asarray(bif["v"])
    below = [distinct(v[x == xi], tol) for xi in np.unique(x[x < 0.99 * gamma_pd(p)])]
    above = [distinct(v[x == xi], tol) for xi in
             np.unique(x[(x > 1.01 * gamma_pd(p)) & (x < 1.05 * gamma_pd(p))])]
    assert len(below) > 10 and set(below) == {1}
    assert len(above) > 3 and set(above) == {2}


# -- item 2: the overlay's DEM curve is readable ------------------------------------------------

def test_the_dem_mass_centre_spans_its_plot_at_fig_1(app_server, page):
    url, _ = app_server
    open_page(page, url, "?scene=Explore&a_over_d=0.5&f=15&taps=10",
              ("overlay-dem", f"{RUN_DONE} && {MODEL}('overlay-reduced').data.y.length > 0"))
    page.locator(".panel-overlay").scroll_into_view_if_needed()
    time.sleep(2.0)  # the plot's data range follows its data on the next render
    y = np.asarray(source(page, "overlay-dem")["y"])
    fig = page.evaluate("""() => { const f = [...Bokeh.documents[0].all_models].find(
        m => m.type === "Figure" && m.renderers.some(r => r.data_source &&
             r.data_source.name === "overlay-dem")); return [f.y_range.start, f.y_range.end] }""")
    assert np.ptp(y) > 1.0  # the column flies (Fig. 1: ~4 d)
    assert np.ptp(y) >= 0.3 * abs(fig[1] - fig[0]), (np.ptp(y), fig)


# -- item 7: small things -----------------------------------------------------------------------

LUMINANCE = """c => { const m = c.match(/[\\d.]+/g).map(Number);
    if (m.length === 4 && m[3] === 0) return 1.0;  // transparent: the white card behind
    const f = x => { x /= 255; return x <= 0.03928 ? x / 12.92 : ((x + 0.055) / 1.055) ** 2.4 };
    return 0.2126 * f(m[0]) + 0.7152 * f(m[1]) + 0.0722 * f(m[2]) }"""


def test_toggles_legend_colour_bar_and_the_current_point_read_at_a_glance(app_server, page):
    url, _ = app_server
    open_page(page, url, "?scene=Explore&taps=2",
              ("bif-raster", f"{MODEL}('bif-raster').data.image.length > 0"))
    # The chosen toggle button against the others: contrast ratio >= 3 (WCAG's for controls).
    group = page.locator(".panel-map .bk-btn-group").first
    colours = group.evaluate("""g => [...g.querySelectorAll(".bk-btn")].map(b => [
        b.classList.contains("bk-active"), getComputedStyle(b).backgroundColor])""")
    lum = {active: page.evaluate(f"({LUMINANCE})", c) for active, c in colours}
    hi, lo = max(lum.values()), min(lum.values())
    assert set(lum) == {True, False}
    assert (hi + 0.05) / (lo + 0.05) >= 3.0, colours
    # The column plot's legend sits outside the frame, off the data.
    places = page.evaluate(f"""() => {{ const f = {MODEL}('column-figure');
        const has = side => f[side].some(m => m.type === "Legend");
        return [has("center"), has("above") || has("right") || has("below")] }}""")
    assert places == [False, True]
    # The diagram's raster has a colour bar of its counts.
    assert page.evaluate(f"() => {MODEL}('bif-colorbar').type") == "ColorBar"


def test_fig_3_shows_fig_2_beside_it(app_server, page):
    url, _ = app_server
    open_page(page, url, "?scene=Fig.+3&taps=2",
              ("reference-lines", f"{RUN_DONE} && {MODEL}('reference-lines').tags[0] >= 2"))
    assert page.locator(".panel-reference").is_visible()
    starts = source(page, "column-taps"), source(page, "reference-taps")
    np.testing.assert_allclose(*(s["t"] for s in starts))  # the same column, the same drive
    run, ref = source(page, "column-lines"), source(page, "reference-lines")
    for name in ("column-lines", "reference-lines"):  # each run drew both taps
        assert page.evaluate(f"() => {MODEL}('{name}').tags[0]") == 2
    assert abs(max(run["y0"]) - max(ref["y0"])) > 0.01  # but its floor's restitution


def test_the_accuracy_star_is_drawn_over_the_preset_rings(app_server, page):
    url, _ = app_server
    open_page(page, url, "?scene=Accuracy",
              ("accuracy-current", f"{MODEL}('accuracy-current').data.x.length > 0"))
    order = page.evaluate(f"""() => {MODEL}('accuracy-figure').renderers.map(
        r => r.data_source ? r.data_source.name : null)""")
    rings = [i for i, n in enumerate(order) if n and n.startswith("accuracy-preset")]
    assert rings and order.index("accuracy-current") > max(rings), order


def test_the_atlas_frames_the_explorers_current_point(app_server, page):
    url, _ = app_server
    a, f = 0.75, 20.0
    open_page(page, url, f"?scene=Atlas&a_over_d={a}&f={f}",
              ("atlas-current", f"{MODEL}('atlas-current').data.i.length > 0"))
    ds = open_atlas(__import__("app").ASSETS / "atlas_paper_dem.zarr")
    axes = json.loads(ds.attrs["axes"])
    cur = source(page, "atlas-current")
    want = {"a_over_d": list(ds["a_over_d"].values).index(a), "f": list(ds["f"].values).index(f)}
    assert (cur["i"][0], cur["j"][0]) == (want[axes[0]], want[axes[1]])
    cells = source(page, "atlas-cells")  # the frame sits on the cell of those values
    k = [n for n in range(len(cells["i"])) if (cells["i"][n], cells["j"][n]) ==
         (cur["i"][0], cur["j"][0])]
    assert len(k) == 1 and (cells["xv"][k[0]], cells["yv"][k[0]]) == (a, f)


# -- the paper's verdicts in the scenes ---------------------------------------------------------

#: The text of an element, into its shadow roots (Bokeh renders panes inside them).
DEEP_TEXT = """e => { const walk = n => (n.shadowRoot ? walk(n.shadowRoot) : "") +
    [...n.childNodes].map(c => c.nodeType === 3 ? c.textContent :
                          c.nodeName === "STYLE" ? "" : walk(c)).join("");
    return walk(e) }"""


def tap_gap(y, period: int, transient=10) -> float:
    y = np.asarray(y)[transient:]
    return float(np.max(np.abs(y[period:] - y[:-period])))


def test_fig_5_switches_to_the_dems_period_2_window(app_server, page):
    url, _ = app_server
    taps = 50
    full = f"{MODEL}('fig5-taps-f').data.y.length > {taps} && " \
           f"{MODEL}('fig5-taps-f2').data.y.length > {taps}"
    open_page(page, url, "?scene=Fig.+5", ("fig5-taps-f", full))
    for key in ("f", "f2"):  # the paper's values: no period, even to within 0.1 d
        y = source(page, f"fig5-taps-{key}")["y"]
        assert min(tap_gap(y, k) for k in range(1, 11)) > 0.1, key
    page.locator(".fig5-toggle button", has_text="this DEM's window").click()
    period = ColumnParams(f=30.0).T  # the window's taps: their samples' times tell them apart
    page.wait_for_function(f"""() => {{ const t = {MODEL}('fig5-taps-f').data.t;
        return t.length > {taps} && Math.abs(t[1] - {period}) < 1e-9 }}""", polling=200,
                           timeout=180000)
    page.wait_for_function(f"() => {full}", polling=200, timeout=180000)
    sliders = page.evaluate("""() => Object.fromEntries([...Bokeh.documents[0].all_models]
        .filter(m => m.type === "Slider").map(m => [m.title, m.value]))""")
    assert (sliders["a/d"], sliders["f (Hz)"], sliders["N"]) == (0.5, 30, 20)
    y30, y15 = source(page, "fig5-taps-f")["y"], source(page, "fig5-taps-f2")["y"]
    assert tap_gap(y30, 2) < 0.1, y30  # a flight every other tap
    assert tap_gap(y30, 1) > 1.0, y30
    assert tap_gap(y15, 1) < 0.1


def test_reduced_model_vs_dem_shows_the_column_closure_on_the_dem(app_server, page):
    url, _ = app_server
    open_page(page, url, "?scene=Reduced+model+vs+DEM",
              ("overlay-dem", (f"{RUN_DONE} && {MODEL}('overlay-reduced_column').data.y.length"
                              f" > 0 && {MODEL}('overlay-reduced').data.y.length > 0")))
    dem = source(page, "overlay-dem")

    def gap(name):
        other = source(page, name)
        t = np.asarray(dem["t"])
        inside = t <= other["t"][-1]
        return float(np.max(np.abs(np.asarray(dem["y"])[inside] -
                                   np.interp(t[inside], other["t"], other["y"]))))

    column, paper = gap("overlay-reduced_column"), gap("overlay-reduced")
    assert column < 1.0 and paper > 100 * column, (column, paper)


def test_the_claims_scene_shows_the_reports_verdicts_and_opens_a_claim(app_server, page):
    from app.claims_view import REPORT
    from tapcore.paper import load_report
    url, _ = app_server
    report = load_report(REPORT)
    open_page(page, url, "?scene=The+paper%27s+claims",
              ("column-lines", "document.querySelector('body') !== null"))
    page.locator(".claim-C1").first.wait_for(timeout=60000)
    for key, claim in report["claims"].items():
        text = page.locator(f".claim-{key}").first.evaluate(DEEP_TEXT).strip()
        assert text.startswith(key) and claim["verdict"] in text, (key, text[:200])
    page.locator(".claim-open-C5 button").click()
    page.wait_for_function("""() => { const s = Object.fromEntries([...Bokeh.documents[0]
        .all_models].filter(m => m.type === "Slider").map(m => [m.title, m.value]));
        return s["a/d"] === 0.5 && s["f (Hz)"] === 30 }""", timeout=60000)
    page.locator(".panel-fig5").wait_for(state="visible", timeout=30000)
