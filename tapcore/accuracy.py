"""Error against run time: the work-precision report and the step presets (issue 5).

``tapcore accuracy [--quick]`` (or ``python -m tapcore.accuracy``) runs the paper's Fig. 1
(periodic, ``f = 15 Hz``, ``a/d = 0.5``) and Fig. 2 (chaotic, ``a/d = 1.5``) cases under both
contact laws and prints a table, writes ``accuracy.json`` and ``accuracy.png`` and a verdict:

- DEM steps from the contact time / 10 down to the paper's ``1e-3 sqrt(m/K1)`` and below, against
  a reference at 1/8 of the paper's step, itself shown converged against 1/16 (the two agree far
  below the smallest error reported);
- the reduced model with each integrator (``"verlet"`` at several steps, ``"exact"``), against
  the exact one;
- errors: the largest ``|ybar - ybar_ref|/d`` over the first tap (the reference interpolated
  onto the run's own samples, its interpolation error estimated and reported), the tap-sample
  error after ``k`` taps, the restitution error of one floor impact, the energy residual;
- chaotic case: the predictability horizon (first time the error reaches 0.1 d) against the
  step, and the distance between the tap-sample distributions (the orbit diagram's histogram),
  quoted against the distance between two reference runs started 1e-9 d apart (its noise floor);
- cost: wall time per simulated tap on this machine, numba's compile excluded (a warm-up run).

The step presets it measures are ``tapcore.presets`` (fractions of the model's stability limit
``dt_stable = 2/omega_max``; ``preset_dt`` is re-exported here).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from . import presets
from .dem import dem_state, equilibrium, simulate_dem
from .params import ColumnParams
from .presets import paper_dt, preset_dt  # noqa: F401 (preset_dt: the app reads it here)
from .reduced import reduced_model, simulate_reduced
from .reduced_exact import FREE, ReducedExactState, simulate_reduced_exact

#: The step presets (``tapcore.presets``) as fractions of the DEM's and of the reduced
#: model's ``dt_stable``, which this report measures.
PRESETS = presets.DEM_FRACTIONS
REDUCED_PRESETS = presets.REDUCED_FRACTIONS
PAPER_STEP = presets.PAPER_STEP

CASES = {"fig1": {"f": 15.0, "a_over_d": 0.5}, "fig2": {"f": 15.0, "a_over_d": 1.5}}
LAWS = ("walton-braun", "bilinear")
HORIZON_D = 0.1
INTERACTIVE_TOL = 1e-3

REPORT_DIR = Path(__file__).resolve().parent.parent / "assets" / "accuracy"
REPORT_JSON = "accuracy.json"


# ----------------------------------------------------------------------------- settings
@dataclass
class Settings:
    """What one report computes.  Steps are ``dt = contact_time / n`` for ``n`` in ``steps``
    (plus the paper's step and its ``below`` fraction); the reference is the paper's step over
    ``ref_divisor``, checked against twice that divisor."""

    name: str
    N: int
    taps: int
    steps: tuple
    below: tuple
    ref_divisor: int
    reduced_steps: tuple
    restitution_steps: tuple
    horizon_taps: int
    horizon_steps: tuple
    stats_taps: int
    stats_transient: int
    stats_steps: tuple
    stats_ref: int
    paper_in_horizon: bool = True
    ref_steps: int | None = None  # reference t_c/ref_steps instead of the paper's (tests)
    extra: dict = field(default_factory=dict)


FULL = Settings(name="full", N=20, taps=2, steps=(10, 20, 50, 100, 200, 500, 1000),
                below=(0.5,), ref_divisor=8, reduced_steps=(10, 30, 100, 300, 1000, 3000),
                restitution_steps=(10, 20, 50, 100, 200, 500, 1000), horizon_taps=8,
                horizon_steps=(10, 30, 100, 300, 1000), stats_taps=300, stats_transient=10,
                stats_steps=(10, 30), stats_ref=100)
QUICK = Settings(name="quick", N=5, taps=1, steps=(10, 30, 100), below=(), ref_divisor=2,
                 reduced_steps=(10, 100), restitution_steps=(10, 100), horizon_taps=3,
                 horizon_steps=(10, 30), stats_taps=24, stats_transient=2, stats_steps=(10,),
                 stats_ref=30, paper_in_horizon=False)


def case_params(case: str, law: str, N: int) -> ColumnParams:
    return ColumnParams(N=N, contact_law=law, **CASES[case])


def _record_dt(p: ColumnParams, dt: float) -> float:
    """Every step of a coarse run; 1 us for fine ones (reference interpolation error ~1e-8 d)."""
    return max(dt, 1e-6)


# ----------------------------------------------------------------------------- measures
def first_tap_error(run, ref, p: ColumnParams) -> float:
    """``max |ybar - ybar_ref|/d`` over the first tap, at the run's own samples."""
    m = run.t <= p.T
    return float(np.max(np.abs(run.ybar[m] - np.interp(run.t[m], ref.t, ref.ybar))) / p.d)


def pulse_error(run, ref, p: ColumnParams) -> float:
    """``max |ybar - ybar_ref|/d`` over the first pulse (the launch), at the run's samples."""
    m = run.t <= p.pulse_duration
    return float(np.max(np.abs(run.ybar[m] - np.interp(run.t[m], ref.t, ref.ybar))) / p.d)


def interpolation_error(ref, p: ColumnParams) -> float:
    """Estimated error of interpolating ``ref`` linearly: a quarter of the error made when every
    other sample is dropped (linear interpolation is second order in the spacing)."""
    m = ref.t <= p.T
    t, y = ref.t[m], ref.ybar[m]
    mid = np.interp(t[1:-1:2], t[::2], y[::2])
    return float(np.max(np.abs(mid - y[1:-1:2])) / 4 / p.d)


def tap_error(run, ref, p: ColumnParams) -> float:
    """``|ybar - ybar_ref|/d`` at the last tap sample (after ``k`` taps)."""
    return float(abs(run.tap_samples["ybar"][-1] - ref.tap_samples["ybar"][-1]) / p.d)


def divergence_time(run, ref, p: ColumnParams, level: float = HORIZON_D) -> float:
    """First time ``|ybar - ybar_ref|`` reaches ``level d`` (inf if never)."""
    err = np.abs(run.ybar - np.interp(run.t, ref.t, ref.ybar)) / p.d
    hit = np.nonzero(err >= level)[0]
    return float(run.t[hit[0]]) if hit.size else math.inf


def wasserstein(a, b) -> float:
    """Earth mover's distance between two 1-D samples (the orbit diagram's histograms)."""
    a, b = np.sort(np.asarray(a)), np.sort(np.asarray(b))
    grid = np.sort(np.concatenate([a, b]))
    ca = np.searchsorted(a, grid[:-1], side="right") / a.size
    cb = np.searchsorted(b, grid[:-1], side="right") / b.size
    return float(np.sum(np.abs(ca - cb) * np.diff(grid)))


def _timed(fn, *args, **kw):
    """``fn(*args, **kw)`` and its wall time (the kernels are compiled by ``_warm_up``)."""
    t0 = time.perf_counter()
    res = fn(*args, **kw)
    return res, time.perf_counter() - t0


def _warm_up() -> None:
    """Compile (or load) every kernel the report times, so no timing includes it."""
    for law in LAWS:
        p = ColumnParams(N=3, contact_law=law, tau_r=0.01, a_over_d=1.5)
        simulate_dem(p, 1)
        simulate_reduced(p, 1)
        simulate_reduced_exact(p, 1)


# ----------------------------------------------------------------------------- studies
def dem_study(case: str, law: str, s: Settings, log) -> dict:
    """First-tap and tap-sample errors, energy residual and cost of the DEM against its step."""
    p = case_params(case, law, s.N)
    tc, hp = p.contact_time, paper_dt(p)
    h_ref = hp / s.ref_divisor if s.ref_steps is None else tc / s.ref_steps
    ref, w_ref = _timed(simulate_dem, p, s.taps, dt=h_ref, record_dt=_record_dt(p, h_ref))
    check, _ = _timed(simulate_dem, p, s.taps, dt=h_ref / 2, record_dt=_record_dt(p, h_ref))
    log(f"  {case} {law}: reference dt = {h_ref:.3g} s ({w_ref / s.taps:.1f} s/tap)")
    conv = {"dt_ref": h_ref, "dt_check": h_ref / 2,
            "first_tap": first_tap_error(check, ref, p), "tap": tap_error(check, ref, p),
            "pulse": pulse_error(check, ref, p), "interpolation": interpolation_error(ref, p),
            "growth": _growth(check.t, np.abs(check.ybar - np.interp(check.t, ref.t, ref.ybar))
                              / p.d)}
    dts = [(f"t_c/{n}", tc / n) for n in s.steps]
    if s.ref_steps is None:
        dts += [("paper", hp)] + [(f"paper*{b:g}", hp * b) for b in s.below]
    rows = []
    for label, dt in sorted(dts, key=lambda x: -x[1]):
        if dt > p.dt_stable:
            continue
        run, wall = _timed(simulate_dem, p, s.taps, dt=dt, record_dt=_record_dt(p, dt))
        rows.append({"label": label, "dt": dt, "dt_over_tc": dt / tc,
                     "dt_over_stable": dt / p.dt_stable, "dt_over_paper": dt / hp,
                     "first_tap": first_tap_error(run, ref, p), "tap": tap_error(run, ref, p),
                     "pulse": pulse_error(run, ref, p),
                     "energy_residual": run.stats["energy_residual"],
                     "max_overlap": run.stats["max_overlap"], "wall_per_tap": wall / s.taps,
                     "sphere_steps_per_tap": run.stats["steps"] * p.N / s.taps})
    return {"case": case, "law": law, "model": "dem", "N": s.N, "taps": s.taps,
            "contact_time": tc, "dt_stable": p.dt_stable, "paper_dt": hp, "reference": conv,
            "rows": rows}


def reduced_study(case: str, law: str, s: Settings, log) -> dict:
    """The reduced model: Verlet at several steps and the exact integrator, against the exact."""
    p = case_params(case, law, s.N)
    model = reduced_model(p)
    tc = p.contact_time_floor * p.N  # its contact lasts N times one sphere's
    ref, _ = _timed(simulate_reduced_exact, p, s.taps, record_dt=1e-6)
    best = min(_timed(simulate_reduced_exact, p, s.taps, record=())[1] for _ in range(3))
    rows = [{"label": "exact", "integrator": "exact", "dt": None, "first_tap": 0.0, "tap": 0.0,
             "pulse": 0.0,
             "energy_residual": ref.stats["energy_residual"], "wall_per_tap": best / s.taps,
             "events_per_tap": ref.stats["steps"] / s.taps}]
    for n in s.reduced_steps:
        dt = tc / n
        if dt > model.dt_stable:
            continue
        run, wall = _timed(simulate_reduced, p, s.taps, dt=dt, record_dt=_record_dt(p, dt))
        rows.append({"label": f"t_c/{n}", "integrator": "verlet", "dt": dt,
                     "dt_over_tc": dt / tc, "dt_over_stable": dt / model.dt_stable,
                     "first_tap": first_tap_error(run, ref, p), "tap": tap_error(run, ref, p),
                     "pulse": pulse_error(run, ref, p),
                     "energy_residual": run.stats["energy_residual"],
                     "wall_per_tap": wall / s.taps})
    conv = {"interpolation": interpolation_error(ref, p),
            "exact_energy_residual": ref.stats["energy_residual"]}
    log(f"  {case} {law}: reduced, exact {best / s.taps * 1e3:.2f} ms/tap")
    return {"case": case, "law": law, "model": "reduced", "N": s.N, "taps": s.taps,
            "contact_time": tc, "dt_stable": model.dt_stable, "reference": conv, "rows": rows}


def restitution_study(law: str, s: Settings) -> dict:
    """``|v_out/v_in - e_f|`` of one floor impact (no gravity to speak of, still floor)."""
    p = ColumnParams(N=1, contact_law=law, g=1e-6, a_over_d=0.0, f=1000.0, tau_r=1e-3)
    v_in, gap = 0.1, 1e-5
    tc = p.contact_time_floor
    rows = []
    for n in s.restitution_steps + ("paper",):
        dt = paper_dt(p) if n == "paper" else tc / n
        res = simulate_dem(p, 1, dt=dt, record=(), state=dem_state(p, [p.r + gap], [-v_in]))
        (imp,) = res.floor_impacts
        rows.append({"label": n if n == "paper" else f"t_c/{n}", "dt": dt, "dt_over_tc": dt / tc,
                     "dt_over_stable": dt / p.dt_stable,
                     "error": abs(imp["v"] / v_in - p.e_f)})
    st = ReducedExactState(k=0, t=0.0, Y=p.r + gap, V=-v_in, mode=FREE, a_max=0.0,
                           params=p.values())
    (imp,) = simulate_reduced_exact(p, 1, record=(), state=st).floor_impacts
    return {"law": law, "e": p.e_f, "v_in": v_in, "contact_time": tc, "dem": rows,
            "exact": abs(imp["v"] / v_in - p.e_f)}


def horizon_study(law: str, s: Settings, log) -> dict:
    """Fig. 2 (chaotic): when the error reaches 0.1 d, against the step."""
    p = case_params("fig2", law, s.N)
    tc, hp = p.contact_time, paper_dt(p)
    h_ref = hp if s.paper_in_horizon else tc / (3 * max(s.horizon_steps))
    ref, _ = _timed(simulate_dem, p, s.horizon_taps, dt=h_ref, record_dt=_record_dt(p, h_ref))
    check, _ = _timed(simulate_dem, p, s.horizon_taps, dt=h_ref / 2,
                      record_dt=_record_dt(p, h_ref))
    rows = []
    for n in s.horizon_steps:
        run, _ = _timed(simulate_dem, p, s.horizon_taps, dt=tc / n, record_dt=_record_dt(p, tc / n))
        err = np.abs(run.ybar - np.interp(run.t, ref.t, ref.ybar)) / p.d
        rows.append({"label": f"t_c/{n}", "dt": tc / n, "dt_over_tc": 1.0 / n,
                     "horizon": divergence_time(run, ref, p),
                     "first_tap": first_tap_error(run, ref, p),
                     "growth": _growth(run.t, err)})
    ref_h = divergence_time(check, ref, p)
    log(f"  fig2 {law}: horizon of the reference pair {ref_h:.3g} s")
    return {"law": law, "taps": s.horizon_taps, "dt_ref": h_ref, "ref_horizon": ref_h,
            "rows": rows}


def _growth(t, err) -> float | None:
    """Rate of ``log err`` per second between 1e-6 d and 1e-2 d (the exp(lambda t) law)."""
    m = (err > 1e-6) & (err < 1e-2)
    if m.sum() < 10 or np.ptp(t[m]) <= 0:
        return None
    return float(np.polyfit(t[m], np.log(err[m]), 1)[0])


def stats_study(law: str, s: Settings, log) -> dict:
    """Fig. 2: distance between tap-sample distributions (the orbit diagram) and the step."""
    p = case_params("fig2", law, s.N)
    tc = p.contact_time
    n_all = s.stats_taps + s.stats_transient

    def samples(dt, shift=0.0):
        state = None
        if shift:
            y, v = equilibrium(p)
            state = dem_state(p, y + shift * p.d, v)
        res = simulate_dem(p, n_all, dt=dt, record=(), state=state)
        return res.tap_samples["ybar"][-s.stats_taps:] / p.d

    t0 = time.perf_counter()
    ref = samples(tc / s.stats_ref)
    twin = samples(tc / s.stats_ref, shift=1e-9)
    log(f"  fig2 {law}: statistics reference {time.perf_counter() - t0:.0f} s")
    rows = []
    for n in s.stats_steps:
        a = samples(tc / n)
        rows.append({"label": f"t_c/{n}", "dt": tc / n, "dt_over_tc": 1.0 / n,
                     "wasserstein": wasserstein(a, ref), "mean": float(a.mean()),
                     "std": float(a.std())})
    return {"law": law, "taps": s.stats_taps, "transient": s.stats_transient,
            "dt_ref": tc / s.stats_ref, "noise_floor": wasserstein(twin, ref),
            "ref_mean": float(ref.mean()), "ref_std": float(ref.std()), "rows": rows}


# ----------------------------------------------------------------------------- the report
def build_report(s: Settings, log=print) -> dict:
    t0 = time.perf_counter()
    _warm_up()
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


def resolves_first_tap(study: dict) -> bool:
    """Whether halving the reference's step changed its first-tap ``ybar`` by less than a tenth
    of the tolerance (otherwise the first-tap error is not a function of the step there)."""
    return study["reference"]["first_tap"] < 0.1 * INTERACTIVE_TOL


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
                     f"{p_['wall_per_tap']:.3g} s/tap ({p_['wall_per_tap'] / i['wall_per_tap']:.0f}x"
                     f" the cost){note}")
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


