"""The sidebar: widgets made from the state's parameters, their ranges the parameters', and
every widget value at its bounds runs or says why."""

from __future__ import annotations

import re

import numpy as np
import pytest

from app.controls_view import ControlsView
from app.limits import Limits
from app.session import Session
from app.state import INPUTS, SLIDERS, ExplorerState


def test_the_widgets_are_the_parameters_with_their_ranges():
    state = ExplorerState()
    controls = ControlsView(state)
    for key in SLIDERS:
        w, p = controls.sliders[key], state.param[key]
        assert (w.start, w.end) == p.softbounds and w.label == p.label
        assert w.value == getattr(state, key)
    for key in INPUTS:
        assert controls.inputs[key].value == getattr(state, key)
    state.param.update(a_over_d=1.25, N=12, preset="paper")  # a link or a scene sets them
    assert (controls.sliders["a_over_d"].value, controls.sliders["N"].value) == (1.25, 12)
    assert controls.inputs["preset"].value == "paper"
    state.a_over_d = 4.0  # beyond the slider's range: it widens
    assert controls.sliders["a_over_d"].end == 4.0


def test_the_scene_selector_sets_the_scene_and_its_values():
    state = ExplorerState()
    controls = ControlsView(state)
    controls.scene.value = "Fig. 2"
    assert (state.scene, state.a_over_d) == ("Fig. 2", 1.5)
    state.set_values({"a_over_d": 0.9}, "atlas", base=state.scene_values("Fig. 3"))
    assert controls.scene.value == "Fig. 3" and state.a_over_d == 0.9  # no echo undoes it


def test_the_floor_restitution_follows_e_unless_separate():
    state = ExplorerState()
    controls = ControlsView(state)
    assert state.e_f is None and controls.e_f.disabled
    controls.separate_e_f.value = True
    assert state.e_f == controls.e_f.value and not controls.e_f.disabled
    state.e_f = None  # a scene sets it back
    assert not controls.separate_e_f.value and controls.e_f.disabled


BOUNDS = [(k, v) for k in SLIDERS for v in ExplorerState.param[k].softbounds] + [
    ("d", 1e-4), ("K1", 1.0), ("e_f", 0.05), ("e_f", 1.0)]


@pytest.mark.slow
@pytest.mark.parametrize("key, value", BOUNDS, ids=[f"{k}={v}" for k, v in BOUNDS])
def test_widget_values_at_their_bounds_run_or_say_why(key, value):
    # a classroom budget (~20 s of one core): d = 1e-4 (a 30 s tap) is refused, not run
    s = Session(limits=Limits(max_sphere_steps=2e9), taps=1)  # Explore: every model
    s.start()
    assert s.wait_idle(120)
    setattr(s.state, key, value)  # what the widget does
    assert s.wait_idle(120)
    if s.state.message:  # refused (budget, unresolvable tap) or failed (unstable): in words
        assert "Traceback" not in s.state.message and len(s.state.message) < 400
        assert re.search(r"budget|SimulationError|resolves the tap", s.state.message), \
            s.state.message
    else:
        assert len(s.record.dem) == s.state.taps
        for series in (s.record.dem_series()["ybar"], s.record.light["reduced"].ybar,
                       s.diagrams.map_data.v, s.diagrams.bif_data.v):
            assert np.isfinite(series).all()
    setattr(s.state, key, ExplorerState.param[key].default)
    assert s.wait_idle(120) and s.state.message == ""  # the session lives on
    s.close()
