"""The views' Bokeh data sources after parameter changes (headless: no server, no browser)."""

from __future__ import annotations

import numpy as np
import pytest

from app.events import ModelRun, RunDone, RunStarted
from app.overlay_view import LATER
from app.page import Explorer
from app.session import Session


@pytest.fixture
def explorer_page():
    session = Session(taps=3)
    explorer = Explorer(session)
    session.start()
    assert session.wait_idle(120)
    yield session, explorer
    session.close()


def settle(session):
    assert session.wait_idle(120)


def assert_drawn_from(t, y, t_record, y_record, ends=True):
    """The plotted ``(t, y)`` are samples of the record (decimated: a subset), its first and
    last among them unless only a window is drawn (``ends=False``)."""
    t, y = np.asarray(t), np.asarray(y)
    idx = np.searchsorted(t_record, t)
    np.testing.assert_array_equal(t_record[idx], t)
    np.testing.assert_allclose(y, y_record[idx])
    assert not ends or (t[-1] == t_record[-1] and t[0] == t_record[0])


def test_column_sources_hold_every_sphere_over_d(explorer_page):
    s, ex = explorer_page
    src = ex.views["column"].sources["lines"].data
    dem = s.record.dem_series()
    p = s.state.column_params()
    assert ex.views["column"].sources["lines"].tags == [3, 3]  # three taps streamed
    assert len(dem["t"]) > 3 * 100 > len(src["t"])  # decimated to the plot's pixels
    for i in (0, p.N - 1):
        assert_drawn_from(src["t"], src[f"y{i}"], dem["t"], dem["positions"][:, i] / p.d)
    taps = ex.views["column"].sources["taps"].data["t"]
    np.testing.assert_allclose(taps, [0.0, p.T, 2 * p.T])  # the tap-start triangles


def test_a_slider_change_replaces_the_plotted_run(explorer_page):
    s, ex = explorer_page
    before = np.array(ex.views["column"].sources["lines"].data["y0"])
    s.state.a_over_d = 1.0
    settle(s)
    after = np.array(ex.views["column"].sources["lines"].data["y0"])
    assert np.max(after) > np.max(before)  # a larger tap throws sphere 1 higher
    # the overlay's DEM curve is the same run's mass centre
    dem, src = s.record.dem_series(), ex.views["overlay"].sources["dem"].data
    assert_drawn_from(src["t"], src["y"], dem["t"], dem["ybar"] / s.state.d)


def test_overlay_draws_each_model_and_n_y1(explorer_page):
    s, ex = explorer_page
    src = ex.views["overlay"].sources
    p = s.state.column_params()
    dem = s.record.dem_series()
    assert_drawn_from(src["N y_1"].data["t"], src["N y_1"].data["y"], dem["t"],
                      p.N * dem["positions"][:, 0] / p.d)
    for kind in ("reduced", "reduced_column", "hard_ball"):
        r = s.record.light[kind]
        assert_drawn_from(src[kind].data["t"], src[kind].data["y"], r.t, r.ybar / p.d)
    numbers = ex.views["overlay"].numbers.object
    assert "max |ybar − z (eq. 10)|" in numbers and "max |ybar − z (column closure)|" in numbers


def test_a_new_run_mutes_the_later_models_curves_until_it_replaces_them(explorer_page):
    """The curves computed after the DEM's first tap stay, muted, until the new run's arrive
    (clearing them rescales the plots twice per run); what the run does not replace goes at its
    end.  The map's legend changes only then."""
    s, ex = explorer_page
    view, mp = ex.views["overlay"], ex.views["map"]
    p = s.state.column_params()
    old = {k: list(view.sources[k].data["y"]) for k in LATER}
    legend = [item.visible for item in mp.pane.object.legend[0].items]
    view.on_event(RunStarted(p, 3, True, float("nan")))
    mp.on_event(RunStarted(p, 3, True, float("nan")))
    for k in LATER:
        assert list(view.sources[k].data["y"]) == old[k] and view.stale == set(LATER)
        assert all(r.muted for r in view.renderers[k])
    assert [item.visible for item in mp.pane.object.legend[0].items] == legend
    view.on_event(ModelRun("reduced", s.record.light["reduced"]))
    assert not any(r.muted for r in view.renderers["reduced"])
    assert all(r.muted for r in view.renderers["hard_ball"])
    for v in (view, mp):
        v.on_event(RunDone({}))
    assert len(view.sources["reduced"].data["y"]) and not len(view.sources["hard_ball"].data["y"])
    assert not any(r.muted for k in LATER for r in view.renderers[k]) and not view.stale
    for item in mp.pane.object.legend[0].items:  # now: the curves the cleared run left
        assert item.visible == any(len(r.data_source.data["v"]) for r in item.renderers)