def plot(report: dict, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 2, figsize=(12, 9))
    marks = {"walton-braun": "o", "bilinear": "s"}
    for study in report["dem"]:
        rows = sorted(study["rows"], key=lambda r: r["dt"])
        lab = f"DEM {study['case']} {study['law']}"
        ls = "-" if study["case"] == "fig1" else "--"
        ax[0, 0].loglog([r["wall_per_tap"] for r in rows], [r["first_tap"] for r in rows],
                        ls, marker=marks[study["law"]], label=lab)
        line, = ax[0, 1].loglog([r["dt_over_stable"] for r in rows],
                                [r["first_tap"] for r in rows], ls, marker=marks[study["law"]],
                                label=lab)
        ax[0, 1].loglog([r["dt_over_stable"] for r in rows], [r["pulse"] for r in rows], ":",
                        marker=marks[study["law"]], color=line.get_color(), ms=3,
                        label=f"{lab} (pulse)")
    for study in report["reduced"]:
        rows = sorted(study["rows"][1:], key=lambda r: r["dt"])
        lab = f"reduced verlet {study['case']} {study['law']}"
        ax[0, 0].loglog([r["wall_per_tap"] for r in rows], [r["first_tap"] for r in rows], ":",
                        marker=marks[study["law"]], label=lab, alpha=0.6)
        ex = study["rows"][0]
        ax[0, 0].axvline(ex["wall_per_tap"], color="k", lw=0.5, alpha=0.3)
    ax[0, 0].axhline(INTERACTIVE_TOL, color="r", lw=0.8)
    ax[0, 0].set(xlabel="wall time per tap (s)", ylabel="max |ybar - ybar_ref| / d, first tap",
                 title="work-precision (vertical lines: exact reduced integrator)")
    ax[0, 1].axhline(INTERACTIVE_TOL, color="r", lw=0.8)
    ax[0, 1].axvline(PRESETS["interactive"], color="g", lw=0.8, label="interactive preset")
    st = report["dem"][0]
    ax[0, 1].axvline(st["paper_dt"] / st["dt_stable"], color="b", lw=0.8, label="paper step")
    ax[0, 1].set(xlabel="dt / dt_stable", ylabel="error / d",
                 title="error against step: first tap (solid/dashed), pulse (dotted)")
    for rs in report["restitution"]:
        rows = rs["dem"]
        ax[1, 0].loglog([r["dt_over_tc"] for r in rows], [max(r["error"], 1e-17) for r in rows],
                        marker=marks[rs["law"]], label=f"DEM {rs['law']}")
        ax[1, 0].axhline(max(rs["exact"], 1e-17), ls=":", lw=0.8, label=f"exact {rs['law']}")
    ax[1, 0].set(xlabel="dt / contact time", ylabel="|v_out/v_in - e|",
                 title="restitution of one floor impact")
    for h in report["horizon"]:
        rows = [r for r in h["rows"] if math.isfinite(r["horizon"])]
        ax[1, 1].semilogx([r["dt_over_tc"] for r in rows], [r["horizon"] for r in rows],
                          marker=marks[h["law"]], label=f"horizon fig2 {h['law']}")
    ax[1, 1].set(xlabel="dt / contact time", ylabel="time to 0.1 d error (s)",
                 title="predictability horizon (Fig. 2, chaotic)")
    for a in ax.flat:
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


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
        paths.append(out / "accuracy.png")
        plot(report, paths[-1])
    return paths


