"""The views' Bokeh data sources after parameter changes (headless: no server, no browser)."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from conftest import wait_for

from app.explorer import Explorer
from app.state import BIF_MODELS, SAMPLES_PER_TAP, ExplorerState


@pytest.fixture
def explorer_page():
    state = ExplorerState(taps=3)
    explorer = Explorer(state)
    state.start()
    assert state.wait_idle(120)
    yield state, explorer
    state.close()


def settle(state):
    assert state.wait_idle(120)


def test_column_sources_hold_every_sphere_over_d(explorer_page):
    state, ex = explorer_page
    src = ex.views["column"].sources["lines"].data
    dem = state.dem_series()
    p = state.column_params()
    assert len(src["t"]) == len(dem["t"]) > 3 * 100  # three taps streamed
    for i in (0, p.N - 1):
        np.testing.assert_allclose(src[f"y{i}"], dem["positions"][:, i] / p.d)
    taps = ex.views["column"].sources["taps"].data["t"]
    np.testing.assert_allclose(taps, [0.0, p.T, 2 * p.T])  # the tap-start triangles


def test_a_slider_change_replaces_the_plotted_run(explorer_page):
    state, ex = explorer_page
    before = np.array(ex.views["column"].sources["lines"].data["y0"])
    state.a_over_d = 1.0
    settle(state)
    after = np.array(ex.views["column"].sources["lines"].data["y0"])
    assert len(after) == len(before)
    assert np.max(after) > np.max(before)  # a larger tap throws sphere 1 higher
    # the overlay's DEM curve is the same run's mass centre
    np.testing.assert_allclose(ex.views["overlay"].sources["dem"].data["y"],
                               state.dem_series()["ybar"] / state.d)


def test_overlay_draws_each_model_and_n_y1(explorer_page):
    state, ex = explorer_page
    src = ex.views["overlay"].sources
    p = state.column_params()
    np.testing.assert_allclose(src["N y_1"].data["y"],
                               p.N * state.dem_series()["positions"][:, 0] / p.d)
    for kind in ("reduced", "hard_ball"):
        np.testing.assert_allclose(src[kind].data["y"], state.run[kind].ybar / p.d)
    assert "max |ybar − z|" in ex.views["overlay"].numbers.object


def test_map_source_is_the_orbit_and_the_toggle_rescales_the_impacts(explorer_page):
    state, ex = explorer_page
    src = ex.views["map"].sources
    np.testing.assert_array_equal(src["orbit"].data["v"], state.map_data["v"])
    v_g = np.array(src["dem"].data["v"])
    assert len(v_g) > 0
    state.gamma_mode = "gamma_N"
    settle(state)
    np.testing.assert_allclose(ex.views["map"].sources["dem"].data["v"], state.N * v_g)
    assert state.map_data["gamma"] == pytest.approx(state.column_params().gamma_N)
    assert "γ_N" in ex.views["map"].header.object


def test_bifurcation_marker_follows_a_over_d_and_the_raster_counts_every_point(explorer_page):
    state, ex = explorer_page
    view = ex.views["bifurcation"]
    assert view.marker.location == pytest.approx(state.column_params().gamma)
    image = view.sources["raster"].data["image"][0]
    assert np.nansum(image) == pytest.approx(len(state.bif_data["v"]), rel=2e-3)
    state.a_over_d = 0.8
    settle(state)  # the map and the diagram are computed in the run's worker
    assert view.marker.location == pytest.approx(state.column_params().gamma)
    state.bif_axis = "f"
    settle(state)
    assert view.marker.location == state.f
    assert view.pane.object.xaxis.axis_label == "f (Hz)"


def test_scene_switch_shows_only_its_panels(explorer_page):
    state, ex = explorer_page
    state.apply_scene("Period-doubling route")
    shown = {k for k, c in ex.cards.items() if c.visible}
    assert shown == {"map", "bifurcation"}
    state.apply_scene("Fig. 2")
    assert {k for k, c in ex.cards.items() if c.visible} == {"column"}
    assert "Fig. 2" in ex.scene_text.object


def test_standalone_html_has_the_shown_figures(explorer_page):
    _, ex = explorer_page
    html = ex.html().getvalue()
    for name in ("column-figure", "overlay-figure", "map-figure", "bifurcation-figure"):
        assert name in html
    assert "fig5-figure" not in html


def test_chunks_stay_in_time_order_and_share_event_loop_callbacks():
    """A served page's drains run later, on the event loop (here: a slow loop thread that runs
    what is queued newest first). The plotted run stays in time order, and the run's events
    share a few callbacks instead of one each."""
    state = ExplorerState(scene="Fig. 1", taps=6, N=4)
    ex = Explorer(state)
    pending, stop, ran = [], threading.Event(), [0]

    def slow_loop():
        while not stop.is_set():
            time.sleep(0.05)
            batch = [pending.pop() for _ in range(len(pending))]  # newest first
            for fn in batch:
                fn()
                ran[0] += 1

    state.dispatch = pending.append
    loop = threading.Thread(target=slow_loop)
    loop.start()
    try:
        state.start()
        assert state.wait_idle(120)
        assert wait_for(lambda: not pending and not state._events, 30.0)
    finally:
        stop.set()
        loop.join()
    t = np.array(ex.views["column"].sources["lines"].data["t"])
    assert len(t) >= 6 * SAMPLES_PER_TAP and np.all(np.diff(t) > 0)
    events = 1 + 6 + 1  # run_start, 6 chunks, run_done (Fig. 1 shows the column only)
    assert 1 <= ran[0] < events, ran[0]
    state.close()


def test_zooming_the_diagram_recomputes_the_box_at_full_resolution(explorer_page):
    state, ex = explorer_page
    view = ex.views["bifurcation"]
    n = state.calls["bifurcation"]
    state.zoom_bifurcation(10.0, 12.0)
    assert state.calls["bifurcation"] == n + 1
    x = np.unique(state.bif_data["x"])
    assert len(x) == 300 and x[0] == 10.0 and x[-1] == 12.0  # all values inside the box
    raster = view.sources["raster"].data
    assert (raster["x"][0], raster["dw"][0]) == (10.0, 2.0)
    fig = view.pane.object
    assert (fig.x_range.start, fig.x_range.end) == (10.0, 12.0)
    state.zoom_bifurcation(None)  # reset: the default range again
    assert state.bif_data["range"][0] == 0.0 and state.calls["bifurcation"] == n + 2


@pytest.mark.parametrize("e, a_over_d", [(0.95, 0.3), (0.97, 0.5)])
def test_a_locked_map_orbit_reads_periodic_not_chaotic(e, a_over_d):
    """Relaunched from rest (lambda = -inf), the map's orbit repeats exactly from then on; at
    these parameters its period (133, 39) is beyond classify's usual 32."""
    state = ExplorerState(scene="Period-doubling route", e=e, a_over_d=a_over_d)
    ex = Explorer(state)
    state.start()
    assert state.wait_idle(60)
    data, header = state.map_data, ex.views["map"].header.object
    assert data["lyapunov"] == -np.inf and data["period"].kind == "periodic"
    p = data["period"].period
    assert p > 32
    np.testing.assert_allclose(data["v"][-p:], data["v"][-2 * p:-p], rtol=1e-9)  # it repeats
    assert f"period **{p}**" in header and "chaotic" not in header
    state.close()


