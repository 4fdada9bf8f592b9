"""tapcore.options: the models' option values and the reduced model's integrator rule."""

import pytest

from tapcore.options import GRAVITIES, INTEGRATORS, Step, reduced_integrator


def test_defaults_come_first():
    assert INTEGRATORS[0] == "exact" and GRAVITIES[0] == "g/N"


def test_a_step_means_verlet_and_exact_refuses_one():
    assert reduced_integrator(None, None) == "exact"
    assert reduced_integrator(None, 1e-6) == "verlet"
    assert reduced_integrator("verlet", None) == "verlet"
    with pytest.raises(ValueError, match="exact integrator takes no step"):
        reduced_integrator("exact", 1e-6)
    with pytest.raises(ValueError, match="integrator = 'rk4' is not one of"):
        reduced_integrator("rk4", None)


def test_a_step_is_a_positive_number_or_none():
    assert Step().check("dt", None) is None and Step().check("dt", 1e-6) == 1e-6
    for bad in (0.0, -1.0, "1e-6"):
        with pytest.raises(ValueError, match="dt = "):
            Step().check("dt", bad)
