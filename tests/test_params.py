"""ColumnParams: defaults, derived quantities from their definitions, and clear errors."""

import math

import pytest

from tapcore import ColumnParams


def test_defaults_are_the_papers():
    p = ColumnParams()
    assert (p.N, p.tau_r, p.e_p, p.e_f, p.f, p.a_over_d) == (20, 0.4, 0.95, 0.95, 15.0, 0.5)
    assert (p.d, p.rho, p.K1, p.g) == (0.01, 1200.0, 2.8e5, 9.81)
    assert p.contact_law == "walton-braun" and p.penalty


def test_derived_quantities():
    p = ColumnParams(f=10.0, tau_r=0.4, e_f=0.95)
    assert p.m == pytest.approx(6.283e-4, rel=1e-3)  # docs/physics.md: m = 6.28e-4 kg
    assert math.sqrt(p.m / p.K1) == pytest.approx(4.74e-5, rel=1e-3)
    assert p.omega_T == pytest.approx(28.274, abs=1e-3)  # docs/physics.md's example
    assert p.K2_floor == pytest.approx(p.K1 / 0.95**2)
    assert p.gamma == pytest.approx(2 * p.a * p.omega**2 * 1.95 / p.g)
    assert p.gamma_N == pytest.approx(20 * p.gamma)
    # Isolated floor impact: force lasts (pi/2)(sqrt(m/K1) + sqrt(m/K2)).
    assert p.contact_time_floor == pytest.approx(
        0.5 * math.pi * (math.sqrt(p.m / p.K1) + math.sqrt(p.m / p.K2_floor)))


def test_stability_limit_long_chain_tends_to_two_sqrt_k_over_m():
    p = ColumnParams(N=2000, e_p=0.1, e_f=0.1)
    assert p.omega_max == pytest.approx(2 * math.sqrt(p.K1 / 0.1**2 / p.m))
    assert p.dt_stable == pytest.approx(2 / p.omega_max)
    assert ColumnParams(N=1).omega_max == pytest.approx(math.sqrt(ColumnParams().K2_floor / p.m))
    bil = ColumnParams(N=2000, contact_law="bilinear")
    assert bil.omega_max == pytest.approx(2 * math.sqrt(bil.K1 / bil.m))


@pytest.mark.parametrize("name,value,fragment", [
    ("N", 0, "[1, inf)"), ("N", 2.5, "not an integer"), ("N", -5, "outside"),
    ("e_p", 0.0, "[0.01, 1]"), ("e_f", 1.0001, "[0.01, 1]"), ("e_f", 0.005, "[0.01, 1]"),
    ("a_over_d", -0.1, "[0, inf)"),
    ("f", 0.0, "(0, inf)"), ("tau_r", -1e-3, "[0, inf)"), ("d", float("nan"), "not finite"),
    ("K1", float("inf"), "not finite"), ("g", "9.81", "not a number"),
])
def test_bad_values_name_parameter_value_and_range(name, value, fragment):
    with pytest.raises(ValueError) as err:
        ColumnParams(**{name: value})
    assert name in str(err.value) and fragment in str(err.value)
    p = ColumnParams()
    with pytest.raises(ValueError):
        setattr(p, name, value)
    assert getattr(p, name) == getattr(ColumnParams(), name)  # nothing half-set


def test_edge_values_accepted():
    p = ColumnParams(e_p=1.0, e_f=1.0, tau_r=0.0, a_over_d=0.0, N=1)
    assert p.T == pytest.approx(p.pulse_duration)


def test_unknown_parameter_and_law():
    with pytest.raises(ValueError, match="unknown"):
        ColumnParams(alpha=1)
    with pytest.raises(ValueError, match="contact_law"):
        ColumnParams(contact_law="hertz")


def test_a_pulse_shorter_than_three_contact_times_is_refused_with_its_range():
    """docs/physics.md, "Resolvable taps": f <= 1/(6 t_c), t_c the floor contact time."""
    p = ColumnParams()
    f_max = 1.0 / (6.0 * 0.5 * math.pi * math.sqrt(p.m / p.K1) * (1.0 + p.e_f))
    assert p.f_max == pytest.approx(f_max)
    assert ColumnParams(f=0.999 * f_max).f == pytest.approx(0.999 * f_max)
    with pytest.raises(ValueError) as err:
        ColumnParams(f=1e9)
    text = str(err.value)
    assert "f = 1000000000.0" in text and f"(0, {f_max:.4g}]" in text and "contact" in text


@pytest.mark.parametrize("name,value", [("f", 2000.0), ("K1", 1e5), ("d", 0.02),
                                        ("rho", 3000.0)])
def test_each_tap_parameter_gets_the_range_that_resolves_the_tap(name, value):
    p = ColumnParams(f=1000.0)
    with pytest.raises(ValueError) as err:
        setattr(p, name, value)
    assert getattr(p, name) == getattr(ColumnParams(f=1000.0), name)  # undone
    text = str(err.value)
    assert text.startswith(f"{name} = {value!r}")
    low, high = text.split("resolves the tap, ")[1].split(":")[0].strip("[]()").split(", ")
    edge = float(high if low == "0" else low)
    # the edge named is the edge: just inside it the tap resolves, just outside it does not
    inside = edge * (0.999 if name != "K1" else 1.001)
    assert getattr(ColumnParams(**{"f": 1000.0, name: inside}), name) == inside
    outside = edge * (1.001 if name != "K1" else 0.999)
    with pytest.raises(ValueError):
        ColumnParams(**{"f": 1000.0, name: outside})


def test_a_floor_at_rest_has_no_pulse_to_resolve():
    assert ColumnParams(a_over_d=0.0, f=1e6).f == 1e6


@pytest.mark.parametrize("values,fragment", [
    ({"d": 1e308}, "a scale = OverflowError"), ({"d": 1e-300}, "a scale = ZeroDivisionError"),
    ({"rho": 1e-300}, "dt_stable = 0.0"),
    ({"K1": 1e18}, "lasts 7.98e+09 contact times"), ({"tau_r": 1e20}, "lasts 9.75e+23 contact"),
])
def test_values_that_put_the_scales_out_of_floating_point_are_refused(values, fragment):
    with pytest.raises(ValueError) as err:
        ColumnParams(**values)
    assert fragment in str(err.value)
    p = ColumnParams()
    (name, value), = values.items()
    with pytest.raises(ValueError):
        setattr(p, name, value)
    assert getattr(p, name) == getattr(ColumnParams(), name)  # refused and undone
