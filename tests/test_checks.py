"""tapcore.checks: the one integer, number and choice check every module uses."""

import math

import numpy as np
import pytest

from tapcore import ColumnParams, checks


@pytest.mark.parametrize("value", [3, np.int64(3), 3.0, np.float32(3.0)])
def test_whole_numbers_are_integers(value):
    assert checks.integer("n", value, 0) == 3
    assert type(checks.integer("n", value, 0)) is int


@pytest.mark.parametrize("value,fragment", [
    (2.5, "n = 2.5 is not an integer; allowed range [0, inf)"),
    (True, "is not an integer"), ("3", "is not an integer"), (math.nan, "is not an integer"),
    (math.inf, "is not an integer"), (-1, "n = -1 is outside the allowed range [0, inf)"),
])
def test_integer_refusals_name_the_value_and_the_range(value, fragment):
    with pytest.raises(ValueError) as err:
        checks.integer("n", value, 0)
    assert fragment in str(err.value)


def test_integer_upper_bound():
    assert checks.integer("k", 5, 1, 5) == 5
    with pytest.raises(ValueError, match=r"k = 6 is outside the allowed range \[1, 5\]"):
        checks.integer("k", 6, 1, 5)


@pytest.mark.parametrize("kw,value,ok", [
    ({"lo": 0, "lo_open": True}, 0.0, False), ({"lo": 0}, 0.0, True),
    ({"lo": 0, "hi": 1, "hi_open": True}, 1.0, False), ({"lo": 0, "hi": 1}, 1.0, True),
    ({}, -1e300, True), ({"lo": 0}, math.nan, False), ({"lo": 0}, "1", False),
    ({"lo": 0}, False, False),
])
def test_number_ranges(kw, value, ok):
    if ok:
        assert checks.number("x", value, **kw) == value
    else:
        with pytest.raises(ValueError, match="x = "):
            checks.number("x", value, **kw)


def test_range_text():
    assert checks.allowed_range(0, 1, lo_open=True) == "(0, 1]"
    assert checks.allowed_range(None, None) == "(-inf, inf)"
    assert checks.allowed_range(1) == "[1, inf)"


def test_choice_lists_the_allowed_values():
    assert checks.choice("law", "a", ("a", "b")) == "a"
    with pytest.raises(ValueError, match=r"law = 'c' is not one of \('a', 'b'\)"):
        checks.choice("law", "c", ("a", "b"))


@pytest.mark.parametrize("value, text", [(np.float64(-1.5), "x = -1.5 is outside"),
                                         (np.int64(-2), "x = -2 is outside"),
                                         (np.float64("nan"), "x = nan is not finite")])
def test_a_numpy_scalar_reads_as_its_plain_number(value, text):
    with pytest.raises(ValueError, match=text):
        checks.number("x", value, 0)


def test_the_map_and_the_analysis_name_a_bad_numpy_value_plainly():
    from tapcore import impact_map_orbit
    from tapcore.analysis.lyapunov import lyapunov

    with pytest.raises(ValueError, match=r"^gamma = -1\.0 is outside the allowed range"):
        impact_map_orbit(np.float64(-1.0), 0.9, 4.0, 10)
    with pytest.raises(ValueError, match=r"^delta0 = 2\.0 is outside the allowed range \(0, 1\]"):
        lyapunov("dem", ColumnParams(N=2), n=2, delta0=np.float64(2.0))


def test_a_0d_array_counts_as_the_number_it_holds():
    assert checks.integer("n", np.array(3), 0) == 3
    assert checks.number("x", np.array(0.5), 0, 1) == 0.5
    with pytest.raises(ValueError, match=r"n = 2.5 is not an integer"):
        checks.integer("n", np.array(2.5), 0)
    p = ColumnParams(N=np.array(4), e=np.array(0.9))
    assert (type(p.N), type(p.e_p)) == (int, float) and (p.N, p.e_f) == (4, 0.9)


@pytest.mark.parametrize("bad", [None, {"N": 3}, "x", ColumnParams])
def test_every_run_refuses_params_that_are_not_a_column_params(bad):
    from tapcore import iter_dem, simulate_dem, simulate_hard_ball, simulate_reduced
    from tapcore.reduced import iter_reduced
    for run in (simulate_dem, iter_dem, simulate_reduced, iter_reduced, simulate_hard_ball):
        with pytest.raises(ValueError, match="params must be a ColumnParams, got "):
            run(bad, 1)


@pytest.mark.parametrize("kw,fragment", [
    ({"gamma": math.inf}, "gamma = inf is not finite"),
    ({"v0": math.nan}, "v0 = nan is outside the allowed range"),
    ({"theta0": math.inf, "v0": 1.0}, "theta0 = inf is outside the allowed range [0, omega_T)"),
])
def test_the_maps_exponent_refuses_the_starts_its_orbit_refuses(kw, fragment):
    from tapcore.analysis import lyapunov
    with pytest.raises(ValueError) as err:
        lyapunov("map", ColumnParams(), n=10, **kw)
    assert fragment in str(err.value)


@pytest.mark.parametrize("seed", ["x", 1.5, -1])
def test_a_seed_that_is_not_a_whole_number_is_refused_before_any_run(seed):
    from tapcore.analysis import lyapunov
    with pytest.raises(ValueError, match="seed = .* (is not an integer|is outside)"):
        lyapunov("reduced", ColumnParams(), n=2, transient=0, seed=seed)