# ----------------------------------------------------------------------------- for the app
def load_report(path=None) -> dict:
    """The full report's data (``assets/accuracy/accuracy.json`` unless ``path``)."""
    path = Path(path) if path is not None else REPORT_DIR / REPORT_JSON
    if not path.exists():
        raise FileNotFoundError(f"no accuracy report at {path}; run `tapcore accuracy`")
    return json.loads(path.read_text())


def work_precision_curves(report=None) -> list[dict]:
    """One curve per (model, case, law) for a plot: ``label`` and arrays ``dt``,
    ``dt_over_stable``, ``wall_per_tap``, ``first_tap``, ``pulse`` (sorted by ``dt``; the exact
    integrator is a single point with ``dt = nan``)."""
    report = load_report() if report is None else report
    curves = []
    for study in report["dem"] + report["reduced"]:
        groups = {}
        for r in study["rows"]:
            groups.setdefault(r.get("integrator", "verlet"), []).append(r)
        for integ, rows in groups.items():
            rows = sorted(rows, key=lambda r: r["dt"] or 0.0)
            name = study["model"] if study["model"] == "dem" else f"reduced {integ}"
            curves.append({
                "label": f"{name} {study['case']} {study['law']}", "model": study["model"],
                "integrator": integ, "case": study["case"], "law": study["law"],
                **{k: np.array([np.nan if r.get(k) is None else r[k] for r in rows], float)
                   for k in ("dt", "dt_over_stable", "wall_per_tap", "first_tap", "pulse")}})
    return curves


