"""The session's controls (no browser): controls -> ColumnParams, presets, scenes, checks."""

from __future__ import annotations

import numpy as np
import pytest

from app.scenes import SCENES
from app.state import ExplorerState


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


def test_every_scene_has_panels_text_and_valid_values():
    for scene in SCENES.values():
        s = ExplorerState()
        s.apply_scene(scene.name)
        s.column_params()  # valid
        assert s.problem() is None
        assert scene.panels and 2 <= scene.text.count(". ") + 1 <= 6


def test_a_scene_sets_its_values_and_values_given_with_it_win():
    s = ExplorerState()
    s.apply_scene("Fig. 3")
    assert (s.a_over_d, s.e_f, s.scene) == (1.5, 1.0, "Fig. 3")
    s.a_over_d = 0.7
    s.apply_scene("Fig. 3")  # shown already: nothing to do
    assert s.a_over_d == 0.7
    assert s.set_values({"a_over_d": 0.9}, "atlas", base=s.scene_values("Fig. 2")) == []
    assert (s.scene, s.a_over_d, s.e_f) == ("Fig. 2", 0.9, None)


@pytest.mark.parametrize("key, value, words", [
    ("N", -5, ["N", "-5", "[1, inf)"]),
    ("e", 2.0, ["e_p", "2", "[0.01, 1]"]),
    ("taps", 600, ["taps", "600", "[1, 500]"]),
    ("f2", 0.0, ["f2", "(0, 1000)"]),
])
def test_a_bad_value_is_named_and_not_set(key, value, words):
    s = ExplorerState()
    before = getattr(s, key)
    errors = s.set_values({key: value, "f": 20.0}, "control")
    assert len(errors) == 1 and all(w in errors[0] for w in words), errors
    assert getattr(s, key) == before and s.f == 20.0


def test_a_refused_control_is_a_problem_not_an_exception():
    s = ExplorerState()
    s.d = -1.0  # a widget sets the parameter itself; the run refuses it with words
    assert "d" in s.problem() and "-1" in s.problem()
