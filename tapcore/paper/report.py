"""``tapcore paper``: the paper's claims C1-C8 tested on this DEM, with verdicts and Figs. 1-5.

    tapcore paper                 # the full report into assets/paper (minutes; nice -n 10)
    tapcore paper --quick         # CI-size, into ./paper-quick
    tapcore paper --claims C1,C5  # some claims only (the others: "not computed", not selected)
    tapcore paper --replot assets/paper/paper.json   # no simulation: verdicts, page, figures

It writes ``paper.json`` (``{"claims": {"C1": {"verdict", "evidence", "command", ...}}}``),
``paper.md`` and the PNG figures.  A claim whose runs failed is "not computed", with the reason.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

from .. import __version__, assets
from ..cli import output_dir, positive_int, read_report
from . import plan as pl
from .claims import CLAIMS
from .verdicts import NOT_COMPUTED, VERDICTS, judge

REPORT_DIR = assets.ROOT / "paper"
REPORT_JSON = "paper.json"
KIND = "tapcore paper"

#: Which claim's runs each figure is drawn from.
FIGURE_CLAIM = {"fig1": "C1", "fig2": "C2", "fig3": "C2", "fig4": "C2", "fig5": "C5"}


def command(s: pl.Settings, key: str) -> str:
    return f"tapcore paper{' --quick' if s.name == 'quick' else ''} --claims {key}"


def build_report(s: pl.Settings, selected=None, log=print, workers=None, progress=True) -> dict:
    """Plan, run and judge the ``selected`` claims (default: all)."""
    t0, c0 = time.perf_counter(), time.process_time()
    selected = list(CLAIMS) if selected is None else list(selected)
    plan = pl.Plan()
    planned = {}
    for key in selected:
        try:
            CLAIMS[key].plan(plan, s)
            planned[key] = None
        except Exception as err:  # noqa: BLE001 (a claim that cannot be planned is reported)
            planned[key] = err
    figs = [f for f, c in FIGURE_CLAIM.items() if c in selected]
    _plan_figures(plan, s, figs)
    log(f"tapcore paper ({s.name}): {len(plan.requests)} runs, {plan.dem_taps} DEM taps, "
        f"{workers or os.cpu_count()} workers")
    t_runs = time.perf_counter()
    plan.execute(workers=workers, progress=progress)
    t_judge = time.perf_counter()
    claims = {}
    for key, claim in CLAIMS.items():
        entry = {"statement": claim.statement, "command": command(s, key)}
        if key not in selected:
            claims[key] = {**entry, "verdict": NOT_COMPUTED, "evidence": {},
                           "reason": f"not selected: run `{command(s, key)}`"}
            continue
        try:
            if planned[key] is not None:
                raise planned[key]
            ev = _plain(claim.evidence(plan, s))
            verdict, summary = judge(key, ev)
            claims[key] = {**entry, "verdict": verdict, "summary": summary, "evidence": ev}
        except Exception as err:  # noqa: BLE001 (a failed claim is reported, never dropped)
            claims[key] = {**entry, "verdict": NOT_COMPUTED, "evidence": {},
                           "reason": f"{type(err).__name__}: {err}"}
    report = {"report": KIND, "tapcore_version": __version__, "settings": s.to_dict(),
              "claims": claims, "figures": _figure_data(plan, s, figs),
              "closures": _closures(), "wall_s": time.perf_counter() - t0,
              "cpu_s": time.process_time() - c0,
              "timings": {"plan_s": t_runs - t0, "runs_s": t_judge - t_runs,
                          "judge_s": time.perf_counter() - t_judge},
              "machine": {"cpus": os.cpu_count(), "load_1min": os.getloadavg()[0]},
              "runs": len(plan.requests), "dem_taps": plan.dem_taps}
    return report


def _plan_figures(plan, s, figs):
    for f in figs:
        if f == "fig5":
            for pt in pl.FIG5:
                plan.want(pt, s.fig5_taps, s.fig5_taps)
            continue
        plan.want(pl.FIGS[f], s.fig_taps, s.fig_taps, s.fig_taps)
        plan.want(pl.FIGS[f], s.fig_taps, s.fig_taps, model="reduced", closure="column")


def _figure_data(plan, s, figs) -> dict:
    out = {}
    for f in figs:
        try:
            if f == "fig5":
                out[f] = {str(pt["f"]): _trace(plan.run(pt), s.fig5_taps, 4) for pt in pl.FIG5}
                continue
            run = plan.run(pl.FIGS[f])
            z = plan.run(pl.FIGS[f], "reduced", "column")
            out[f] = {"point": pl.FIGS[f], "taps": s.fig_taps,
                      **_trace(run, s.fig_taps, 2, positions=True),
                      "z": _trace(z, s.fig_taps, 2)}
        except Exception as err:  # noqa: BLE001 (a missing figure says why)
            out[f] = {"error": f"{type(err).__name__}: {err}"}
    return out


def _trace(run, taps, every, positions=False) -> dict:
    """``t`` (s) and ``ybar/d`` (and the spheres' ``y/d``) over ``taps`` taps, every
    ``every``-th sample, rounded for the JSON."""
    p = run.params
    m = run.t <= taps * p.T * (1 + 1e-12)
    idx = np.nonzero(m)[0][::every]
    out = {"t": np.round(run.t[idx], 5).tolist(), "ybar": np.round(run.ybar_t[idx] / p.d, 4)
           .tolist()}
    if positions:
        pos = run.positions[idx[idx < run.positions.shape[0]]] / p.d
        out["positions"] = np.round(pos, 3).tolist()
        out["rest_ybar"] = float(run.ybar[0] / p.d)
    return out


def _closures() -> dict:
    """The closures' balls at Fig. 1 (the calibrated restitutions among them)."""
    from dataclasses import asdict

    from ..closures import CALIBRATION, CLOSURES, ball
    p = pl.params(pl.FIGS["fig1"])
    return {"calibration": CALIBRATION,
            "fig1": {c: asdict(ball(p, c)) for c in CLOSURES}}


def _plain(x):
    """JSON-ready: numpy scalars and arrays to Python, NaN/inf to None, tuple keys to text."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple, np.ndarray)):
        return [_plain(v) for v in x]
    if isinstance(x, (bool, np.bool_)):
        return bool(x)
    if isinstance(x, (int, np.integer)):
        return int(x)
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(float(x)) else None
    return x


# ----------------------------------------------------------------------------- files
def write_report(report: dict, out: Path, with_plots=True) -> list[Path]:
    from .page import markdown

    out.mkdir(parents=True, exist_ok=True)
    paths = [out / REPORT_JSON, out / "paper.md"]
    paths[0].write_text(dumps(report))
    figures = []
    if with_plots:
        from .figures import plot_all
        figures = plot_all(report, out)
    paths[1].write_text(markdown(report, [p.name for p in figures]))
    return paths + figures


def dumps(report: dict) -> str:
    """The report as JSON: indented, but each figure's arrays on one line (they are most of
    it)."""
    plain = _plain(report)
    parts = [f" {json.dumps(k)}: " + (json.dumps(v, separators=(",", ":")) if k == "figures"
                                      else json.dumps(v, indent=1).replace("\n", "\n "))
             for k, v in plain.items()]
    return "{\n" + ",\n".join(parts) + "\n}\n"


def load_report(path) -> dict:
    """A report written by ``tapcore paper``; ``ValueError`` saying what was expected."""
    path = Path(path)
    want = (f"expected a `tapcore paper` report: a JSON file with \"report\": \"{KIND}\" and "
            f"\"claims\" C1-C8 (e.g. assets/paper/{REPORT_JSON})")
    report = read_report(path, want)
    if not isinstance(report, dict) or report.get("report") != KIND:
        raise ValueError(f"{path}: not a tapcore paper report; {want}")
    claims = report.get("claims")
    if not isinstance(claims, dict) or set(claims) != set(CLAIMS) or not all(
            isinstance(c, dict) and c.get("verdict") in VERDICTS for c in claims.values()):
        raise ValueError(f"{path}: its claims are not C1-C8 with verdicts; {want}")
    if not isinstance(report.get("settings"), dict):
        raise ValueError(f"{path}: it has no \"settings\" (the run's sizes); {want}")
    return report


def rejudge(report: dict) -> dict:
    """The verdicts of a stored report judged again from its evidence; ``ValueError`` naming
    the claim whose evidence is not what ``tapcore paper`` writes."""
    for key, c in report["claims"].items():
        if c["verdict"] != NOT_COMPUTED:
            try:
                c["verdict"], c["summary"] = judge(key, c["evidence"])
            except (KeyError, TypeError, AttributeError, IndexError, ValueError) as err:
                raise ValueError(f"claim {key}: its evidence is not a `tapcore paper` report's "
                                 f"({type(err).__name__}: {err})") from err
    return report


# ----------------------------------------------------------------------------- CLI
def parser(prog="tapcore paper") -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog, description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true",
                   help="CI-size report (about a minute on 2 cores) instead of the full one")
    p.add_argument("--claims", metavar="C1,C2,...",
                   help="only these claims (the others are reported as not computed)")
    p.add_argument("--out", type=Path, default=None,
                   help="output directory (default: assets/paper, or ./paper-quick with "
                        "--quick)")
    p.add_argument("--workers", type=positive_int, default=None,
                   help="threads (default: the CPUs)")
    p.add_argument("--dem-option", action="append", default=[], metavar="NAME=VALUE",
                   help="an option of every DEM run, e.g. integrator=exact (repeatable)")
    p.add_argument("--no-plot", action="store_true", help="skip the PNG figures")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--replot", type=Path, metavar="JSON",
                   help="no simulation: judge, write the page and figures from a report")
    return p


def _claims_arg(text):
    if text is None:
        return None
    keys = [k.strip().upper() for k in text.split(",") if k.strip()]
    bad = [k for k in keys if k not in CLAIMS]
    if bad or not keys:
        raise ValueError(f"--claims {text!r}: {bad or 'none given'} not among {list(CLAIMS)}")
    return keys


def main(argv=None, prog="tapcore paper") -> int:
    args = parser(prog).parse_args(argv)
    s = pl.QUICK if args.quick else pl.FULL
    out = args.out or (Path("paper-quick") if args.quick else REPORT_DIR)
    try:
        output_dir(out)
        if args.replot:
            report = rejudge(load_report(args.replot))
        else:
            selected = _claims_arg(args.claims)
            _dem_options(args.dem_option)
            report = build_report(s, selected, workers=args.workers,
                                  progress=not args.no_progress,
                                  log=lambda m: print(m, file=sys.stderr, flush=True))
    except ValueError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return 2
    from .page import table
    print(table(report))
    for path in write_report(report, out, with_plots=not args.no_plot):
        print(f"wrote {path}", file=sys.stderr)
    return 0


def _dem_options(items):
    """``--dem-option`` into every DEM run's options, checked before any work."""
    from ..models import model
    from ..params import ColumnParams
    from ..sweep.grid import parse_setting
    from .runs import DEM_OPTIONS
    options = dict(parse_setting(x) for x in items)
    model("dem", ColumnParams(), **options)
    DEM_OPTIONS.clear()
    DEM_OPTIONS.update(options)


if __name__ == "__main__":
    sys.exit(main())
