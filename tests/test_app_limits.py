"""The server's limits: a value from the environment and the serve arguments, handed to each
session (no module global changes)."""

from __future__ import annotations

import pytest

from app.limits import Limits, run_cost
from app.session import Session


def test_limits_come_from_the_environment_and_the_serve_args(monkeypatch):
    monkeypatch.setenv("TAPCOLUMN_MAX_SPHERE_TAPS", "1234")
    assert Limits.parse([]).max_sphere_taps == 1234
    assert Limits.parse(["--max-sphere-taps", "99"]).max_sphere_taps == 99
    for argv, words in [(["--max-taps", "0"], ["--max-taps", "0", "[1, inf)"]),
                        (["--max-sphere-steps", "nan"], ["--max-sphere-steps", "nan"]),
                        (["--taps", "3"], ["unknown", "--taps"])]:
        with pytest.raises(ValueError) as info:
            Limits.parse(argv)
        assert all(w in str(info.value) for w in words), info.value
    monkeypatch.setenv("TAPCOLUMN_MAX_SPHERE_TAPS", "many")
    with pytest.raises(ValueError, match="TAPCOLUMN_MAX_SPHERE_TAPS='many'"):
        Limits.parse([])


def test_a_session_takes_the_servers_budget():
    state = Session(limits=Limits.parse(["--max-sphere-taps", "100"])).state
    assert state.set_values({"N": 10}, "control") == []
    assert state.set_values({"taps": 10}, "control") == []  # 100: at the budget
    errors = state.set_values({"taps": 11}, "control")
    assert len(errors) == 1 and "10 x 11 = 110" in errors[0] and "budget of 100" in errors[0]
    assert state.taps == 10
    assert Session().state.set_values({"taps": 11}, "control") == []  # others keep theirs


def test_budget_on_spheres_times_taps():
    s = Session().state
    assert s.set_values({"N": 100, "taps": 1}) == []
    errors = s.set_values({"taps": 499})
    assert errors and "budget" in errors[0] and s.taps == 1


def test_the_step_budget_counts_sphere_steps_and_refuses_a_tiny_d():
    limits = Limits(max_sphere_steps=1e9)
    state = Session(limits=limits, scene="Fig. 1", taps=10).state
    p = state.column_params()
    assert run_cost(p, 10, state.dt(p)) == pytest.approx(p.N * 10 * p.T / p.dt_default)
    assert state.problem() is None
    state.d = 1e-4  # the step scales as d^1.5: one tap would take half a minute
    problem = state.problem()
    assert "sphere-steps" in problem and "budget of 1e+09" in problem
    state.apply_scene("Period-doubling route")  # no DEM in this scene: nothing to refuse
    assert state.problem() is None