def test_only_a_fig5_run_resets_the_fig5_plot(explorer_page):
    """Another scene's run leaves the (then hidden) Fig. 5 plot as it is: a cleared plot is
    laid out again in the page; a Fig. 5 run starts it over from rest."""
    from app.fig5_view import Fig5View
    s, _ = explorer_page
    view, p = Fig5View(s), s.state.column_params()
    view.sources["f2"].data = {"t": [0.0, 1.0], "y": [10.0, 11.0]}
    view.on_event(RunStarted(p, 3, True, 0.1))
    assert view.sources["f2"].data["y"] == [10.0, 11.0]
    view.on_event(RunStarted(p, 3, True, 0.1, fig5=True))
    assert not len(view.sources["f2"].data["y"])
    assert list(view.sources["f"].data["y"]) == [0.1 / p.d]


def test_the_reference_run_is_in_the_columns_root_only_where_the_scene_shows_it():
    """Hidden in the column's root, the reference plot (it shares the column's ranges) is laid
    out again, with the root, whenever the column's ranges move."""
    session = Session(taps=3, scene="Explore")
    ex = Explorer(session)
    ex.main()
    ref = ex.cards["reference"]
    ex.complete()
    assert ex.pair.objects == [ex.cards["column"]]
    session.state.apply_scene("Fig. 3")
    assert ex.pair.objects == [ex.cards["column"], ref] and ref.visible
    session.state.apply_scene("Explore")
    assert ex.pair.objects == [ex.cards["column"]]
    session.close()


def test_the_map_shows_every_floor_impact_of_the_run_streamed_tap_by_tap(explorer_page):
    s, ex = explorer_page
    p, src = s.state.column_params(), ex.views["map"].sources["dem"].data
    impacts = np.concatenate([c.floor_impacts for c in s.record.dem])
    assert len(impacts) > len(s.record.dem[-1].floor_impacts) > 0  # more than the last tap's
    np.testing.assert_allclose(src["theta"], impacts["phase"])
    np.testing.assert_allclose(src["v"], 2 * p.omega * impacts["v"] / s.state.g_eff(p))


def test_map_source_is_the_orbit_and_the_toggle_rescales_the_impacts(explorer_page):
    s, ex = explorer_page
    src = ex.views["map"].sources
    np.testing.assert_array_equal(src["orbit"].data["v"], s.diagrams.map_data.v)
    v_g = np.array(src["dem"].data["v"])
    assert len(v_g) > 0
    s.state.gamma_mode = "gamma_N"
    settle(s)
    np.testing.assert_allclose(ex.views["map"].sources["dem"].data["v"], s.state.N * v_g)
    assert s.diagrams.map_data.gamma == pytest.approx(s.state.column_params().gamma_N)
    assert "γ_N" in ex.views["map"].header.object


def test_bifurcation_marker_follows_a_over_d_and_the_raster_counts_every_point(explorer_page):
    s, ex = explorer_page
    view = ex.views["bifurcation"]
    assert view.marker.location == pytest.approx(s.state.column_params().gamma)
    image = view.sources["raster"].data["image"][0]
    assert np.nansum(image) == pytest.approx(len(s.diagrams.bif_data.v), rel=2e-3)
    s.state.a_over_d = 0.8
    settle(s)  # the map and the diagram are computed in the run's worker
    assert view.marker.location == pytest.approx(s.state.column_params().gamma)
    s.state.bif_axis = "f"
    settle(s)
    assert view.marker.location == s.state.f
    assert view.pane.object.xaxis.axis_label == "f (Hz)"


def test_a_zoomed_diagram_is_drawn_over_the_box(explorer_page):
    s, ex = explorer_page
    view = ex.views["bifurcation"]
    s.diagrams.zoom(10.0, 12.0)
    raster = view.sources["raster"].data
    assert (raster["x"][0], raster["dw"][0]) == (10.0, 2.0)
    fig = view.pane.object
    assert (fig.x_range.start, fig.x_range.end) == (10.0, 12.0)


def test_a_locked_map_orbit_reads_periodic_not_chaotic_in_the_header():
    s = Session(scene="Period-doubling route", e=0.95, a_over_d=0.3)
    ex = Explorer(s)
    s.start()
    assert s.wait_idle(60)
    header = ex.views["map"].header.object
    assert f"period **{s.diagrams.map_data.period.period}**" in header
    assert "chaotic" not in header
    s.close()


def test_scene_switch_shows_only_its_panels(explorer_page):
    s, ex = explorer_page
    s.state.apply_scene("Period-doubling route")
    assert {k for k, c in ex.cards.items() if c.visible} == {"map", "bifurcation"}
    s.state.apply_scene("Fig. 2")
    assert {k for k, c in ex.cards.items() if c.visible} == {"column"}
    assert "Fig. 2" in ex.scene_text.object


