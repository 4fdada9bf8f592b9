"""A session's runs: scenes compute only what they show (counted), the record the panels read,
cancellation by a newer change and by the session's close."""

from __future__ import annotations

import threading
import time

import numpy as np
import param
import pytest

from app.controls_view import ControlsView
from app.models import Models
from app.session import Session
from app.testing import wait_for
from app.workers import Runner
from tapcore.result import Result, empty_impacts, empty_taps


def run(session: Session, **values) -> Session:
    session.state.param.update(**values)
    session.start()
    assert session.wait_idle(120), "the run did not finish"
    return session


@pytest.mark.parametrize("scene, ran, not_ran", [
    ("Period-doubling route", {"map", "bifurcation"}, {"dem", "reduced", "hard_ball"}),
    ("Fig. 1", {"dem", "dem_positions"}, {"map", "bifurcation", "reduced", "hard_ball"}),
    ("Fig. 5", {"dem"}, {"dem_positions", "map", "reduced", "hard_ball"}),
    ("gamma vs gamma_N", {"map", "reduced"}, {"dem", "hard_ball"}),
])
def test_a_scene_computes_only_what_its_panels_show(scene, ran, not_ran):
    s = Session()
    s.state.apply_scene(scene)
    run(s, taps=2)
    assert all(s.calls[k] > 0 for k in ran), dict(s.calls)
    assert all(s.calls[k] == 0 for k in not_ran), dict(s.calls)
    if scene == "Fig. 5":  # two frequencies, no positions: nothing of size steps x N
        assert s.calls["dem"] == 2 and s.record.fig5["f"][0].positions is None
    s.close()


def test_impacts_in_map_coordinates_follow_the_gamma_toggle():
    s = run(Session(scene="Reduced model vs DEM"), taps=3)
    p = s.state.column_params()
    theta, v = s.record.impacts_map_coords("dem", p.g)
    impacts = np.concatenate([c.floor_impacts for c in s.record.dem])
    assert len(v) == len(impacts) > 0
    np.testing.assert_allclose(v, 2 * p.omega * impacts["v"] / p.g)  # v = 2 omega V / g
    assert np.all((0 <= theta) & (theta < p.omega_T))
    s.state.gamma_mode = "gamma_N"
    s.wait_idle(60)
    np.testing.assert_allclose(s.record.impacts_map_coords("dem", s.state.g_eff(p))[1],
                               p.N * v)  # g -> g/N
    s.close()


def test_a_refused_control_runs_nothing_and_says_why():
    s = Session(scene="Fig. 1", models=SlowModels(), taps=2)
    s.start()
    assert s.wait_idle(30)
    runs = s.state.models.dem.runs
    s.state.d = -1.0
    assert "d" in s.state.message and s.state.models.dem.runs == runs
    s.state.d = 0.01
    assert s.wait_idle(30) and s.state.message == "" and s.state.models.dem.runs == runs + 1
    s.close()


# -- cancellation and session close, with a slow stand-in for the DEM's chunk stream ---------

class SlowDEM:
    """Yields one tiny chunk every ``pause`` seconds (at most ``limit``); records what it did."""

    def __init__(self, pause=0.05, limit=400):
        self.pause, self.limit = pause, limit
        self.yielded = []  # (run index, chunk index)
        self.closed = []
        self.runs = 0
        self.lock = threading.Lock()

    def __call__(self, params, taps=None, **kw):
        with self.lock:
            run_id = self.runs
            self.runs += 1
        return self._chunks(run_id, min(self.limit, taps or self.limit))

    def _chunks(self, run_id, limit):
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


class SlowModels(Models):
    """tapcore's models, with the DEM replaced by ``SlowDEM``."""

    def __init__(self, pause=0.01, limit=400):
        self.dem = SlowDEM(pause, limit)

    def dem_taps(self, p, taps, **kw):
        return self.dem(p, taps, **kw)


@pytest.fixture
def session():
    sessions = []
    yield lambda **kw: sessions.append(Session(**kw)) or sessions[-1]
    for s in sessions:
        s.close()