def estimate_error(params: ColumnParams, dt, report=None, model: str = "dem") -> dict:
    """The first-tap error ``max |ybar - ybar_ref|/d`` expected at step ``dt``.

    Log-log interpolation of the report at ``dt/dt_stable`` (the transferable measure, see the
    module docstring), over the report's cases with the same contact law; the larger of the
    Fig. 1 and Fig. 2 values is returned as ``error``, the launch (pulse) error as
    ``pulse_error``.  ``resolved[case]`` is False where the report's reference did not resolve
    the whole first tap (the landing's collision cascade amplifies any difference: there the
    value is the spread between steps, not a step error).  Outside the measured steps the
    nearest value is used and ``extrapolated`` is set.  ``model="reduced"`` uses the reduced model's
    Verlet rows; the exact integrator (``dt=None``) is at round-off.
    """
    report = load_report() if report is None else report
    if model == "reduced" and dt is None:
        return {"error": 0.0, "extrapolated": False, "basis": "exact integrator", "cases": {}}
    stable = params.dt_stable if model == "dem" else reduced_model(params).dt_stable
    x = dt / stable
    cases, pulse, resolved, extrap = {}, {}, {}, False
    for study in report[model]:
        if study["law"] != params.contact_law:
            continue
        rows = sorted((r for r in study["rows"] if r.get("dt_over_stable")),
                      key=lambda r: r["dt_over_stable"])
        xs = np.log([r["dt_over_stable"] for r in rows])
        extrap |= not (xs[0] <= math.log(x) <= xs[-1])
        resolved[study["case"]] = model == "reduced" or resolves_first_tap(study)
        for key, into in (("first_tap", cases), ("pulse", pulse)):
            ys = np.log(np.maximum([r.get(key, 0.0) for r in rows], 1e-300))
            into[study["case"]] = float(np.exp(np.interp(math.log(x), xs, ys)))
    if not cases:
        raise ValueError(f"the report has no {model} rows for contact_law = "
                         f"{params.contact_law!r}")
    return {"error": max(cases.values()), "pulse_error": max(pulse.values()),
            "dt_over_stable": x, "extrapolated": extrap, "cases": cases,
            "resolved": resolved,
            "basis": f"report N = {report['settings']['N']}, Figs. 1-2"}