def test_standalone_html_has_the_shown_figures(explorer_page):
    _, ex = explorer_page
    html = ex.html().getvalue()
    for name in ("column-figure", "overlay-figure", "map-figure", "bifurcation-figure"):
        assert name in html
    assert "fig5-figure" not in html


def test_a_zoom_redraws_the_record_finer_and_a_reset_the_whole_run(explorer_page):
    s, ex = explorer_page
    view = ex.views["column"]
    lines = view.sources["lines"]
    p, dem = s.state.column_params(), s.record.dem_series()
    window = (0.02, 0.12)  # the first flight

    def inside(t):
        t = np.asarray(t)
        return int(np.sum((t >= window[0]) & (t <= window[1])))

    coarse = inside(lines.data["t"])
    lo, hi = view._y
    zoom = {"x0": window[0], "x1": window[1], "y0": lo, "y1": lo + (hi - lo) / 5}
    view._on_ranges(type("Zoom", (), zoom))  # a box zoom onto the first flight
    fine = inside(lines.data["t"])
    assert fine > 2 * coarse  # refined to the zoomed window's pixels
    assert_drawn_from(lines.data["t"], lines.data["y0"], dem["t"], dem["positions"][:, 0] / p.d,
                      ends=False)
    view._on_ranges(type("Zoom", (), {"x0": 0.0, "x1": 3 * p.T, "y0": lo, "y1": hi}))  # zoomed out: the whole run
    assert inside(lines.data["t"]) < fine / 2  # back at the whole run's resolution
    assert_drawn_from(lines.data["t"], lines.data["y0"], dem["t"], dem["positions"][:, 0] / p.d)


def test_the_branch_headers_say_on_which_side_its_orbit_comes_to_rest():
    from app import bifurcation_view, map_view
    from app.branches import Branch
    from app.events import BranchOrbit

    ends = {"below": 2.036, "above": 4.93}
    orbit = BranchOrbit("gamma", 3.222, ends)
    branch = Branch("gamma", 3.222, x=[3.0, 4.0], v=[[1.0], [1.0, 2.0]], ends=ends)
    for text in (map_view.describe_branch(orbit, "gamma"),
                 bifurcation_view.describe_branch(branch, "γ")):
        assert "comes to rest below γ = 2.036 and above γ = 4.93" in text, text
    held = {"below": None, "above": 4.93}
    assert "comes to rest above γ = 4.93)" in map_view.describe_branch(
        BranchOrbit("gamma", 3.222, held), "gamma")


@pytest.mark.parametrize("K1", [1e2, 2.8e5])
def test_the_status_line_tells_when_the_dems_energy_balance_misses(K1):
    # At K1 = 1e2 N/m one sphere's floor contact reaches the penalty region, where the step
    # does not resolve it: the energy balance misses by ~1% of the floor's work, against ~1e-5
    # at the default K1; the status line says so, with the run's own figure
    from app.status_view import ENERGY_NOTE, StatusView

    s = Session(scene="Fig. 1")
    status = StatusView(s)
    s.state.param.update(N=1, K1=K1, taps=2)
    s.start()
    settle(s)
    worst = max(c.stats["energy_residual"] for c in s.record.dem)
    assert ">done in" in status.text
    if worst > ENERGY_NOTE:
        assert f"misses by {100 * worst:.2g}% of the floor's work" in status.text
    else:
        assert "energy" not in status.text
    assert (worst > ENERGY_NOTE) == (K1 < 1e3), worst
    s.close()


def test_a_fig5_run_too_short_to_classify_says_so_and_fails_nothing():
    # Fig. 5's runs are classified after FIG5_TRANSIENT taps, from at least MIN_SAMPLES more: a
    # shorter run is drawn, says how many taps a class needs, and no model fails
    from app.events import ModelFailed
    from app.fig5_view import Fig5View
    from app.runs import FIG5_TRANSIENT
    from tapcore.analysis.periods import MIN_SAMPLES

    s = Session(scene="Fig. 5")
    view, failed = Fig5View(s), []
    s.outbox.listeners.append(lambda ev: failed.append(ev) if isinstance(ev, ModelFailed) else 0)
    needs = FIG5_TRANSIENT + MIN_SAMPLES - 1  # the samples: k = 0 ... taps
    s.state.taps = needs - 1
    s.start()
    settle(s)
    assert failed == [] and len(view.sources["taps-f"].data["y"]) == needs
    assert f"run {needs} taps or more" in view.header.object
    s.state.taps = needs
    settle(s)
    assert failed == [] and "Tap samples after the first" in view.header.object
    s.close()
