"""The Atlas scene: headless (the regime map's data after toggle and slider changes, a click
loading a cell, a malformed store, no model run) and in the browser (it renders; screenshots
go to a temporary folder or to $TAPCOLUMN_SCREENSHOTS)."""

from __future__ import annotations

import urllib.parse

import numpy as np
import pytest
import xarray as xr
from bokeh.events import Tap
from counted import CountedModels

from app.atlas_view import ATLAS_STORES, REGIME_COLORS, AtlasView
from app.limits import Limits
from app.page import Explorer
from app.session import Session
from app.testing import screenshot

DEM_STORE, REDUCED_STORE = list(ATLAS_STORES)
MODEL = "Bokeh.documents[0].get_model_by_name"


# -- headless -------------------------------------------------------------------------------------
@pytest.fixture
def atlas():
    session = Session(scene="Atlas")
    return session.state, AtlasView(session)


@pytest.mark.parametrize("store", [DEM_STORE, REDUCED_STORE])
def test_the_regime_map_is_the_stores_period_class(atlas, store):
    _, view = atlas
    view.browser.store = store
    ds = xr.open_zarr(ATLAS_STORES[store], consolidated=True)  # read apart from the view
    first = {a: ds[a].values[0] for a in ("N", "tau_r") if a in ds}  # the sliders' start
    src = view.source.data
    assert len(src["i"]) == 36
    for xv, yv, color in zip(src["xv"], src["yv"], src["color"]):
        point = (ds["a_over_d"] == xv) & (ds["f"] == yv)
        for axis, value in first.items():
            point &= ds[axis] == value
        code = int(ds["regime"].values[point.values][0])
        assert color == REGIME_COLORS[code]
    if store == DEM_STORE:
        assert {"rest", "chaotic"} <= set(src["regime"])  # the paper's grid holds both


def test_the_exponent_toggle_colours_by_the_sign_of_lambda(atlas):
    _, view = atlas
    view.color_toggle.value = "lyapunov"
    src = view.source.data
    lam = np.array([float(v) for v in src["lyapunov"]])
    blue, red = {"#053061", "#2166ac", "#4393c3", "#92c5de", "#d1e5f0"}, \
        {"#fddbc7", "#f4a582", "#d6604d", "#b2182b", "#67001f"}
    for value, color in zip(lam, src["color"]):
        if abs(value) > 0.1 * np.max(np.abs(lam)):
            assert color in (blue if value < 0 else red), (value, color)
    assert "Lyapunov" in view.header.object


def test_sliders_fix_the_other_axes_and_the_axes_can_be_swapped(atlas):
    _, view = atlas
    view.browser.store = REDUCED_STORE
    assert [w.label for w in view.sliders.objects] == ["N", "τ_r (s)"]
    view.sliders.objects[0].value = 40
    view.sliders.objects[1].value = 0.2
    ds = xr.open_zarr(ATLAS_STORES[REDUCED_STORE], consolidated=True)
    src = view.source.data
    for xv, yv, lam in zip(src["xv"], src["yv"], src["lyapunov"]):
        point = ((ds["a_over_d"] == xv) & (ds["f"] == yv) & (ds["N"] == 40)
                 & (ds["tau_r"] == 0.2)).values
        assert lam == f"{float(ds['lyapunov'].values[point][0]):.3g}"
    view.x_select.value = "N"  # N becomes an axis, a/d a slider
    assert (view.browser.x, view.browser.y) == ("N", "f")
    assert [w.label for w in view.sliders.objects] == ["a/d", "τ_r (s)"]
    assert sorted(set(view.source.data["xv"])) == [5, 10, 20, 40]
    view.y_select.value = "N"  # y takes x's axis: the two swap
    assert (view.browser.x, view.browser.y) == ("f", "N")
    assert sorted(set(view.source.data["yv"])) == [5, 10, 20, 40]


def test_clicking_a_cell_loads_that_point_into_the_explorer(atlas):
    state, view = atlas
    view.browser.store = REDUCED_STORE
    view.sliders.objects[0].value = 40  # N
    view.sliders.objects[1].value = 0.2  # tau_r
    fig = view.pane.object
    view._on_tap(Tap(fig, x=2.2, y=3.8))  # the cell (a/d index 2, f index 4)
    assert (state.a_over_d, state.f, state.N, state.tau_r) == (0.75, 25.0, 40, 0.2)
    assert (state.e, state.e_f, state.scene) == (0.95, None, "Explore")
    assert state.message == ""
    view._on_tap(Tap(fig, x=9.0, y=0.0))  # outside the map: nothing changes
    assert state.a_over_d == 0.75


