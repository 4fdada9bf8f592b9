"""tapcore.presets: the stepped models' stability limits, default steps and named presets."""

import math

import pytest

from tapcore import ColumnParams, presets
from tapcore.presets import dt_default, dt_stable, paper_dt, preset_dt
from tapcore.reduced import reduced_model, simulate_reduced


def test_paper_preset_is_the_papers_step():
    p = ColumnParams()
    assert preset_dt(p, "paper") == pytest.approx(1e-3 * math.sqrt(p.m / p.K1), rel=1e-15)
    assert preset_dt(p, "paper", "reduced") == pytest.approx(
        1e-3 * math.sqrt(p.N**2 * p.m / p.K1), rel=1e-15)
    assert paper_dt(p) == preset_dt(p, "paper")


def test_interactive_preset_follows_the_stability_limit():
    # A stiff unloading spring (e = 0.05, K2 = 400 K1) shrinks dt_stable; the preset follows it
    # and stays stable where a step set from K1 alone would not.
    soft, stiff = ColumnParams(), ColumnParams(e_p=0.05, e_f=0.05)
    for p in (soft, stiff):
        dt = preset_dt(p, "interactive")
        assert dt == pytest.approx(presets.DEM_FRACTIONS["interactive"] * p.dt_stable)
        assert dt < p.dt_stable
    assert preset_dt(stiff, "interactive") < 0.1 * preset_dt(soft, "interactive")
    assert preset_dt(soft, "interactive", "reduced") == pytest.approx(
        presets.REDUCED_INTERACTIVE * reduced_model(soft).dt_stable)


def test_default_is_the_models_own_choice_and_bad_names_are_refused():
    p = ColumnParams()
    assert preset_dt(p, "default") is None and preset_dt(p, "default", "reduced") is None
    assert presets.NAMES[0] == "default" and set(presets.NAMES[1:]) == set(presets.DEM_FRACTIONS)
    with pytest.raises(ValueError, match="preset = 'fast'"):
        preset_dt(p, "fast")
    with pytest.raises(ValueError, match="model = 'map'"):
        preset_dt(p, "paper", "map")


def test_the_reduced_balls_limit_is_N_times_one_spheres_on_the_floor():
    p = ColumnParams(N=20)
    assert dt_stable(p, "reduced") == pytest.approx(2 * math.sqrt(p.N**2 * p.m / p.K2_floor))
    assert dt_stable(p, "reduced") == pytest.approx(p.N * p.copy(N=1).dt_stable)
    assert reduced_model(p).dt_stable == dt_stable(p, "reduced")
    assert reduced_model(p).dt_default == dt_default(p, "reduced")
    assert dt_default(p, "reduced") == presets.INTERACTIVE * dt_stable(p, "reduced")
    res = simulate_reduced(p, 1, integrator="verlet")
    assert 0.8 * dt_default(p, "reduced") < res.stats["dt"] <= dt_default(p, "reduced")


def test_dem_default_step_is_columnparams_dt_default():
    for law in ("walton-braun", "bilinear"):
        p = ColumnParams(contact_law=law, e_p=0.6)
        assert p.dt_default == dt_default(p) == preset_dt(p, "interactive")


def test_law_b_default_step_shrinks_with_eps_and_keeps_the_energy_balance():
    from tapcore import simulate_dem

    base = ColumnParams(contact_law="bilinear", e_p=0.95, e_f=0.95)
    frac = presets.INTERACTIVE
    assert base.dt_default == pytest.approx(frac * base.dt_stable)  # unchanged at e = 0.95
    residuals = []
    for e in (0.05, 0.7):
        p = ColumnParams(N=10, e_p=e, e_f=e, contact_law="bilinear", tau_r=0.02)
        assert p.dt_default == pytest.approx(frac * p.dt_stable * (base.eps_max / p.eps_max))
        residuals.append(simulate_dem(p, 1).stats["energy_residual"])
    # The step unscaled by EPS_REF/eps (0.05 dt_stable) left the e = 0.05 column a residual of
    # 0.116; the scaled one keeps it below 2e-3.
    assert max(residuals) < 2e-3
