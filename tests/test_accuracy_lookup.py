"""tapcore.accuracy.lookup: the shipped report read back, and the errors it predicts."""

import math

import pytest

from tapcore import ColumnParams
from tapcore.accuracy import lookup
from tapcore.accuracy import report as acc_report
from tapcore.presets import DEM_FRACTIONS, REDUCED_FRACTIONS

LAWS = ("walton-braun", "bilinear")


def _fake_report():
    rows = [{"dt_over_stable": x, "first_tap": 0.5 * x**2, "dt": x} for x in (0.01, 0.1, 1.0)]
    return {"settings": {"N": 20},
            "dem": [{"case": c, "law": law, "reference": {"first_tap": 1e-9},
                     "rows": [dict(r, first_tap=r["first_tap"] * k) for r in rows]}
                    for c, k in (("fig1", 1.0), ("fig2", 3.0)) for law in LAWS]}


def test_estimate_error_interpolates_the_report_log_log():
    p = ColumnParams()
    rep = _fake_report()
    est = lookup.estimate_error(p, 0.1 * p.dt_stable, report=rep)
    assert est["error"] == pytest.approx(3 * 0.5 * 0.1**2)  # the worse case (fig2)
    mid = lookup.estimate_error(p, math.sqrt(0.1 * 0.01) * p.dt_stable, report=rep)
    assert mid["error"] == pytest.approx(3 * 0.5 * 0.1 * 0.01, rel=1e-9)  # a power law is exact
    assert not mid["extrapolated"]
    assert mid["resolved"] == {"fig1": True, "fig2": True}
    assert lookup.estimate_error(p, 1e-4 * p.dt_stable, report=rep)["extrapolated"]


def test_presets_agree_with_the_committed_report():
    # The presets are read off assets/accuracy/accuracy.json: at most the measured fraction,
    # and not needlessly smaller (within a factor 2).
    pr = acc_report.choose_presets(lookup.load_report())
    dem = min(pr["interactive_fraction_measured"].values())
    assert 0.5 * dem <= DEM_FRACTIONS["interactive"] <= dem
    red = pr["reduced_interactive_fraction_measured"]
    assert 0.5 * red <= REDUCED_FRACTIONS["interactive"] <= red


def test_the_shipped_report_loads_and_missing_ones_say_how_to_make_them(tmp_path):
    rep = lookup.load_report()
    assert {s["law"] for s in rep["dem"]} == set(LAWS)
    curves = lookup.work_precision_curves(rep)
    assert {c["model"] for c in curves} == {"dem", "reduced"}
    with pytest.raises(FileNotFoundError, match="tapcore accuracy"):
        lookup.load_report(tmp_path / "missing.json")
    exact = lookup.estimate_error(ColumnParams(), None, rep, model="reduced")
    assert exact["error"] == 0.0
