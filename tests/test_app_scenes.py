"""The scenes' claims on the data their panels hold (headless: the server-side Bokeh sources
that the page receives), and the paper's claims scene against the report it reads."""

from __future__ import annotations

import json

import numpy as np
import pytest

from app.claims_view import OPEN, REPORT, ClaimsView
from app.page import Explorer
from app.scenes import FIG5_WINDOW, SCENES
from app.session import Session
from tapcore.dem import equilibrium
from tapcore.paper import load_report

#: The paper report's tolerance for "periodic" (in d): below it no difference is perceptible.
PERCEPTIBLE = 0.1


def shown(scene: str, **values):
    session = Session()
    explorer = Explorer(session)
    session.state.apply_scene(scene)
    session.state.param.update(**values)
    session.start()
    assert session.wait_idle(300)
    return session, explorer


def tap_gaps(y, transient=10, periods=range(1, 11)) -> dict:
    """``max |s(n + P) - s(n)|`` of tap samples ``y`` after ``transient``, for each ``P``."""
    y = np.asarray(y)[transient:]
    return {k: float(np.max(np.abs(y[k:] - y[:-k]))) for k in periods}


# -- Fig. 5 -------------------------------------------------------------------------------------

def test_fig_5_at_the_papers_values_shows_no_period_even_to_within_0_1_d():
    s, ex = shown("Fig. 5")
    src = ex.views["fig5"].sources
    for key in ("f", "f2"):
        y = src[f"taps-{key}"].data["y"]
        assert len(y) == s.state.taps + 1  # every tap start and the last tap's end
        assert min(tap_gaps(y).values()) > PERCEPTIBLE, key
    assert "no period" in ex.views["fig5"].header.object
    s.close()


def test_the_dems_window_alternates_at_30_hz_and_rests_at_15_hz():
    s, ex = shown("Fig. 5")
    ex.views["fig5"].toggle.value = "this DEM's window"  # the scene's own switch
    assert s.wait_idle(300)
    assert (s.state.scene, s.state.a_over_d, s.state.f, s.state.N) == (FIG5_WINDOW, 0.5, 30, 20)
    src = ex.views["fig5"].sources
    gaps = tap_gaps(src["taps-f"].data["y"])
    assert gaps[2] < PERCEPTIBLE < 1.0 < gaps[1]  # period 2: a flight every other tap
    assert tap_gaps(src["taps-f2"].data["y"])[1] < PERCEPTIBLE  # 15 Hz: period 1
    header = ex.views["fig5"].header.object
    assert "period **2**" in header and "period **1**" in header
    s.close()


# -- Reduced model vs DEM -----------------------------------------------------------------------

def gap(src: dict, kind: str) -> float:
    dem, other = src["dem"].data, src[kind].data
    t = np.asarray(dem["t"])
    inside = t <= other["t"][-1]
    return float(np.max(np.abs(np.asarray(dem["y"])[inside] -
                               np.interp(t[inside], other["t"], other["y"]))))


def test_the_column_closure_tracks_the_dem_where_eq_10_flies_off():
    s, ex = shown("Reduced model vs DEM")
    src = ex.views["overlay"].sources
    assert len(src["dem"].data["t"]) and len(src["reduced_column"].data["t"])
    assert gap(src, "reduced_column") < 1.0  # within a sphere's diameter over 10 taps
    assert gap(src, "reduced") > 100 * gap(src, "reduced_column")
    ybar, n_y1 = np.asarray(src["dem"].data["y"]), np.asarray(src["N y_1"].data["y"])
    assert np.max(n_y1) - ybar[0] > 3 * (np.max(ybar) - ybar[0])  # rises higher, from rest
    s.close()


# -- the paper's claims -------------------------------------------------------------------------

def claims_view(path=None):
    session = Session(scene="The paper's claims")
    return session, ClaimsView(session, path=path)


def test_the_claims_scene_shows_each_claim_of_the_report_it_reads():
    report = load_report(REPORT)
    s, view = claims_view()
    assert not view.alert.visible
    texts = [row.objects[0].object for row in view.rows]
    assert len(texts) == len(report["claims"])
    for text, (key, claim) in zip(texts, report["claims"].items()):
        assert text.startswith(f"**{key}**")
        assert f"**{claim['verdict']}**" in text and claim["summary"] in text
    assert s.calls == {}  # nothing is simulated


