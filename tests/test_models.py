"""tapcore.models: the registry of models as values, their options, and one rest state."""

import math

import numpy as np
import pytest

from tapcore import ColumnParams
from tapcore.dem import equilibrium, simulate_dem
from tapcore.hard_ball import simulate_hard_ball
from tapcore.models import MODELS, SIMULATED, Free, as_model, model, model_of
from tapcore.reduced import simulate_reduced

LAWS = ("walton-braun", "bilinear")


def test_registry_lists_every_model_with_its_options():
    assert tuple(MODELS) == ("map", "hard_ball", "reduced", "dem")
    assert SIMULATED == ("hard_ball", "reduced", "dem")
    assert MODELS["reduced"].OPTIONS["integrator"] == ("exact", "verlet")
    assert MODELS["hard_ball"].OPTIONS == {"gravity": ("g/N", "g")}
    assert MODELS["map"].OPTIONS == {"gamma_kind": ("gamma", "gamma_N")}
    assert isinstance(MODELS["dem"].OPTIONS["dt"], Free)
    m = model("reduced")
    assert (m.name, m.options) == ("reduced", {"integrator": "exact", "dt": None,
                                                "closure": "paper"})
    assert MODELS["reduced"].OPTIONS["closure"] == ("paper", "block", "column")
    assert m.params.values() == ColumnParams().values()


def test_unknown_model_or_option_or_value_lists_the_known_ones():
    with pytest.raises(ValueError, match=r"model = 'ball' is not one of \('map', 'hard_ball'"):
        model("ball")
    with pytest.raises(ValueError, match=r"\['closure'\] are not options of model 'dem'.*\['dt', 'integrator', 'residual'\]"):
        model("dem", closure="block")
    with pytest.raises(ValueError, match=r"gravity = 'g/2' is not one of \('g/N', 'g'\)"):
        model("hard_ball", gravity="g/2")
    with pytest.raises(ValueError, match="dt = -1"):
        model("dem", dt=-1.0)
    with pytest.raises(ValueError, match="event-driven"):
        model("hard_ball", dt=1e-6)
    with pytest.raises(ValueError, match="no time step"):
        model("map", dt=1e-6)
    with pytest.raises(ValueError, match="exact integrator takes no step"):
        model("reduced", integrator="exact", dt=1e-6)
    with pytest.raises(ValueError, match="params must be a ColumnParams"):
        model("dem", {"N": 3})


def test_a_step_means_verlet_and_none_means_the_default():
    assert model("reduced", dt=1e-5).options == {"integrator": "verlet", "dt": 1e-5,
                                                 "closure": "paper"}
    assert model("reduced", integrator=None, dt=None).options["integrator"] == "exact"
    assert model("hard_ball", gravity=None).options == {"gravity": "g/N"}


@pytest.mark.parametrize("name,call,options", [
    ("dem", simulate_dem, {"dt": 2e-7}),
    ("reduced", simulate_reduced, {"integrator": "verlet"}),
    ("reduced", simulate_reduced, {}),
    ("hard_ball", simulate_hard_ball, {"gravity": "g"}),
])
def test_simulate_is_the_functional_api_with_the_options(name, call, options):
    p = ColumnParams(N=3, f=20.0, tau_r=0.05)
    m = model(name, p, **options)
    got = m.simulate(2, record=("ybar",))
    want = call(p, 2, record=("ybar",), **options)
    np.testing.assert_array_equal(got.ybar, want.ybar)
    np.testing.assert_array_equal(got.tap_samples, want.tap_samples)
    chunks = list(m.iterate(2))
    np.testing.assert_array_equal(chunks[-1].tap_samples[-1], want.tap_samples[-1])
    q = p.copy(f=25.0)
    assert m.with_params(q).params is q and m.with_params(q).options == m.options
    assert m.with_params(q) != m and m.with_params(p) == m


