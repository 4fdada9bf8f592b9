"""tapcore.accuracy.report: the preset rule, a tiny report end to end, and its files."""

from dataclasses import replace

import pytest

from tapcore import ColumnParams
from tapcore import accuracy as acc

LAWS = ("walton-braun", "bilinear")


def test_interactive_rule_takes_the_largest_step_with_every_finer_one_passing():
    def study(law, ref_change, errs):
        rows = [{"dt_over_stable": x, "dt": x, "pulse": pu, "first_tap": ft,
                 "wall_per_tap": 1 / x, "energy_residual": 0.0} for x, pu, ft in errs]
        return {"case": "fig1", "law": law, "dt_stable": 1.0, "paper_dt": 1e-3, "rows": rows,
                "reference": {"first_tap": ref_change}}
    resolved = [(0.2, 5e-4, 2e-3), (0.1, 2e-3, 5e-4), (0.05, 1e-4, 4e-4), (0.02, 1e-5, 1e-4)]
    report = {"dem": [study("walton-braun", 1e-6, resolved),
                      study("bilinear", 1e-2, resolved)],  # first tap not resolved there
              "reduced": []}
    got = acc.choose_presets(report)["interactive_fraction_measured"]
    # law A: 0.2 fails the first tap, 0.1 fails the pulse, 0.05 and finer pass everything
    assert got["walton-braun"] == 0.05
    # law B: only the pulse counts, and 0.1 fails it, so 0.05 again (0.2 passes alone: ignored)
    assert got["bilinear"] == 0.05


@pytest.fixture(scope="module")
def tiny_report():
    s = replace(acc.QUICK, N=3, steps=(10, 100), reduced_steps=(30,), restitution_steps=(10,),
                horizon_taps=1, horizon_steps=(10,), stats_taps=4, stats_transient=1,
                stats_steps=(10,), stats_ref=20, ref_steps=2000)
    return acc.build_report(s, log=lambda m: None)


def test_tiny_report_reference_is_converged_and_law_a_errors_fall(tiny_report):
    rep = tiny_report
    for study in rep["dem"]:
        if study["law"] != "walton-braun":
            continue
        errs = [r["first_tap"] for r in sorted(study["rows"], key=lambda r: -r["dt"])]
        assert errs[0] > 10 * errs[-1]
        assert study["reference"]["first_tap"] < 0.1 * min(errs)
    for rs in rep["restitution"]:
        assert rs["exact"] < 1e-8 < rs["dem"][0]["error"]
    assert "interactive preset" in rep["verdict"]
    assert "t_c/10" in acc.table(rep)


def test_report_files_load_back_for_the_app(tiny_report, tmp_path):
    paths = acc.write_report(tiny_report, tmp_path)
    assert {p.name for p in paths} == {"accuracy.json", "accuracy.txt", "accuracy.png"}
    assert (tmp_path / "accuracy.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rep = acc.load_report(tmp_path / "accuracy.json")
    p = ColumnParams(N=3)
    study = next(d for d in rep["dem"] if d["case"] == "fig1" and d["law"] == p.contact_law)
    row = study["rows"][0]
    est = acc.estimate_error(p, row["dt_over_stable"] * p.dt_stable, report=rep)
    assert est["cases"]["fig1"] == pytest.approx(row["first_tap"], rel=1e-9)
    curves = acc.work_precision_curves(rep)
    assert {c["integrator"] for c in curves} == {"verlet", "exact"}
    assert all(len(c["dt"]) == len(c["first_tap"]) for c in curves)
    with pytest.raises(FileNotFoundError, match="tapcore accuracy"):
        acc.load_report(tmp_path / "missing.json")
