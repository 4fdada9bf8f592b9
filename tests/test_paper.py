"""`tapcore paper`: the paper's claims C1-C8 with verdicts from runs."""

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tapcore.paper import build_report, measures, plan, verdicts
from tapcore.paper import claims as claims_mod
from tapcore.paper.report import main

ROOT = Path(__file__).resolve().parent.parent


def _cli(*args, cwd=None):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run([sys.executable, "-m", "tapcore.cli", "paper", *args], cwd=cwd,
                          env=env, capture_output=True, text=True, timeout=900, check=False)


@pytest.mark.parametrize("content", [None, "{not json", json.dumps({"claims": {}}),
                                     (ROOT / "assets" / "accuracy" / "accuracy.json")])
def test_replot_of_a_missing_or_foreign_file_says_what_it_expected(tmp_path, capsys, content):
    path = tmp_path / "report.json"
    if isinstance(content, Path):
        path = content
    elif content is not None:
        path.write_text(content)
    assert main(["--replot", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "expected a `tapcore paper` report" in err and str(path) in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("spoil", ["C1 evidence empty", "C3 evidence a string", "no settings"])
def test_replot_of_a_report_with_spoilt_evidence_names_what_is_wrong(tmp_path, capsys, spoil):
    report = json.loads((ROOT / "assets" / "paper" / "paper.json").read_text())
    if spoil == "no settings":
        del report["settings"]
    else:
        report["claims"][spoil[:2]]["evidence"] = {} if "empty" in spoil else "x"
    path = tmp_path / "report.json"
    path.write_text(json.dumps(report))
    assert main(["--replot", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert (f"claim {spoil[:2]}: its evidence is not" in err if "evidence" in spoil
            else 'it has no "settings"' in err)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("args,fragment", [
    (["--out", "FILE"], "--out FILE: a file is there"),
    (["--quick", "--claims", "C1", "--dem-option", "integrator=bogus"],
     "integrator = 'bogus' is not one of"),
    (["--quick", "--claims", "C1", "--dem-option", "dt=-1"], "dt = -1 is outside"),
])
def test_bad_output_or_dem_option_is_refused_before_any_run(tmp_path, capsys, args, fragment):
    (tmp_path / "FILE").write_text("")
    args = [str(tmp_path / a) if a == "FILE" else a for a in args]
    out = [] if "--out" in args else ["--out", str(tmp_path / "out")]
    assert main(args + out + ["--no-progress"]) == 2
    assert fragment.replace("FILE", str(tmp_path / "FILE")) in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_unknown_claim_is_refused(capsys):
    assert main(["--claims", "C1,C9"]) == 2
    assert "['C9'] not among" in capsys.readouterr().err


def test_a_failed_run_makes_its_claim_not_computed_with_the_reason(monkeypatch):
    # A tap that drives a sphere through the floor (penalty off): the DEM refuses it.
    bad = {"N": 20, "a_over_d": 5.0, "f": 200.0, "K1": 1e5, "penalty": False, "tau_r": 0.01}
    stub = claims_mod.Claim(
        "C8", "a claim whose run fails", lambda p, s: p.want(bad, 1),
        lambda p, s: p.run(bad).ybar)
    monkeypatch.setitem(claims_mod.CLAIMS, "C8", stub)
    report = build_report(plan.QUICK, ["C8"], log=lambda m: None, progress=False)
    c8 = report["claims"]["C8"]
    assert c8["verdict"] == verdicts.NOT_COMPUTED
    assert c8["reason"].startswith("SimulationError") and "passed through" in c8["reason"]
    assert c8["command"] == "tapcore paper --quick --claims C8"
    others = [report["claims"][k] for k in claims_mod.CLAIMS if k != "C8"]
    assert all(c["verdict"] == verdicts.NOT_COMPUTED and c["reason"].startswith("not selected")
               for c in others)


def test_ordering_measure():
    codes = [0, 0, 1, 3, 3]
    assert measures.ordering([1, 2, 3, 4, 5], codes)["fraction"] == 1.0
    assert measures.ordering([5, 4, 3, 2, 1], codes)["fraction"] == 0.0
    assert measures.ordering([1, 1, 1, 1, 1], codes)["fraction"] == 0.5
    one = measures.ordering([1, 2, 5, 3, 4], codes)  # the periodic cell above both chaotic
    assert one["discordant"] == 2 and one["pairs"] == 8
    assert one["fraction"] == pytest.approx(6 / 8)


def test_parting_rate_of_an_exponential_separation():
    k = np.arange(12)
    a = np.zeros(12)
    b = 1e-6 * np.exp(1.5 * k) * 0.01  # in m, d = 0.01 m: 1e-6 d e^(1.5 k)
    out = measures.parting(a, b, 0.01)
    assert out["growth_per_tap"] == pytest.approx(1.5, rel=1e-9)
    assert out["first_1d"] == math.ceil(math.log(1e6) / 1.5)
    assert out["first_perceptible"] == math.ceil(math.log(1e5) / 1.5)


def test_windows_of_a_class_sequence():
    w = measures.windows([1, 2, 3, 4, 5, 6], ["chaotic", "periodic", "periodic", "chaotic",
                                              "periodic", "rest"], [0, 2, 4, 0, 3, 1])
    assert w == [{"from": 2.0, "to": 3.0, "periods": [2, 4]},
                 {"from": 5.0, "to": 6.0, "periods": [1, 3]}]


def test_c1_needs_period_one_over_a_hundred_taps():
    ev = {"kind": "rest", "period": 1, "taps": 100, "rise_mean": 4.2, "rise_spread": 0.04}
    assert verdicts.c1(ev)[0] == verdicts.HOLDS
    assert verdicts.c1({**ev, "taps": 30})[0] == verdicts.PART
    assert verdicts.c1({**ev, "kind": "periodic", "period": 2})[0] == verdicts.NOT
    # the step-free figures of the column's own state are reported beside, not judged
    sf = {"state_step_median": 0.0088, "ybar_step_max": 1.2e-4, "tangent": 132.5}
    verdict, text = verdicts.c1({**ev, "tol": 1e-3, "step_free": sf})
    assert verdict == verdicts.HOLDS and "does not repeat" in text and "+132" in text


def test_c4_names_the_grouping_that_orders_better():
    def o(x):
        return {"fraction": x, "pairs": 10, "discordant": 0}
    studies = {"gamma": o(1.0), "a/d": o(1.0)}
    ev = {"orderings": {"atlas": {"gamma": o(0.96), "a/d": o(0.8), "speed": o(1.0)},
                        "s1": studies, "s2": studies}}
    verdict, text = verdicts.c4(ev)
    assert verdict == verdicts.NOT and "speed orders them best" in text
    ev["orderings"]["atlas"]["speed"] = o(0.9)
    assert verdicts.c4(ev)[0] == verdicts.PART
    ev["orderings"]["atlas"]["gamma"] = o(1.0)
    assert verdicts.c4(ev)[0] == verdicts.HOLDS


def test_c7_holds_only_if_the_paper_closure_agrees_on_the_longer_window_too():
    match = {"s1": {"dem": [2], "reduced": [2]}}
    ev = {"atlas_source": "runs", "closures": {"paper": {
        "agreement": 0.85, "agreement_regular_irregular": 0.9, "agreement_stored_labels": 0.85,
        "studies": match}}}
    assert verdicts.c7(ev)[0] == verdicts.HOLDS
    ev["long_window"] = {"samples": 300, "dem_changed": 1,
                         "closures": {"paper": {"agreement": 0.6, "changed": 4}}}
    verdict, text = verdicts.c7(ev)
    assert verdict == verdicts.PART
    assert ("read on 300 tap samples instead, the DEM changes class in 1 cell, the closures in "
            "4, and they agree with the DEM in 60%") in text
    ev["long_window"]["closures"]["paper"]["agreement"] = 0.9
    assert verdicts.c7(ev)[0] == verdicts.HOLDS


def test_c7_long_window_counts_changes_and_agreement_per_closure(monkeypatch):
    """``_long_window`` classifies every atlas cell again on ``c7_long`` samples: here the DEM
    changes class at the first cell, the column ball at the first two."""
    from types import SimpleNamespace

    first, second = plan.ATLAS[0], plan.ATLAS[1]

    def cls(_plan, _s, pt, t, n, model="dem", closure="paper"):
        assert (t, n) == (40, 300)
        if model == "dem":
            kind = "chaotic" if pt == first else "rest"
        else:
            kind = "quasi-periodic" if closure == "column" and pt in (first, second) else "rest"
        return SimpleNamespace(kind=kind)

    monkeypatch.setattr(claims_mod, "_cls", cls)
    dem = ["rest"] * 36
    closures = {"paper": {"kinds": ["rest"] * 36}, "column": {"kinds": ["rest"] * 36}}
    out = claims_mod._long_window(None, SimpleNamespace(c7_long=300), 40, dem, closures)
    assert out["samples"] == 300 and out["dem_changed"] == 1
    assert out["closures"]["paper"] == {"kinds": ["rest"] * 36, "agreement": 35 / 36,
                                        "changed": 0}
    assert out["closures"]["column"]["changed"] == 2
    assert out["closures"]["column"]["agreement"] == 34 / 36


def test_the_dems_atlas_classes_do_not_depend_on_verlets_step():
    """The atlas run again by the exact integrator (no step) has the Verlet atlas's class in all
    but the borderline cells of the 0-1 test; C7 reports that agreement and each closure's
    against both runs."""
    exact = claims_mod.shipped_exact_atlas()
    dem = [c["kind"] for c in claims_mod.shipped_atlas()["cells"]]
    assert len(exact["kinds"]) == len(dem) == 36 and "'exact'" in exact["source"]
    differ = [i for i, (a, b) in enumerate(zip(exact["kinds"], dem)) if a != b]
    assert len(differ) <= 3, differ
    for i in differ:  # a class that changes with the integrator is a borderline one
        K = claims_mod.shipped_atlas()["cells"][i]["K"]
        assert K is not None and 0.2 < K < 0.8, (i, K)
    closures = {"column": {"kinds": exact["kinds"]}, "paper": {"kinds": ["chaotic"] * 36}}
    ev = claims_mod._dem_against_itself(exact["transient"], exact["keep"], dem, closures)
    assert ev["agreement_with_dem"] == 1 - len(differ) / 36
    assert ev["closures"]["column"] == 1.0
    assert ev["closures"]["paper"] == exact["kinds"].count("chaotic") / 36
    assert "without a step (exact integrator) has its own class in" in verdicts._itself(ev)
    other = claims_mod._dem_against_itself(exact["transient"] + 1, exact["keep"], dem, closures)
    assert "not compared" in verdicts._itself(other) and "kinds" not in other


@pytest.mark.slow
def test_quick_report_judges_every_claim_and_replots(tmp_path):
    out = tmp_path / "quick"
    run = _cli("--quick", "--out", str(out), "--no-progress")
    assert run.returncode == 0, run.stderr[-3000:]
    report = json.loads((out / "paper.json").read_text())
    assert set(report["claims"]) == {f"C{i}" for i in range(1, 9)}
    for key, c in report["claims"].items():
        assert c["verdict"] in (verdicts.HOLDS, verdicts.PART, verdicts.NOT), (key, c)
        assert c["evidence"] and c["command"].startswith("tapcore paper --quick")
    page = (out / "paper.md").read_text()
    assert "| C8 |" in page and "![Fig. 1" in page
    assert all((out / f"fig{i}.png").stat().st_size > 10_000 for i in range(1, 6))
    # the numbers come from the runs: Fig. 1's column rises ~4 d, the atlas' best grouping
    c1 = report["claims"]["C1"]["evidence"]
    assert 3.5 < c1["rise_mean"] < 5.0
    # without a step the column's state at the tap starts is no fixed point (far above
    # round-off), though its mass centre repeats within the classification's tolerance
    sf = c1["step_free"]
    assert sf["state_step_min"] > 1e-6 and sf["ybar_step_max"] < c1["tol"] and sf["tangent"] > 0
    again = _cli("--replot", str(out / "paper.json"), "--out", str(tmp_path / "re"))
    assert again.returncode == 0, again.stderr[-3000:]
    re = json.loads((tmp_path / "re" / "paper.json").read_text())
    assert {k: c["verdict"] for k, c in re["claims"].items()} == \
        {k: c["verdict"] for k, c in report["claims"].items()}