@pytest.mark.parametrize("key", list(OPEN))
def test_a_claims_button_sets_the_explorer_to_its_parameters(key):
    s, view = claims_view()
    view.buttons[key].clicks += 1
    scene, values = OPEN[key]
    assert s.state.scene == scene and s.state.message == ""
    for name, value in {**SCENES[scene].values, **values}.items():
        assert getattr(s.state, name) == value, name


@pytest.mark.parametrize("key, values", [
    ("C1", {"a_over_d": 0.5, "f": 15.0}), ("C8", {"a_over_d": 0.5, "f": 15.0}),
    ("C2", {"a_over_d": 1.5, "f": 15.0, "e_f": 1.0}), ("C5", {"a_over_d": 0.5, "f": 30.0}),
])
def test_a_claim_opens_at_the_values_the_report_measured_it(key, values):
    s, view = claims_view()
    view.open(key)
    assert {k: getattr(s.state, k) for k in values} == values
    assert (s.state.N, s.state.tau_r, s.state.e) == (20, 0.4, 0.95)  # the paper's column


@pytest.mark.parametrize("content, words", [
    (None, "no such file"),
    ("{not json", "not JSON"),
    (json.dumps({"report": "something else", "claims": {}}), "not a tapcore paper report"),
    (json.dumps({"report": "tapcore paper", "claims": {"C1": {"verdict": "maybe"}}}),
     "not C1-C8 with verdicts"),
])
def test_a_missing_or_malformed_report_shows_a_plain_message(tmp_path, content, words):
    path = tmp_path / "paper.json"
    if content is not None:
        path.write_text(content)
    _, view = claims_view(path)
    assert view.alert.visible and words in view.alert.object
    assert str(tmp_path) not in view.alert.object  # no server path in the page
    assert view.rows == []


def test_the_map_panel_names_the_column_closures_gravity_restitutions_and_gamma():
    from tapcore.closures import ball
    s, ex = shown("Reduced model vs DEM", taps=2)
    b = ball(s.state.column_params(), "column")
    assert s.diagrams.map_data.column_ball == b
    assert b.gravity == s.state.column_params().g and b.e_land < b.e_kick < 1
    assert f"**{b.gamma:.4g}**" in ex.views["map"].header.object
    s.state.apply_scene("Period-doubling route")  # no column closure run: none named
    assert s.wait_idle(120) and s.diagrams.map_data.column_ball is None
    s.close()


# -- Figs. 1-4: the column plot's mass-centre dots at the tap starts ----------------------------

def tap_starts(view) -> np.ndarray:
    """``ybar/d`` at each tap start, from the column plot's mass-centre dots."""
    dots, taps = view.sources["dots"].data, view.sources["taps"].data["t"]
    t, y = np.asarray(dots["t"]), np.asarray(dots["ybar"])
    return np.array([y[np.argmin(np.abs(t - tk))] for tk in taps if tk <= t[-1]])


def test_fig_1_repeats_every_tap_and_figs_2_and_4_do_not():
    s, ex = shown("Fig. 1")
    y = tap_starts(ex.views["column"])
    assert len(y) == s.state.taps and np.ptp(y[1:]) < PERCEPTIBLE  # period 1
    p = s.state.column_params()
    rest = np.mean(equilibrium(p)[0]) / p.d
    assert np.abs(y[1:] - rest).max() < PERCEPTIBLE  # back at rest at every tap start
    for scene in ("Fig. 2", "Fig. 4"):
        s.state.apply_scene(scene)
        assert s.wait_idle(300)
        y = tap_starts(ex.views["column"])
        assert len(y) == s.state.taps
        assert min(tap_gaps(y, transient=1, periods=range(1, 5)).values()) > PERCEPTIBLE, scene
    s.close()


def test_fig_3s_elastic_floor_parts_the_whole_column_from_fig_2():
    s, ex = shown("Fig. 3")
    run, ref = ex.views["column"].sources["dots"].data, ex.views["reference"].sources["dots"].data
    n = min(len(run["t"]), len(ref["t"]))
    gap = np.abs(np.asarray(run["ybar"][:n]) - np.asarray(ref["ybar"][:n]))
    assert gap[: n // 10].max() < gap.max() and gap.max() > 1.0  # small at first, then d's
    s.close()
