"""The shipped report for the app: load it, its work-precision curves, and the error it predicts
at a step (a table look-up: no model is run)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .. import assets
from ..params import ColumnParams
from ..presets import dt_stable

#: The report shipped with the project (``tapcore accuracy`` writes it).
REPORT_DIR = assets.ROOT / "accuracy"
REPORT_JSON = "accuracy.json"
#: The error the interactive preset keeps below (d).
INTERACTIVE_TOL = 1e-3


def resolves_first_tap(study: dict) -> bool:
    """Whether halving the reference's step changed its first-tap ``ybar`` by less than a tenth
    of the tolerance (otherwise the first-tap error is not a function of the step there)."""
    return study["reference"]["first_tap"] < 0.1 * INTERACTIVE_TOL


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

    Log-log interpolation of the report at ``dt/dt_stable`` (the transferable measure, see
    ``tapcore.presets``), over the report's cases with the same contact law; the larger of the
    Fig. 1 and Fig. 2 values is returned as ``error``, the launch (pulse) error as
    ``pulse_error``.  ``resolved[case]`` is False where the report's reference did not resolve
    the whole first tap (the landing's collision cascade amplifies any difference: there the
    value is the spread between steps, not a step error).  Outside the measured steps the
    nearest value is used and ``extrapolated`` is set.  ``model="reduced"`` uses the reduced
    model's Verlet rows; the exact integrator (``dt=None``) is at round-off.
    """
    report = load_report() if report is None else report
    if model == "reduced" and dt is None:
        return {"error": 0.0, "extrapolated": False, "basis": "exact integrator", "cases": {}}
    x = dt / dt_stable(params, model)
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
