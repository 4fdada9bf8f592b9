"""tapcore.analysis.seeds: states on the map's period-1 orbits, for every simulated model."""

import math

import pytest

from tapcore import ColumnParams
from tapcore.analysis import period1_state
from tapcore.analysis.seeds import period1_takeoff
from tapcore.models import model


def test_takeoff_is_the_maps_period1_point():
    p = ColumnParams(N=1, f=10.0, a_over_d=0.2)
    theta, V = period1_takeoff("hard_ball", p)
    gamma, e, omega_T = model("map", p, gamma_kind="gamma_N").map_args()
    assert math.cos(theta) == pytest.approx(omega_T * (1 - e) / gamma)
    assert V == pytest.approx((p.g / p.N) * omega_T / (2 * p.omega))
    with pytest.raises(ValueError, match="no period-1 orbit m = 50"):
        period1_takeoff("hard_ball", p, 50)


@pytest.mark.parametrize("name,options", [("dem", {}), ("reduced", {}),
                                          ("reduced", {"integrator": "verlet"}),
                                          ("hard_ball", {}), ("hard_ball", {"gravity": "g"})])
def test_a_seed_is_a_state_the_model_continues_in_flight(name, options):
    p = ColumnParams(N=3, f=10.0, a_over_d=0.3)
    m = model(name, p, **options)
    state = period1_state(m)
    res = m.simulate(1, state=state, record=("ybar",))
    assert res.ybar[0] > m.rest_height() + 0.1 * m.ybar_scale * p.d  # it starts in flight
    with pytest.raises(ValueError, match="simulated models"):
        period1_state("map", p)
