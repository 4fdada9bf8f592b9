"""The report: every study, the presets the measurements support, the verdict and the table, and
the files (``accuracy.json``, ``accuracy.txt``, ``accuracy.png``)."""

from __future__ import annotations

import itertools
import json
import math
import os
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np

from ..presets import DEM_FRACTIONS as PRESETS
from ..presets import REDUCED_FRACTIONS as REDUCED_PRESETS
from .lookup import INTERACTIVE_TOL, REPORT_JSON, resolves_first_tap
from .studies import (
    CASES,
    LAWS,
    Settings,
    dem_study,
    horizon_study,
    reduced_study,
    restitution_study,
    stats_study,
    warm_up,
)


def build_report(s: Settings, log=print) -> dict:
    t0 = time.perf_counter()
    warm_up()
    log(f"accuracy report ({s.name}): N = {s.N}, {s.taps} tap(s) per run")
    report = {"settings": asdict(s), "dem": [], "reduced": [], "restitution": [],
              "horizon": [], "statistics": []}
    for case in CASES:
        for law in LAWS:
            report["dem"].append(dem_study(case, law, s, log))
            report["reduced"].append(reduced_study(case, law, s, log))
    for law in LAWS:
        report["restitution"].append(restitution_study(law, s))
        report["horizon"].append(horizon_study(law, s, log))
        report["statistics"].append(stats_study(law, s, log))
    report["presets"] = choose_presets(report)
    report["exact_speedup"] = exact_speedup(report)
    report["wall_s"] = time.perf_counter() - t0
    report["machine"] = {"cpus": os.cpu_count(), "load_1min": os.getloadavg()[0]}
    report["verdict"] = verdict(report)
    return report


def choose_presets(report: dict) -> dict:
    """Per law, the largest ``dt/dt_stable`` such that it and every finer step kept the error
    below ``INTERACTIVE_TOL``: the launch (pulse) error in every case, and the whole first tap's
    error in every case whose reference resolves it (``resolves_first_tap``).  The preset is the
    smaller of the two laws' values, rounded down.  Also what the presets gave in each case."""
    measured = {}
    for law in LAWS:
        worst = math.inf
        for study in (d for d in report["dem"] if d["law"] == law):
            keys = ["pulse"] + (["first_tap"] if resolves_first_tap(study) else [])
            worst = min(worst, _largest_passing(study["rows"], keys))
        measured[law] = worst
    reduced = min((_largest_passing(st["rows"][1:], ["first_tap"]) for st in report["reduced"]),
                  default=0.0)
    out = {"interactive_fraction_measured": measured,
           "interactive_fraction": PRESETS["interactive"],
           "reduced_interactive_fraction_measured": reduced,
           "reduced_interactive_fraction": REDUCED_PRESETS["interactive"], "cases": []}
    for study in report["dem"]:
        rows = study["rows"]
        out["cases"].append({
            "case": study["case"], "law": study["law"],
            "first_tap_resolved": resolves_first_tap(study),
            "interactive": _at(rows, PRESETS["interactive"] * study["dt_stable"]),
            "paper": _at(rows, study["paper_dt"])})
    return out


def _largest_passing(rows, keys) -> float:
    bad = [r["dt_over_stable"] for r in rows if any(r[k] >= INTERACTIVE_TOL for k in keys)]
    limit = min(bad) if bad else math.inf
    return max((r["dt_over_stable"] for r in rows if r["dt_over_stable"] < limit), default=0.0)


def _at(rows, dt) -> dict:
    """Error and cost at ``dt``, log-log interpolated between the measured steps."""
    rows = sorted(rows, key=lambda r: r["dt"])
    x = np.log([r["dt"] for r in rows])
    out = {"dt": dt}
    for key in ("first_tap", "pulse", "wall_per_tap", "energy_residual"):
        y = np.log(np.maximum([r[key] for r in rows], 1e-300))
        out[key] = float(np.exp(np.interp(math.log(dt), x, y)))
    return out


def exact_speedup(report: dict) -> list:
    """Per case: the exact reduced integrator's cost against Verlet's at its finest step (whose
    error it beats by orders), and Verlet's cost to reach 1e-4 d (interpolated)."""
    out = []
    for study in report["reduced"]:
        exact = study["rows"][0]
        verlet = sorted(study["rows"][1:], key=lambda r: r["dt"])
        if not verlet:
            continue
        fine = verlet[0]
        need = _cost_for(verlet, 1e-4)
        out.append({"case": study["case"], "law": study["law"],
                    "exact_wall_per_tap": exact["wall_per_tap"],
                    "verlet_finest_error": fine["first_tap"],
                    "verlet_finest_wall_per_tap": fine["wall_per_tap"],
                    "speedup_vs_finest": fine["wall_per_tap"] / exact["wall_per_tap"],
                    "verlet_wall_for_1e-4": need,
                    "speedup_at_1e-4": None if need is None else need / exact["wall_per_tap"]})
    return out


def _cost_for(rows, tol) -> float | None:
    """Verlet's wall per tap at error ``tol`` (log-log interpolation; None if not bracketed)."""
    pts = sorted((r["first_tap"], r["wall_per_tap"]) for r in rows if r["first_tap"] > 0)
    for (e1, w1), (e2, w2) in itertools.pairwise(pts):
        if e1 <= tol <= e2:
            f = math.log(tol / e1) / math.log(e2 / e1)
            return float(math.exp(math.log(w1) + f * math.log(w2 / w1)))
    return None