def test_moving_a_slider_cancels_the_run_within_one_chunk(session):
    s = session(scene="Fig. 1", models=SlowModels(pause=0.05), taps=100)
    slow = s.state.models.dem
    s.start()
    assert wait_for(lambda: len(slow.yielded) >= 3, 5.0)
    s.state.a_over_d = 0.6  # supersedes run 0
    assert wait_for(lambda: 0 in slow.closed, 5.0)
    old = [k for r, k in slow.yielded if r == 0]
    assert wait_for(lambda: any(r == 1 for r, _ in slow.yielded), 5.0)
    time.sleep(0.2)
    assert [k for r, k in slow.yielded if r == 0] == old  # nothing after the cancel


def test_no_work_continues_after_the_session_closes(session):
    s = session(scene="Fig. 1", models=SlowModels(pause=0.05), taps=100)
    slow = s.state.models.dem
    s.start()
    assert wait_for(lambda: len(slow.yielded) >= 2, 5.0)
    s.close()
    assert wait_for(lambda: s.runner.active == 0, timeout=2.0)
    count = len(slow.yielded)
    time.sleep(0.3)
    assert len(slow.yielded) == count and slow.closed == [0]
    s.state.a_over_d = 1.0  # a closed session starts nothing
    time.sleep(0.2)
    assert slow.runs == 1 and s.runner.active == 0


class CountingModels(Models):
    """tapcore's models, counting the DEM chunks each run computed."""

    def __init__(self):
        self.chunks, self.params = [], []

    def dem_taps(self, p, taps, **kw):
        run = len(self.chunks)
        self.chunks.append(0)
        self.params.append(p)
        for chunk in super().dem_taps(p, taps, **kw):
            self.chunks[run] += 1
            yield chunk


def test_a_slider_spammed_50_times_computes_a_few_runs_not_50():
    # the burst below must fit the settling time between each two releases whatever the
    # machine's load (on a loaded machine 0.25 s let it through in 4 pieces)
    models = CountingModels()
    s = Session(models=models, runner=Runner(settle_s=2.0), scene="Fig. 1", taps=3)
    controls = ControlsView(s.state)
    s.start()
    values = np.round(np.linspace(0.51, 1.0, 50), 2)
    slider = controls.sliders["a_over_d"]
    for value in values:  # what 50 slider releases do
        with param.edit_constant(slider):
            slider.value_throttled = float(value)
    assert s.wait_idle(120)
    computed = [n for n in models.chunks if n > 0]
    assert len(computed) <= 2, models.chunks  # perhaps the first, caught mid-chunk; the last
    assert sum(models.chunks) <= s.state.taps + 1
    assert models.chunks[-1] == s.state.taps and models.params[-1].a_over_d == values[-1]
    s.close()


def test_the_status_line_names_the_column_closures_calibration_while_it_runs():
    # A column not calibrated yet in this process: after the DEM's first tap the run calibrates
    # the column closure (two DEM runs); the status line says so while it runs, so its line is
    # delivered before the calibration ends, not with the next result
    from app.events import Progress
    from tapcore.closures import calibrated

    s = Session(taps=2, N=3, e=0.93)
    p = s.state.column_params()
    assert not calibrated(p)
    seen = []
    s.outbox.listeners.append(
        lambda ev: seen.append((ev.text, calibrated(p))) if isinstance(ev, Progress) else None)
    s.start()
    assert s.wait_idle(300)
    lines = [text for text, _ in seen]
    at = next(i for i, t in enumerate(lines) if "calibration" in t)
    assert not seen[at][1] and seen[at + 1][1], seen  # the calibration runs under its line
    assert calibrated(p)
    s.close()


def test_a_failed_calibration_is_told_once_and_the_other_models_go_on(monkeypatch):
    from app.events import ModelFailed, ModelRun
    from tapcore import calibration

    def fails(*_):
        raise calibration.SimulationError("the calibrating DEM tap failed")

    monkeypatch.setattr(calibration, "_landing_restitution", fails)
    s = Session(taps=2, N=3, e=0.91)
    seen = []
    s.outbox.listeners.append(seen.append)
    s.start()
    assert s.wait_idle(300)
    failed = [ev.kind for ev in seen if isinstance(ev, ModelFailed)]
    assert failed == ["reduced_column"], failed  # the map is drawn without its ball
    assert s.calls["reduced_column"] == 0
    assert {"reduced", "hard_ball"} <= {ev.kind for ev in seen if isinstance(ev, ModelRun)}
    s.close()
