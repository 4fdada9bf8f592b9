"""Poincare section S (eq. 15): the rest height against the DEM's equilibrium, the map's
section rebuilt from its flights, and every model's rest at the common origin."""


import numpy as np
import pytest

from tapcore import ColumnParams, models
from tapcore.analysis import poincare
from tapcore.dem import equilibrium


def test_rest_height_equals_the_dem_equilibrium_mean():
    for p in (ColumnParams(), ColumnParams(N=3, K1=1e4)):
        assert models.model("dem", p).rest_height() == pytest.approx(
            np.mean(equilibrium(p)[0]), rel=1e-14)


def test_poincare_of_a_column_without_taps_is_the_rest_point():
    sec = poincare("dem", ColumnParams(a_over_d=0.0), taps=3)
    np.testing.assert_allclose(sec.y, 0.0, atol=1e-9)
    np.testing.assert_allclose(sec.w, 0.0, atol=1e-6)
    assert sec.rest.all() and sec.points.shape == (4, 2)


def test_map_poincare_rebuilds_flights_and_rests():
    # Locked: the ball rests before every tap start (y = w = 0, flagged).
    sec = poincare("map", ColumnParams(f=10.0, a_over_d=0.02), taps=5, transient=3)
    assert sec.rest.all() and np.all(sec.y == 0) and np.all(sec.w == 0)
    # In flight the section point lies on the parabola of the last impact: the apex height
    # y + w^2/2 (in units of d and g d) is V^2/(2 g d) <= (g v_max/2 omega)^2/(2 g d).
    p = ColumnParams(f=10.0, a_over_d=0.3)
    sec = poincare("map", p, taps=30)
    fly = ~sec.rest
    assert fly.any() and np.all(sec.y[fly] >= -1e-12)
    apex = sec.y[fly] + 0.5 * sec.w[fly] ** 2
    assert np.all(apex <= (p.gamma * p.g / (2 * p.omega)) ** 2 / (2 * p.g * p.d) * 1.0001
                  / (1 - p.e_f) ** 2)


@pytest.mark.parametrize("model", ["map", "hard_ball", "reduced", "dem"])
def test_every_model_without_taps_sits_at_the_common_origin(model):
    """Common units: with a = 0 every model's section is the rest point (0, 0) within the soft
    models' start offset (the reduced ball starts at the DEM's mean, not its own equilibrium)."""
    p = ColumnParams(N=5, a_over_d=0.0)
    sec = poincare(model, p, taps=4)
    assert np.all(np.abs(sec.y) < 1e-3) and np.all(np.abs(sec.w) < 1e-2)
    assert sec.rest.all()
