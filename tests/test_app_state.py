"""The explorer's state (no browser): controls -> ColumnParams, scenes compute only what they
show (counted), URL state, bad input, cancellation and session close."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest
from conftest import wait_for

from app import compute
from app.scenes import SCENES
from app.state import ExplorerState
from tapcore.result import Result, empty_impacts, empty_taps


def run(state: ExplorerState, **values) -> ExplorerState:
    state.param.update(**values)
    if not state._started:
        state.start()
    assert state.wait_idle(120), "the run did not finish"
    return state


def test_e_sets_both_restitutions_unless_e_f_is_given():
    s = ExplorerState(e=0.8)
    assert (s.column_params().e_p, s.column_params().e_f) == (0.8, 0.8)
    s.e_f = 1.0
    assert (s.column_params().e_p, s.column_params().e_f) == (0.8, 1.0)


def test_paper_preset_uses_the_papers_step():
    s = ExplorerState(preset="paper")
    p = s.column_params()
    assert s.dt(p) == pytest.approx(1e-3 * np.sqrt(p.m / p.K1))
    s.preset = "interactive"
    assert s.dt(p) == p.dt_default


@pytest.mark.parametrize("scene, ran, not_ran", [
    ("Period-doubling route", {"map", "bifurcation"}, {"dem", "reduced", "hard_ball"}),
    ("Fig. 1", {"dem", "dem_positions"}, {"map", "bifurcation", "reduced", "hard_ball"}),
    ("Fig. 5", {"dem"}, {"dem_positions", "map", "reduced", "hard_ball"}),
    ("gamma vs gamma_N", {"map", "reduced"}, {"dem", "hard_ball"}),
])
def test_a_scene_computes_only_what_its_panels_show(scene, ran, not_ran):
    s = ExplorerState()
    s.apply_scene(scene)
    run(s, taps=2)
    assert all(s.calls[k] > 0 for k in ran), dict(s.calls)
    assert all(s.calls[k] == 0 for k in not_ran), dict(s.calls)
    if scene == "Fig. 5":  # two frequencies, no positions: nothing of size steps x N
        assert s.calls["dem"] == 2 and s.run["fig5"]["f"][0].positions is None


def test_url_round_trip_reopens_the_same_state():
    a = ExplorerState()
    a.apply_scene("Fig. 3")
    a.param.update(a_over_d=1.25, N=12, taps=7, gamma_mode="gamma_N")
    b = ExplorerState()
    assert b.apply_query({k: str(v) for k, v in a.query().items()}) == []
    keys = ("scene", "a_over_d", "f", "e", "e_f", "N", "tau_r", "taps", "gamma_mode")
    assert {k: getattr(b, k) for k in keys} == {k: getattr(a, k) for k in keys}


def test_url_uses_columnparams_names():
    s = ExplorerState()
    s.apply_query({"e_p": "0.9", "e_f": "1.0", "a_over_d": "0.75", "tau_r": "0.2"})
    p = s.column_params()
    assert (p.e_p, p.e_f, p.a_over_d, p.tau_r) == (0.9, 1.0, 0.75, 0.2)


@pytest.mark.parametrize("key, raw, words", [
    ("N", "-5", ["N", "-5", "[1, inf)"]),
    ("e", "2", ["e_p", "2", "(0, 1]"]),
    ("a_over_d", "nan", ["a_over_d", "nan", "not finite"]),
    ("taps", "1000000", ["taps", "1000000", "[1, 500]"]),
    ("N", "2.5", ["N", "not an integer"]),
    ("f", "abc", ["f", "not a number"]),
    ("scene", "Fig. 9", ["scene", "Fig. 9"]),
])
def test_bad_url_values_are_described_and_not_applied(key, raw, words):
    s = ExplorerState()
    before = s.param.values()
    errors = s.apply_query({key: raw, "f": "20"} if key != "f" else {key: raw})
    assert len(errors) == 1 and all(w in errors[0] for w in words), errors
    assert s.message == errors[0]
    assert getattr(s, key) == before[key]
    if key != "f":
        assert s.f == 20.0  # the good values in the same URL still apply


def test_budget_on_spheres_times_taps():
    s = ExplorerState()
    errors = s.set_values({"N": 100, "taps": 1})
    assert errors == []
    errors = s.set_values({"taps": 499})
    assert errors and "budget" in errors[0] and s.taps == 1


def test_click_on_the_diagram_sets_the_parameter_and_the_marker_follows():
    s = run(ExplorerState(scene="Period-doubling route"))
    s.set_from_bifurcation(3.0)  # gamma axis: a/d follows from gamma's definition (eq. 13)
    assert s.wait_idle(60)  # the diagram is updated by the run's worker
    assert s.column_params().gamma == pytest.approx(3.0, rel=1e-3)
    assert s.bif_data["marker"] == pytest.approx(s.column_params().gamma)
    s.bif_axis = "f"
    s.set_from_bifurcation(12.5)
    assert s.wait_idle(60)
    assert s.f == 12.5 and s.bif_data["marker"] == 12.5


def test_bifurcation_recomputed_on_e_and_tau_r_not_on_its_own_axis():
    s = run(ExplorerState(scene="Period-doubling route"))
    n = s.calls["bifurcation"]
    s.a_over_d = 0.15  # only the marker moves
    assert s.wait_idle(60) and s.calls["bifurcation"] == n
    s.e = 0.9
    assert s.wait_idle(60) and s.calls["bifurcation"] == n + 1
    s.tau_r = 0.3
    assert s.wait_idle(60) and s.calls["bifurcation"] == n + 2


def test_impacts_in_map_coordinates_follow_the_gamma_toggle():
    s = run(ExplorerState(scene="Reduced model vs DEM"), taps=3)
    p = s.column_params()
    theta, v = s.impacts_map_coords("dem")
    impacts = np.concatenate([c.floor_impacts for c in s.run["dem"]])
    assert len(v) == len(impacts) > 0
    np.testing.assert_allclose(v, 2 * p.omega * impacts["v"] / p.g)  # v = 2 omega V / g
    assert np.all((0 <= theta) & (theta < p.omega_T))
    s.gamma_mode = "gamma_N"
    s.wait_idle(60)
    np.testing.assert_allclose(s.impacts_map_coords("dem")[1], p.N * v)  # g -> g/N


def test_csv_holds_the_run():
    s = run(ExplorerState(scene="Fig. 1"), taps=2, N=5)
    text = s.csv().splitlines()
    header = text[1].split(",")
    assert header == ["t_s", "ybar_over_d"] + [f"y{i}_over_d" for i in range(1, 6)]
    rows = np.array([[float(x) for x in line.split(",")] for line in text[2:]])
    dem = s.dem_series()
    np.testing.assert_allclose(rows[:, 0], dem["t"], rtol=1e-8)
    # the mass centre column is the mean of the sphere columns (over d)
    np.testing.assert_allclose(rows[:, 1], rows[:, 2:].mean(axis=1), rtol=1e-6)


# -- cancellation and session close, with a slow stand-in for the DEM's chunk stream ---------

class SlowDEM:
    """Yields one tiny chunk every ``pause`` seconds forever; records what it was asked."""

    def __init__(self, pause=0.05):
        self.pause = pause
        self.yielded = []  # (run index, chunk index)
        self.closed = []
        self.runs = 0
        self.lock = threading.Lock()

    def __call__(self, params, taps=None, **kw):
        with self.lock:
            run_id = self.runs
            self.runs += 1
        return self._chunks(run_id)

    def _chunks(self, run_id, limit=400):
        k = 0
        try:
            while k < limit:  # bounded, so a broken cancel fails the test instead of hanging
                time.sleep(self.pause)
                self.yielded.append((run_id, k))
                t = np.array([float(k)])
                yield Result("dem", {}, empty_taps(), empty_impacts(), None, {}, t=t,
                             ybar=t, positions=np.zeros((1, 20)))
                k += 1
        finally:
            self.closed.append(run_id)


@pytest.fixture
def slow_dem(monkeypatch):
    fake = SlowDEM()
    real = compute.model
    monkeypatch.setattr(compute, "model",
                        lambda kind: fake if kind == "dem" else None if kind in (
                            "reduced", "hard_ball") else real(kind))
    return fake


@pytest.fixture
def session():
    states = []
    yield lambda **kw: states.append(ExplorerState(**kw)) or states[-1]
    for s in states:
        s.close()


def test_moving_a_slider_cancels_the_run_within_one_chunk(slow_dem, session):
    s = session(scene="Fig. 1")
    s.start()
    assert wait_for(lambda: len(slow_dem.yielded) >= 3, 5.0)
    s.a_over_d = 0.6  # supersedes run 0
    assert wait_for(lambda: 0 in slow_dem.closed, 5.0)
    old = [k for r, k in slow_dem.yielded if r == 0]
    assert wait_for(lambda: any(r == 1 for r, _ in slow_dem.yielded), 5.0)
    time.sleep(0.2)
    assert [k for r, k in slow_dem.yielded if r == 0] == old  # nothing after the cancel


def test_no_work_continues_after_the_session_closes(slow_dem, session):
    s = session(scene="Fig. 1")
    s.start()
    assert wait_for(lambda: len(slow_dem.yielded) >= 2, 5.0)
    s.close()
    assert wait_for(lambda: s.runner.active == 0, timeout=2.0)
    count = len(slow_dem.yielded)
    time.sleep(0.3)
    assert len(slow_dem.yielded) == count and slow_dem.closed == [0]
    s.a_over_d = 1.0  # a closed session starts nothing
    time.sleep(0.2)
    assert slow_dem.runs == 1 and s.runner.active == 0


def test_every_scene_has_panels_text_and_valid_values():
    for scene in SCENES.values():
        s = ExplorerState()
        s.apply_scene(scene.name)
        s.column_params()  # valid
        assert scene.panels and 2 <= scene.text.count(". ") + 1 <= 6