def verdict(report: dict) -> str:
    pr = report["presets"]
    lines = []
    f_int = pr["interactive_fraction"]
    meas = ", ".join(f"{law} {x:.3g}" for law, x in pr["interactive_fraction_measured"].items())
    lines.append(f"interactive preset: dt = {f_int:g} dt_stable.  Largest measured dt/dt_stable "
                 f"with it and every finer step below {INTERACTIVE_TOL:g} d (launch error in "
                 f"every case, first-tap error where the reference resolves it): {meas}")
    lines.append(f"reduced model (Verlet): interactive dt = {pr['reduced_interactive_fraction']:g} "
                 f"of its dt_stable (measured {pr['reduced_interactive_fraction_measured']:.3g}); "
                 f"its exact integrator beats it everywhere (below)")
    for c in pr["cases"]:
        i, p_ = c["interactive"], c["paper"]
        note = "" if c["first_tap_resolved"] else " [first tap not resolved by the reference]"
        lines.append(f"  {c['case']} {c['law']}: interactive {i['first_tap']:.2g} d over the "
                     f"first tap, {i['pulse']:.2g} d over the pulse, {i['wall_per_tap']:.3g} "
                     f"s/tap; paper {p_['first_tap']:.2g} d / {p_['pulse']:.2g} d, "
                     f"{p_['wall_per_tap']:.3g} s/tap "
                     f"({p_['wall_per_tap'] / i['wall_per_tap']:.0f}x the cost){note}")
    lines.append("measured order of the DEM's launch (pulse) error in dt, above 10x the "
                 "reference's own change:")
    for d in report["dem"]:
        lines.append(f"  {d['case']} {d['law']}: {_order(d, 'pulse'):.2f}")
    lines.append("reference (paper step / 8) against its own half step:")
    for d in report["dem"]:
        conv = d["reference"]
        smallest = min(r["first_tap"] for r in d["rows"])
        gr = conv["growth"]
        lines.append(f"  {d['case']} {d['law']}: changes by {conv['first_tap']:.2g} d over the "
                     f"tap, {conv['pulse']:.2g} d over the pulse (interpolation "
                     f"{conv['interpolation']:.1g} d); smallest first-tap error reported "
                     f"{smallest:.2g} d" + ("" if gr is None else
                                          f"; the difference grows as exp({gr:.3g}/s t)"))
    lines.append("reduced model, exact integrator against velocity Verlet:")
    for sp in report["exact_speedup"]:
        at = sp["speedup_at_1e-4"]
        lines.append(f"  {sp['case']} {sp['law']}: exact {sp['exact_wall_per_tap'] * 1e3:.2f} "
                     f"ms/tap, {sp['speedup_vs_finest']:.0f}x faster than Verlet at its finest "
                     f"step (error {sp['verlet_finest_error']:.1g} d)"
                     + ("" if at is None else f", {at:.0f}x at equal error 1e-4 d"))
    for h in report["horizon"]:
        hs = ", ".join(f"{r['label']}: {r['horizon']:.2f} s" for r in h["rows"])
        lines.append(f"fig2 {h['law']} predictability horizon (error 0.1 d): {hs}; "
                     f"reference pair (dt = {h['dt_ref']:.3g} s and half) "
                     f"{h['ref_horizon']:.2f} s")
    for st in report["statistics"]:
        ds = ", ".join(f"{r['label']}: {r['wasserstein']:.2g}" for r in st["rows"])
        lines.append(f"fig2 {st['law']} tap-sample distribution, Wasserstein distance to the "
                     f"reference (d): {ds}; noise floor (reference vs reference started 1e-9 d "
                     f"away) {st['noise_floor']:.2g}")
    return "\n".join(lines)


def _order(study: dict, key: str) -> float:
    """Least-squares slope of ``log error`` against ``log dt`` over the resolved rows."""
    floor = 10 * study["reference"][key]
    pts = [(r["dt"], r[key]) for r in study["rows"] if r[key] > floor]
    if len(pts) < 3:
        return float("nan")
    x, y = np.log(np.array(pts)).T
    return float(np.polyfit(x, y, 1)[0])


def table(report: dict) -> str:
    out = []
    hdr = (f"{'model':8} {'case':5} {'law':13} {'step':>10} {'dt (s)':>9} {'dt/t_c':>8} "
           f"{'dt/stab':>8} {'pulse/d':>9} {'1st tap/d':>10} {'tap k/d':>9} {'E resid':>8} "
           f"{'s/tap':>9}")
    out += [hdr, "-" * len(hdr)]
    for study in report["dem"] + report["reduced"]:
        for r in study["rows"]:
            dt = "-" if r["dt"] is None else f"{r['dt']:.3g}"
            out.append(f"{study['model']:8} {study['case']:5} {study['law']:13} {r['label']:>10} "
                       f"{dt:>9} {r.get('dt_over_tc', float('nan')):8.3g} "
                       f"{r.get('dt_over_stable', float('nan')):8.3g} {r['pulse']:9.2e} "
                       f"{r['first_tap']:10.2e} "
                       f"{r['tap']:9.2e} {r['energy_residual']:8.1e} {r['wall_per_tap']:9.3g}")
    out.append("")
    out.append("restitution of one floor impact, |v_out/v_in - e_f| (e_f = 0.95):")
    for rs in report["restitution"]:
        cells = " ".join(f"{r['label']}={r['error']:.1e}" for r in rs["dem"])
        out.append(f"  {rs['law']:13} DEM {cells}; exact {rs['exact']:.1e}")
    return "\n".join(out)


def _jsonable(x):
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else float(x)
    if isinstance(x, np.integer):
        return int(x)
    return x


def write_report(report: dict, out: Path, with_plot: bool = True) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / REPORT_JSON, out / "accuracy.txt"]
    paths[0].write_text(json.dumps(_jsonable(report), indent=1))
    paths[1].write_text(table(report) + "\n\n" + report["verdict"] + "\n")
    if with_plot:
        from .plot import plot

        paths.append(out / "accuracy.png")
        plot(report, paths[-1])
    return paths