def test_a_cell_over_the_servers_budget_is_explained():
    session = Session(limits=Limits(max_sphere_taps=300), scene="Atlas")
    state, view = session.state, AtlasView(session)
    view.browser.store = REDUCED_STORE
    view.sliders.objects[0].value = 40
    view.load_cell(0, 0)  # N = 40 at 10 taps: 400 sphere-taps
    assert "budget" in state.message and state.N != 40


def test_a_malformed_or_missing_store_shows_a_message(tmp_path):
    bare = tmp_path / "no_attrs.zarr"
    xr.Dataset({"regime": ("point", np.zeros(3))}).to_zarr(bare, consolidated=True)
    junk = tmp_path / "junk.zarr"
    junk.mkdir()
    (junk / ".zmetadata").write_text("{not json")
    stores = {"bare": bare, "junk": junk, "missing": tmp_path / "missing.zarr"}
    session = Session(scene="Atlas")
    state, view = session.state, AtlasView(session, stores=stores)
    for name in stores:
        view.browser.store = name
        assert view.alert.visible and "could not be opened" in view.alert.object
        assert str(tmp_path) not in view.alert.object  # no server paths in the page
        assert len(view.source.data["i"]) == 0
        view.load_cell(0, 0)  # nothing to load
        assert state.scene == "Atlas"
    view.browser.store = "bare"
    assert "axes" in view.alert.object


def test_the_atlas_is_not_read_until_its_scene_is_shown():
    session = Session(scene="Explore")
    state, view = session.state, AtlasView(session)
    assert not view.opened and view.browser.ds is None
    state.apply_scene("Atlas")
    assert view.opened and view.browser.ds is not None


# -- no model run ---------------------------------------------------------------------------
def test_the_scene_runs_no_model():
    models = CountedModels()
    session = Session(scene="Atlas", models=models)
    state = session.state
    explorer = Explorer(session)
    session.start()
    state.a_over_d, state.f, state.preset, state.contact_law = 1.0, 20.0, "paper", "bilinear"
    explorer.views["atlas"].color_toggle.value = "lyapunov"
    explorer.views["atlas"].browser.store = REDUCED_STORE
    assert "accuracy" not in explorer.views  # a view no scene has shown yet is not even built
    assert session.wait_idle(10)
    assert sum(session.calls.values()) == 0 and models.called == []
    assert session.runner.active == 0
    assert {k for k, c in explorer.cards.items() if c.visible} == {"atlas"}
    assert "atlas-figure" in explorer.html().getvalue()
    session.close()


# -- in the browser ----------------------------------------------------------------------------
@pytest.mark.browser
def test_the_atlas_scene_renders_and_a_click_loads_the_cell(app_server, page,
                                                              tmp_path_factory):
    url, _ = app_server
    page.set_viewport_size({"width": 1400, "height": 1000})
    page.goto(url + "?scene=Atlas")
    page.wait_for_function(f"() => window.Bokeh && Bokeh.documents.length > 0 && "
                           f"{MODEL}('atlas-cells') && {MODEL}('atlas-cells').data.i.length == 36",
                           timeout=60000)
    assert not page.locator(".panel-column").is_visible()
    screenshot(page, tmp_path_factory, "Atlas")
    page.locator(".panel-atlas select").first.select_option(label=REDUCED_STORE)
    page.locator(".atlas-slider-tau_r").first.wait_for(state="visible", timeout=30000)
    page.get_by_role("button", name="largest exponent").click()
    page.wait_for_function(f"() => {MODEL}('atlas-cells').data.color.includes('#67001f')",
                           timeout=30000)  # the exponent's scale: its largest |lambda| (> 0)
    screenshot(page, tmp_path_factory, "Atlas_exponent")
    # The cell (a/d index 3, f index 1): the plot frame spans the six cells in each direction.
    box = page.locator(".panel-atlas canvas").first.bounding_box()
    frame = page.evaluate(FRAME_BOX)
    x = box["x"] + frame["x"] + frame["width"] * (3.5 / 6)
    y = box["y"] + frame["y"] + frame["height"] * (1 - 1.5 / 6)
    page.mouse.click(x, y)
    page.locator(".panel-column").wait_for(state="visible", timeout=30000)  # now Explore
    query = urllib.parse.parse_qs(urllib.parse.urlparse(page.url).query)
    assert query["scene"] == ["Explore"] and query["a_over_d"] == ["1.0"]
    assert (query["f"], query["N"], query["tau_r"]) == (["10.0"], ["5"], ["0.1"])
    assert "Traceback" not in page.content()


#: The atlas figure's plotting frame inside its canvas (CSS pixels), from Bokeh's views.
FRAME_BOX = f"""() => {{
  const fig = {MODEL}('atlas-figure');
  const view = [...Bokeh.index.all_views()].find(v => v.model === fig);
  const b = view.frame.bbox;
  return {{x: b.left, y: b.top, width: b.width, height: b.height}} }}"""
