"""The Accuracy scene: headless (the panel's data after parameter and toggle changes, no model
run) and in the browser (it renders; a screenshot goes to a temporary folder or to
$TAPCOLUMN_SCREENSHOTS)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from counted import CountedModels

from app.accuracy_view import AccuracyView
from app.page import Explorer
from app.session import Session
from app.testing import screenshot

ROOT = Path(__file__).resolve().parents[1]
REPORT = json.loads((ROOT / "assets/accuracy/accuracy.json").read_text())
MODEL = "Bokeh.documents[0].get_model_by_name"


def report_rows(case: str, law: str) -> list[dict]:
    study = next(s for s in REPORT["dem"] if s["case"] == case and s["law"] == law)
    return sorted(study["rows"], key=lambda r: r["dt_over_stable"])


def loglog(x, xs, ys):
    """Independent of the view: straight lines between the report's points in log-log."""
    return math.exp(np.interp(math.log(x), np.log(xs), np.log(ys)))


@pytest.fixture
def accuracy():
    session = Session(scene="Accuracy")
    return session.state, AccuracyView(session)


# -- headless ----------------------------------------------------------------------------------
@pytest.mark.parametrize("law", ["walton-braun", "bilinear"])
def test_accuracy_curves_are_the_reports_rows_for_the_law_in_use(accuracy, law):
    state, view = accuracy
    state.contact_law = law
    for case in ("fig1", "fig2"):
        rows = report_rows(case, law)
        for measure in ("first_tap", "pulse"):
            src = view.sources[f"{case}-{measure}"].data
            np.testing.assert_allclose(src["x"], [r["dt_over_stable"] for r in rows])
            np.testing.assert_allclose(src["y"], [r[measure] for r in rows])


def test_the_current_step_line_follows_the_preset_and_the_restitution(accuracy):
    state, view = accuracy
    p = state.column_params()
    assert view.current_line.location == pytest.approx(0.02)  # interactive: 0.02 dt_stable
    state.preset = "paper"
    paper = 1e-3 * math.sqrt(p.m / p.K1) / p.dt_stable  # the paper's rule, not a fraction
    assert view.current_line.location == pytest.approx(paper, rel=1e-12)
    assert "preset *paper*" in view.text.object
    state.e = 0.5  # a stiffer unloading branch: dt_stable shrinks, the paper's step does not
    q = state.column_params()
    assert view.current_line.location == pytest.approx(1e-3 * math.sqrt(q.m / q.K1)
                                                       / q.dt_stable, rel=1e-12)
    assert view.current_line.location > 1.5 * paper


def test_the_current_error_is_the_reports_log_log_interpolation(accuracy):
    state, view = accuracy
    state.preset = "interactive"
    x = view.current_line.location
    stars = view.sources["current"].data  # (fig1 first tap, fig1 pulse, fig2 ...)
    expected = [loglog(x, [r["dt_over_stable"] for r in report_rows(c, "walton-braun")],
                       [r[m] for r in report_rows(c, "walton-braun")])
                for c in ("fig1", "fig2") for m in ("first_tap", "pulse")]
    np.testing.assert_allclose(stars["y"], expected, rtol=1e-9)
    worst = max(expected[0], expected[2])
    assert f"**{worst:.2g} d**" in view.text.object
    assert "landing cascade" in view.text.object  # Fig. 1's first tap is not resolved


def test_the_launch_error_falls_at_order_two_between_the_presets_for_law_a(accuracy):
    """What the scene's text claims: the pulse error is a step error of order 2 (law A)."""
    _, view = accuracy
    a, b = view.sources["preset-interactive"].data, view.sources["preset-paper"].data
    for k in (1, 3):  # the pulse markers of Fig. 1 and Fig. 2
        order = math.log(a["y"][k] / b["y"][k]) / math.log(a["x"][k] / b["x"][k])
        assert 1.7 < order < 2.3


def test_the_wall_time_axis_plots_the_measured_cost(accuracy):
    _, view = accuracy
    view.axis_toggle.value = "wall"
    rows = report_rows("fig2", "walton-braun")
    src = view.sources["fig2-first_tap"].data
    np.testing.assert_allclose(src["x"], [r["wall_per_tap"] for r in rows])
    assert not view.current_line.visible
    star = view.sources["current"].data["x"][2]  # Fig. 2 at the current step
    assert star == pytest.approx(loglog(0.02, [r["dt_over_stable"] for r in rows],
                                        [r["wall_per_tap"] for r in rows]))
    assert "wall time" in view.pane.object.xaxis.axis_label


def test_a_missing_report_is_a_message_not_a_traceback():
    view = AccuracyView(Session(scene="Accuracy"), report={"settings": {"N": 20}, "dem": [], "reduced": []})
    assert "not available" in view.text.object
    assert len(view.sources["current"].data["x"]) == 0


# -- no model run --------------------------------------------------------------------------------------
def test_the_scene_runs_no_model():
    models = CountedModels()
    session = Session(scene="Accuracy", models=models)
    state = session.state
    explorer = Explorer(session)
    session.start()
    state.a_over_d, state.f, state.preset, state.contact_law = 1.0, 20.0, "paper", "bilinear"
    explorer.views["accuracy"].axis_toggle.value = "wall"
    assert "atlas" not in explorer.views  # a view no scene has shown yet is not even built
    assert session.wait_idle(10)
    assert sum(session.calls.values()) == 0 and models.called == []
    assert session.runner.active == 0
    assert {k for k, c in explorer.cards.items() if c.visible} == {"accuracy"}
    assert "accuracy-figure" in explorer.html().getvalue()
    session.close()


# -- in the browser ----------------------------------------------------------------------------
@pytest.mark.browser
def test_the_accuracy_scene_renders_and_follows_the_preset(app_server, page,
                                                             tmp_path_factory):
    url, _ = app_server
    page.set_viewport_size({"width": 1400, "height": 1000})
    page.goto(url + "?scene=Accuracy")
    line = f"{MODEL}('accuracy-step-line')"
    page.wait_for_function(f"() => window.Bokeh && Bokeh.documents.length > 0 && "
                           f"{MODEL}('accuracy-fig1-first_tap') && "
                           f"{MODEL}('accuracy-fig1-first_tap').data.x.length > 0", timeout=60000)
    assert page.evaluate(f"() => {line}.location") == pytest.approx(0.02)
    assert page.locator(".panel-accuracy").is_visible()
    assert not page.locator(".panel-column").is_visible()
    screenshot(page, tmp_path_factory, "Accuracy")
    page.get_by_text("Advanced").first.click()  # the sidebar's accuracy preset
    page.get_by_role("button", name="paper", exact=True).click()
    page.wait_for_function(f"() => {line}.location < 0.01", timeout=30000)
    assert "preset=paper" in page.url
    assert "Traceback" not in page.content()