# ----------------------------------------------------------------------------- CLI
def parser(prog="tapcore accuracy") -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog, description="Work-precision report: error against "
                                "run time for the DEM and the reduced model (issue 5).")
    p.add_argument("--quick", action="store_true",
                   help="CI-size run (N = 5, seconds) instead of the full report (minutes)")
    p.add_argument("--out", type=Path, default=None,
                   help="output directory (default: assets/accuracy for the full report, "
                        "./accuracy-quick for --quick)")
    p.add_argument("--no-plot", action="store_true", help="skip the PNG")
    p.add_argument("--replot", type=Path, metavar="JSON",
                   help="no simulation: rebuild presets, verdict, table and plot from a report")
    return p


def main(argv=None, prog="tapcore accuracy") -> int:
    args = parser(prog).parse_args(argv)
    s = QUICK if args.quick else FULL
    out = args.out or (Path("accuracy-quick") if args.quick else REPORT_DIR)
    if args.replot:
        report = json.loads(args.replot.read_text())
        report["presets"] = choose_presets(report)
        report["exact_speedup"] = exact_speedup(report)
        report["verdict"] = verdict(report)
    else:
        report = build_report(s, log=lambda m: print(m, file=sys.stderr, flush=True))
    print(table(report))
    print()
    print(report["verdict"])
    for path in write_report(report, out, with_plot=not args.no_plot):
        print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