def test_the_reduced_models_diagram_fills_in_and_is_tapcores_orbit_diagram():
    """The diagram of the reduced model arrives column by column, and its points are those of
    ``tapcore.analysis.orbit_diagram`` (continued from value to value) at the same values."""
    from tapcore.analysis import orbit_diagram

    state = ExplorerState(scene="Period-doubling route", bif_model="reduced")
    ex = Explorer(state)
    seen = []
    state.listeners.append(lambda ev, payload: seen.append(payload["filled"])
                           if ev == "bifurcation" else None)
    state.start()
    assert state.wait_idle(120)
    n, transient, keep = BIF_MODELS["reduced"]
    data = state.bif_data
    assert data["model"] == "reduced" and data["filled"] == (n, n)
    assert 1 < len(seen) <= n and seen == sorted(seen)  # it filled in, in several messages
    x = np.unique(data["x"])
    assert len(x) == n and len(data["v"]) == n * keep
    p = state.column_params()
    a = x / state.map_gamma(p.copy(a_over_d=1.0))  # the gamma axis is a/d scaled (eq. 13)
    ref = orbit_diagram("reduced", "a_over_d", a, base=p, transient=transient, keep=keep,
                        continuation=True)
    np.testing.assert_allclose(data["v"], ref.samples[:, :, 0].ravel(), rtol=1e-12)
    assert state.calls["bifurcation_reduced"] == 1 and state.calls["dem"] == 0
    assert "reduced" in ex.views["bifurcation"].header.object
    state.a_over_d = 0.2  # only the marker moves: not recomputed
    assert state.wait_idle(60) and state.calls["bifurcation_reduced"] == 1
    assert state.bif_data["marker"] == pytest.approx(state.column_params().gamma)
    state.close()


def test_a_lost_event_loop_callback_does_not_stall_the_page(monkeypatch):
    """The event loop drops the first drain it is handed: the run's events still arrive (the
    drain is sent again once ``DRAIN_LOST_S`` has passed)."""
    from app import state as state_module

    monkeypatch.setattr(state_module, "DRAIN_LOST_S", 0.2)
    state = ExplorerState(scene="Fig. 1", taps=3, N=4)
    ex = Explorer(state)
    handed = []

    def lossy(fn):
        handed.append(fn)
        if len(handed) > 1:
            fn()

    state.dispatch = lossy
    state.start()
    assert state.wait_idle(120)
    assert wait_for(lambda: len(ex.views["column"].sources["lines"].data["t"])
                    >= 3 * SAMPLES_PER_TAP, 30)
    assert len(handed) >= 2
    state.close()


def test_a_dem_diagram_over_the_step_budget_is_refused_with_a_message(monkeypatch):
    from app import server

    monkeypatch.setitem(server.LIMITS, "max_sphere_steps", 1e6)
    state = ExplorerState(scene="Period-doubling route", bif_model="DEM", N=5)
    state.start()
    assert state.wait_idle(60)
    assert "DEM diagram needs" in state.message and "budget of 1e+06" in state.message
    assert state.calls["bifurcation_dem"] == 0 and state.calls["map"] == 1  # the map still ran
    state.close()
