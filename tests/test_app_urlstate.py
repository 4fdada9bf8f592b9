"""The URL state: a link reopens the same scene; bad values in it are named and skipped."""

from __future__ import annotations

import pytest

from app.state import ExplorerState
from app.urlstate import apply_query, query


def test_url_round_trip_reopens_the_same_state():
    a = ExplorerState()
    a.apply_scene("Fig. 3")
    a.param.update(a_over_d=1.25, N=12, taps=7, gamma_mode="gamma_N")
    b = ExplorerState()
    assert apply_query(b, {k: str(v) for k, v in query(a).items()}) == []
    keys = ("scene", "a_over_d", "f", "e", "e_f", "N", "tau_r", "taps", "gamma_mode")
    assert {k: getattr(b, k) for k in keys} == {k: getattr(a, k) for k in keys}


def test_the_url_leaves_out_what_the_scene_sets():
    s = ExplorerState()
    s.apply_scene("Fig. 2")
    assert query(s) == {"scene": "Fig. 2"}
    s.N = 12
    assert query(s) == {"scene": "Fig. 2", "N": 12}


def test_url_uses_columnparams_names():
    s = ExplorerState()
    apply_query(s, {"e_p": "0.9", "e_f": "1.0", "a_over_d": "0.75", "tau_r": "0.2"})
    p = s.column_params()
    assert (p.e_p, p.e_f, p.a_over_d, p.tau_r) == (0.9, 1.0, 0.75, 0.2)


def test_parsed_values_from_panels_location_are_taken_too():
    s = ExplorerState()  # pn.state.location.query_params has numbers already parsed
    assert apply_query(s, {"N": 12, "a_over_d": 0.75, "scene": "Fig. 1", "e_f": "none"}) == []
    assert (s.N, s.a_over_d, s.scene, s.e_f) == (12, 0.75, "Fig. 1", None)


@pytest.mark.parametrize("key, raw, words", [
    ("N", "-5", ["N", "-5", "[1, inf)"]),
    ("e", "2", ["e_p", "2", "[0.01, 1]"]),
    ("a_over_d", "nan", ["a_over_d", "nan", "not finite"]),
    ("taps", "1000000", ["taps", "1000000", "[1, 500]"]),
    ("N", "2.5", ["N", "not an integer"]),
    ("f", "abc", ["f", "not a number"]),
    ("scene", "Fig. 9", ["scene", "Fig. 9"]),
    ("zoom", "2", ["unknown URL parameter", "zoom"]),
])
def test_bad_url_values_are_described_and_not_applied(key, raw, words):
    s = ExplorerState()
    before = s.param.values()
    errors = apply_query(s, {key: raw, "f": "20"} if key != "f" else {key: raw})
    assert len(errors) == 1 and all(w in errors[0] for w in words), errors
    assert s.message == errors[0]
    if key in before:
        assert getattr(s, key) == before[key]
    if key != "f":
        assert s.f == 20.0  # the good values in the same URL still apply