@pytest.mark.parametrize("law", LAWS)
def test_rest_height_is_the_dems_equilibrium_for_either_law(law):
    # One derivation: each model's rest height is its start state's, and the soft models start
    # from the DEM's equilibrium.  Law B rests on kappa = K1/(1 + eps), not on K1: a rest height
    # re-derived with K1 is 2e-7 m off at N = 20, which this tolerance sees.
    p = ColumnParams(N=20, contact_law=law, e_p=0.8, e_f=0.7)
    ybar_eq = float(np.mean(equilibrium(p)[0]))
    for name in ("dem", "reduced"):
        m = model(name, p)
        assert m.rest_height() == pytest.approx(ybar_eq, rel=1e-13, abs=0)
        first = m.simulate(0).tap_samples["ybar"][0]
        assert m.rest_height() == pytest.approx(first, rel=1e-13, abs=0)
    assert model("reduced", p, integrator="verlet").rest_height() == pytest.approx(ybar_eq,
                                                                                    rel=1e-13)
    k1_only = p.r - p.N * p.m * p.g / p.K1  # law A's sphere 1 on K1: law B must differ
    assert (equilibrium(p)[0][0] == pytest.approx(k1_only, rel=1e-15)) == (law == "walton-braun")
    assert model("hard_ball", p).rest_height() == p.N * p.r
    assert model("hard_ball", p, gravity="g").rest_height() == p.r
    assert model("map", p).rest_height() == p.r


@pytest.mark.parametrize("name,options", [("dem", {}), ("reduced", {}),
                                          ("reduced", {"integrator": "verlet"}),
                                          ("hard_ball", {}), ("hard_ball", {"gravity": "g"})])
def test_coords_round_trip_and_scale(name, options):
    p = ColumnParams(N=4)
    m = model(name, p, **options)
    state = m.simulate(1).final_state
    x = m.coords(state)
    back = m.with_coords(state, x + 1e-3)
    np.testing.assert_allclose(m.coords(back), x + 1e-3, rtol=0, atol=1e-12)
    assert type(back) is type(state) and back.k == state.k
    if name != "dem":  # z = N Y, over d
        assert x[0] == pytest.approx(m.ybar_scale * m._yv(state)[0] / p.d)
    m.simulate(1, state=back)  # a state it continues


def test_map_args_and_the_gamma_kinds():
    p = ColumnParams(N=10)
    assert model("map", p).map_args() == (p.gamma, p.e_f, p.omega_T)
    assert model("map", p, gamma_kind="gamma_N").map_args() == (p.gamma_N, p.e_f, p.omega_T)
    assert model("map", p).map_args(gamma=2.0)[0] == 2.0
    assert model("map", p).rest_state() == (0.0, p.gamma)
    theta, v = model("map", p).orbit(5)
    assert theta.shape == v.shape == (5,)
    assert [model(n, p).gamma_kind for n in ("dem", "reduced", "hard_ball")] == \
        ["gamma", "gamma_N", "gamma_N"]
    assert model("hard_ball", p, gravity="g").gravity == p.g
    assert model("reduced", p).gravity == pytest.approx(p.g / p.N)
    with pytest.raises(ValueError, match="not simulated"):
        model("map", p).simulate(1)


def test_flight_states_start_in_flight():
    p = ColumnParams(N=3)
    Y, V = p.r + 0.5 * p.d, 0.2
    for name, options in (("dem", {}), ("reduced", {}), ("reduced", {"integrator": "verlet"}),
                          ("hard_ball", {})):
        m = model(name, p, **options)
        res = m.simulate(1, state=m.flight_state(Y, V), record=("ybar",))
        assert res.ybar[0] > m.rest_height() + 0.1 * m.ybar_scale * p.d


def test_as_model_takes_a_name_or_a_model():
    p = ColumnParams(N=3)
    m = as_model("hard_ball", p, gravity="g")
    assert as_model(m) is m and as_model(m, p.copy(N=4)).params.N == 4
    assert as_model(m, gravity="g/N").options["gravity"] == "g/N"
    assert repr(m) == "model('hard_ball', gravity='g')"
    assert math.isfinite(hash(m))


def test_model_of_a_result_recovers_its_choice_options():
    p = ColumnParams(N=3)
    for name, options in (("hard_ball", {"gravity": "g"}), ("reduced", {"integrator": "verlet"}),
                          ("reduced", {}), ("dem", {})):
        m = model(name, p, **options)
        again = model_of(m.simulate(1))
        assert again.name == name and again.params.values() == p.values()
        for key, value in options.items():
            assert again.options[key] == value
