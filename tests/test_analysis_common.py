"""tapcore.analysis.common: swept parameters, the map's sweep table and the rest flags."""

import numpy as np
import pytest

from tapcore import ColumnParams
from tapcore.analysis.common import check_param, map_table, params_for, rest_flags
from tapcore.models import model


def test_e_sets_both_restitutions_and_N_must_be_whole():
    p = params_for(ColumnParams(), "e", 0.7)
    assert (p.e_p, p.e_f) == (0.7, 0.7)
    assert params_for(ColumnParams(), "N", 4.0).N == 4
    with pytest.raises(ValueError, match="N = 4.5 is not an integer"):
        params_for(ColumnParams(), "N", 4.5)
    with pytest.raises(ValueError, match="impact map's own parameter"):
        check_param(model("dem"), "gamma")


@pytest.mark.parametrize("param,values", [("a_over_d", [0.2, 0.9]), ("f", [5.0, 30.0]),
                                          ("e", [0.6, 1.0]), ("tau_r", [0.0, 0.3]),
                                          ("N", [1, 40])])
@pytest.mark.parametrize("kind", ["gamma", "gamma_N"])
def test_map_table_rows_are_the_maps_own_arguments(param, values, kind):
    base = ColumnParams(N=7)
    table = map_table(base, param, values, kind)
    for row, v in zip(table, values):
        want = model("map", params_for(base, param, v), gamma_kind=kind).map_args()
        np.testing.assert_allclose(row, want, rtol=1e-13)


def test_rest_flags_mark_the_rest_state_only():
    m = model("dem", ColumnParams(N=3))
    samples = m.simulate(0).tap_samples
    assert rest_flags(m, samples).tolist() == [True]
    samples["ybar"] += 2e-3 * m.params.d
    assert rest_flags(m, samples).tolist() == [False]
