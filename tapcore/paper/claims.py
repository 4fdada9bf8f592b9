"""The paper's claims C1-C8: what each runs (``plan_*``) and what it measures (``evidence_*``).

Each claim is a ``Claim``: its statement, a ``plan(plan, s)`` adding run requests, and an
``evidence(plan, s)`` returning the numbers behind its verdict, all computed from the runs.
The verdicts themselves are in ``verdicts.py`` (so ``--replot`` can judge a stored report
again).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ..analysis import classify_taps
from ..closures import CLOSURES
from . import measures as ms
from .plan import ATLAS, FIG5, FIGS, STUDIES, c5_points, params, window
from .windows import map_windows


@dataclass(frozen=True)
class Claim:
    key: str
    statement: str
    plan: Callable
    evidence: Callable


def _cls(plan, s, point, transient=None, keep=None, model="dem", closure="paper", **kw):
    """Class of ``point``'s tap samples under the report's protocol."""
    run = plan.run(point, model, closure)
    taps, _, _ = window(run, s.transient if transient is None else transient,
                        s.keep if keep is None else keep)
    return classify_taps(_model(model, run.params, closure), run.params, taps, **kw)


def _height(taps, p, rest) -> float:
    """The highest tap sample above rest, in d."""
    return float((taps["ybar"].max() - rest) / p.d)


def _model(name, p, closure):
    from ..models import model
    return model(name, p, closure=closure) if name == "reduced" else model(name, p)


def _point(point):
    p = params(point)
    return {**point, "gamma": p.gamma, "gamma_N": p.gamma_N}


def _class_row(point, c):
    return {**_point(point), "kind": c.kind, "period": c.period,
            "K": None if np.isnan(c.K) else float(c.K)}


# ----------------------------------------------------------------------------- C1
def plan_c1(plan, s):
    plan.want(FIGS["fig1"], max(s.c1_taps, s.transient + s.keep), s.c1_taps, s.fig_taps)


def evidence_c1(plan, s):
    run = plan.run(FIGS["fig1"])
    p = run.params
    samples = run.tap_samples[1:s.c1_taps + 1]
    c = classify_taps("dem", p, samples)
    tap = np.ceil(run.t / p.T - 1e-9).astype(int) - 1  # t in (kT, (k+1)T] is tap k
    rise = np.array([run.ybar_t[tap == k].max() for k in range(s.c1_taps)])
    rise = (rise - run.ybar[0]) / p.d
    return {**_class_row(FIGS["fig1"], c), "taps": s.c1_taps,
            "rise_mean": float(rise.mean()), "rise_spread": float(np.ptp(rise)),
            "max_tap_step": float(np.max(np.abs(np.diff(samples["ybar"]))) / p.d),
            "tol": c.tol, "step_free": _c1_step_free(p, *s.c1_exact)}


def _c1_step_free(p, transient, taps):
    """The column's own state at Fig. 1's tap starts without a step (exact integrator), after
    ``transient`` taps: how far consecutive ones lie apart in the tangent's scaled norm
    (``ExactTrajectory.state``), how far the mass centre moves between them (in d), and the
    tangent exponent per tap along the same ``taps`` taps."""
    from ..analysis.lyapunov import tangent
    from ..dem import simulate_dem
    from ..dem_exact import tap_start_states

    state = simulate_dem(p, transient, record=(), integrator="exact").final_state
    x = tap_start_states(p, state, taps)
    steps = np.linalg.norm(np.diff(x, axis=0), axis=1)
    ybar = np.abs(np.diff(x[:, :p.N].mean(axis=1)))
    lam = tangent("dem", p, n=taps, transient=0, state=state, integrator="exact").largest
    return {"transient": transient, "taps": taps, "state_step_median": float(np.median(steps)),
            "state_step_min": float(steps.min()), "ybar_step_max": float(ybar.max()),
            "tangent": float(lam)}


# ----------------------------------------------------------------------------- C2
LOW = {"a_over_d": 0.5, "f": 15.0}


def plan_c2(plan, s):
    n = s.transient + s.keep
    for fig in ("fig2", "fig4"):
        plan.want(FIGS[fig], n, max(s.fig_taps, s.part_taps), s.fig_taps)
    plan.want(FIGS["fig3"], max(s.part_taps, s.fig_taps), max(s.part_taps, s.fig_taps),
              s.fig_taps)
    plan.want(LOW, s.part_taps, s.part_taps)
    plan.want({**LOW, "e_f": 1.0}, s.part_taps, s.part_taps)


def evidence_c2(plan, s):
    out = {"figs": {f: _class_row(FIGS[f], _cls(plan, s, FIGS[f])) for f in ("fig2", "fig4")}}
    n = s.part_taps
    for name, base in (("a/d = 1.5", FIGS["fig2"]), ("a/d = 0.5", LOW)):
        a, b = plan.run(base), plan.run({**base, "e_f": 1.0})
        end = n * a.params.T
        ma = a.t <= end
        yb = np.interp(a.t[ma], b.t, b.ybar_t)  # the two runs' steps differ (e_f sets K2)
        out[name] = ms.parting(a.ybar[:n + 1], b.ybar[:n + 1], a.params.d, a.ybar_t[ma], yb)
    out["taps"], out["perceptible_d"] = n, ms.PERCEPTIBLE
    return out


# ----------------------------------------------------------------------------- C3
def plan_c3(plan, s):
    for pts in STUDIES.values():
        for pt in pts:
            plan.want(pt, s.transient + s.keep, 2, 2)


def evidence_c3(plan, s):
    out = {}
    for name, pts in STUDIES.items():
        rows = sorted((_class_row(pt, _cls(plan, s, pt)) for pt in pts), key=lambda r: r["gamma"])
        codes = [ms.code(r["kind"]) for r in rows]
        reg = [ms.regularity(r["kind"]) for r in rows]
        out[name] = {"points": rows, "monotone": ms.monotone(codes),
                     "regular_then_irregular": ms.transitions(reg) == [reg.index("irregular") - 1]
                     if "irregular" in reg and reg[0] == "regular" else False,
                     "chaotic_after": "irregular" in reg and "chaotic" in
                     [r["kind"] for r in rows[reg.index("irregular"):]],
                     "first": rows[0]["kind"], "last": rows[-1]["kind"]}
    return out


# ----------------------------------------------------------------------------- atlas (C4, C6, C7)
def plan_atlas(plan, s):
    if s.atlas:
        for pt in ATLAS:
            plan.want(pt, s.transient + s.keep, 2, 2)
    plan_c3(plan, s)


def dem_atlas(plan, s) -> dict:
    """The DEM's classes over the 6 x 6 atlas: the report's own runs, or the shipped store."""
    if s.atlas:
        cells = []
        for pt in ATLAS:
            loose = _cls(plan, s, pt, atol=ms.PERCEPTIBLE)
            run = plan.run(pt)
            taps, _, _ = window(run, s.transient, s.keep)
            cells.append({**_class_row(pt, _cls(plan, s, pt)),
                          "kind_within_perceptible": loose.kind,
                          "period_within_perceptible": loose.period,
                          "height": _height(taps, run.params, run.ybar[0]),
                          "samples": int(taps.size)})
        return {"source": "this report's runs", "transient": s.transient, "keep": s.keep,
                "cells": cells}
    return shipped_atlas()


@lru_cache(maxsize=1)
def shipped_atlas() -> dict:
    """The shipped DEM atlas' cells: ``kind`` classified here from its stored tap samples as
    every run of this report is (``classify_taps``: 0-1 test on ``w``), ``stored_kind`` the label
    the store holds (its sweep ran the 0-1 test on ``ybar``), its Lyapunov exponent."""
    from ..models import model
    from ..sweep import GridSpec, open_atlas
    from ..sweep.points import REGIME_CODES
    from .plan import ATLAS_STORE
    ds = open_atlas(ATLAS_STORE)
    spec = GridSpec.from_json(ds.attrs["grid"])
    cells = []
    for pt in ATLAS:
        sel, p = ds.sel(a_over_d=pt["a_over_d"], f=pt["f"]), params(pt)
        taps = _stored_taps(sel, p)
        c = classify_taps("dem", p, taps)
        loose = classify_taps("dem", p, taps, atol=ms.PERCEPTIBLE)
        cells.append({**_class_row(pt, c), "stored_kind": REGIME_CODES[int(sel.regime)],
                      "height": _height(taps, p, model("dem", p).rest_height()),
                      "samples": int(taps.size),
                      "kind_within_perceptible": loose.kind,
                      "period_within_perceptible": loose.period,
                      "lyapunov": float(sel.lyapunov)})
    return {"source": "shipped atlas (assets/atlas_paper_dem.zarr), its samples classified here",
            "transient": spec.transient, "keep": spec.taps, "cells": cells}


@lru_cache(maxsize=1)
def shipped_exact_atlas() -> dict:
    """The atlas's grid run by the exact integrator (``assets/atlas_paper_dem_exact.zarr``), its
    samples classified here: whether the DEM's classes depend on Verlet's step."""
    from ..sweep import GridSpec, open_atlas
    from .plan import EXACT_ATLAS_STORE
    ds = open_atlas(EXACT_ATLAS_STORE)
    spec = GridSpec.from_json(ds.attrs["grid"])
    kinds = []
    for pt in ATLAS:
        p = params(pt)
        kinds.append(classify_taps("dem", p, _stored_taps(ds.sel(**pt), p)).kind)
    return {"source": "assets/atlas_paper_dem_exact.zarr (integrator "
                      f"{ds.attrs['integrator']!r}), its samples classified here",
            "transient": spec.transient, "keep": spec.taps, "kinds": kinds}


def _stored_taps(sel, p):
    """A store cell's tap samples as a run's ``tap_samples``."""
    from ..result import TAP_DTYPE
    taps = np.zeros(sel.ybar.size, dtype=TAP_DTYPE)
    taps["k"], taps["ybar"], taps["w"] = sel.tap.values, sel.ybar.values * p.d, sel.w.values
    return taps


# ----------------------------------------------------------------------------- C4
def evidence_c4(plan, s):
    atlas = dem_atlas(plan, s)
    sets = {"atlas": atlas["cells"]}
    c3 = evidence_c3(plan, s)
    sets.update({name: c3[name]["points"] for name in STUDIES})
    out = {"atlas_source": atlas["source"], "orderings": {}}
    for name, cells in sets.items():
        ps = [params({"a_over_d": c["a_over_d"], "f": c["f"]}) for c in cells]
        codes = [ms.code(c["kind"]) for c in cells]
        out["orderings"][name] = {g: ms.ordering(x, codes) for g, x in ms.groupings(ps).items()}
    out["cells"] = atlas["cells"]
    out["gamma_counterexample"] = _counterexample(atlas["cells"])
    return out


def _counterexample(cells):
    """The discordant pair for gamma with the largest gamma ratio (more regular at larger
    gamma), or None."""
    best = None
    for a in cells:
        for b in cells:
            if ms.code(a["kind"]) < ms.code(b["kind"]) and a["gamma"] > b["gamma"]:
                r = a["gamma"] / b["gamma"]
                if best is None or r > best[0]:
                    best = (r, a, b)
    return None if best is None else {"regular": best[1], "irregular": best[2]}


# ----------------------------------------------------------------------------- C5
#: DEM runs inside the map's periodic windows nearest each of Fig. 5's frequencies.
WINDOW_RUNS = 2


def _c5_all(s):
    """The C5 search points and the centres of the map's windows nearest Fig. 5's points."""
    wins = map_windows(s)["numeric"]["from rest or a period-1 orbit"]["windows"]
    extra = []
    for pt in FIG5:
        near = sorted(wins, key=lambda w: abs(0.5 * (w["from"] + w["to"]) - pt["f"]))
        extra += [{"a_over_d": 1.0, "f": round(0.5 * (w["from"] + w["to"]), 4)}
                  for w in near[:WINDOW_RUNS]]
    pts = c5_points(s)
    return pts + [p for p in extra if p not in pts]


def plan_c5(plan, s):
    plan_atlas(plan, s)
    for pt in _c5_all(s):
        plan.want(pt, s.c5_transient + s.c5_keep)
        plan.want(pt, s.c5_transient + s.c5_keep, model="reduced", closure="column")
    for pt in FIG5:
        plan.want(pt, max(s.fig5_taps, s.c5_transient + s.c5_keep), s.fig5_taps)


def evidence_c5(plan, s):
    rows = []
    wins = map_windows(s)["numeric"]["from rest or a period-1 orbit"]["windows"]
    df = (s.map_f[1] - s.map_f[0]) / (s.map_f[2] - 1)
    for pt in _c5_all(s):
        c = _cls(plan, s, pt, s.c5_transient, s.c5_keep)
        run = plan.run(pt)
        taps, _, _ = window(run, s.c5_transient, s.c5_keep)
        loose = classify_taps("dem", run.params, taps, atol=ms.PERCEPTIBLE)
        col = _cls(plan, s, pt, s.c5_transient, s.c5_keep, "reduced", "column")
        inside = pt["a_over_d"] == 1.0 and len(pt) == 2 and any(
            w["from"] - df / 2 <= pt["f"] <= w["to"] + df / 2 for w in wins)
        rows.append({**_class_row(pt, c), "kind_within_perceptible": loose.kind,
                     "height": _height(taps, run.params, run.ybar[0]),
                     "samples": int(taps.size),
                     "period_within_perceptible": loose.period, "column_kind": col.kind,
                     "column_period": col.period, "in_map_window": inside})
    dem_windows = [r for r in rows if r["kind"] in ("periodic", "rest")]
    atlas = dem_atlas(plan, s)
    large = [c for c in atlas["cells"] if c["kind_within_perceptible"] in ("periodic", "rest")
             and c["period_within_perceptible"] != 1]
    return {"taps": s.c5_transient + s.c5_keep, "transient": s.c5_transient, "points": rows,
            "atlas_source": atlas["source"], "atlas_periodic_within_perceptible": large,
            "dem_windows": dem_windows,
            "dem_windows_within_perceptible": [r for r in rows if r["kind_within_perceptible"]
                                               in ("periodic", "rest")],
            "map": map_windows(s)}


# ----------------------------------------------------------------------------- C6
def evidence_c6(plan, s):
    out = {"points": [], "studies": {}}
    pts = ATLAS if s.atlas else [pt for v in STUDIES.values() for pt in v]
    by_point = {}
    for pt in pts:
        run = plan.run(pt)
        taps, y, v = window(run, s.transient, s.keep)
        c = classify_taps("dem", run.params, taps)
        spheres = [x.kind for x in ms.sphere_classes(run.params, y, v, run.y[0])]
        row = {**_point(pt), "kind": c.kind, "spheres": spheres, "majority": ms.majority(spheres),
               "agree": float(np.mean([k == c.kind for k in spheres]))}
        by_point[(pt["a_over_d"], pt["f"])] = row
        out["points"].append(row)
    for name, study in STUDIES.items():
        rows = sorted((by_point[(pt["a_over_d"], pt["f"])] for pt in study),
                      key=lambda r: r["gamma"])
        entry = {"gamma": [r["gamma"] for r in rows]}
        for scale, f in (("classes", lambda k: k), ("regular/irregular", ms.regularity)):
            mc = ms.transitions([f(r["kind"]) for r in rows])
            per_sphere = [ms.transitions([f(r["spheres"][i]) for r in rows])
                          for i in range(len(rows[0]["spheres"]))]
            entry[scale] = {"mass_centre": mc,
                            "majority": ms.transitions([f(r["majority"]) for r in rows]),
                            "spheres_same": int(sum(t == mc for t in per_sphere)),
                            "n_spheres": len(per_sphere)}
        out["studies"][name] = entry
    return out


# ----------------------------------------------------------------------------- C7
def plan_c7(plan, s):
    plan_atlas(plan, s)
    t, k = _c7_protocol(s)
    for pt in ATLAS:
        if s.c7_long:
            plan.want(pt, t + s.c7_long)
        for closure in CLOSURES:
            plan.want(pt, t + max(k, s.c7_long), model="reduced", closure=closure)


def _c7_protocol(s):
    if s.atlas:
        return s.transient, s.keep
    a = shipped_atlas()
    return a["transient"], a["keep"]


def evidence_c7(plan, s):
    atlas = dem_atlas(plan, s)
    t, k = _c7_protocol(s)
    dem = [c["kind"] for c in atlas["cells"]]
    stored = [c["stored_kind"] for c in shipped_atlas()["cells"]]
    out = {"atlas_source": atlas["source"], "closures": {}}
    for closure in CLOSURES:
        kinds = [_cls(plan, s, pt, t, k, "reduced", closure).kind for pt in ATLAS]
        studies = {}
        for name, study in STUDIES.items():
            idx = sorted((ATLAS.index(pt) for pt in study), key=lambda i: params(ATLAS[i]).gamma)
            studies[name] = {"dem": ms.transitions([ms.regularity(dem[i]) for i in idx]),
                             "reduced": ms.transitions([ms.regularity(kinds[i]) for i in idx])}
        out["closures"][closure] = {
            "kinds": kinds, "agreement": _agree(kinds, dem),
            "agreement_regular_irregular": _agree([ms.regularity(k) for k in kinds],
                                                  [ms.regularity(k) for k in dem]),
            "agreement_stored_labels": _agree(kinds, stored), "studies": studies}
    out["dem"] = dem
    out["stored_labels"] = stored
    out["dem_exact"] = _dem_against_itself(t, k, dem, out["closures"])
    if s.c7_long:
        out["long_window"] = _long_window(plan, s, t, dem, out["closures"])
    return out


def _long_window(plan, s, t, dem, closures):
    """The same cells classified on ``s.c7_long`` tap samples after the same transient: how
    many classes each model changes, and each closure's agreement with the DEM read so."""
    n = s.c7_long
    dem_long = [_cls(plan, s, pt, t, n).kind for pt in ATLAS]
    out = {"samples": n, "dem": dem_long, "dem_changed": _changed(dem, dem_long), "closures": {}}
    for closure, v in closures.items():
        kinds = [_cls(plan, s, pt, t, n, "reduced", closure).kind for pt in ATLAS]
        out["closures"][closure] = {"kinds": kinds, "agreement": _agree(kinds, dem_long),
                                    "changed": _changed(v["kinds"], kinds)}
    return out


def _changed(a, b):
    return int(sum(x != y for x, y in zip(a, b)))


def _dem_against_itself(t, k, dem, closures):
    """The DEM's classes run again without a step (the shipped exact atlas, same protocol):
    how often the DEM agrees with itself, and each closure with that run."""
    exact = shipped_exact_atlas()
    if (exact["transient"], exact["keep"]) != (t, k):
        return {"source": exact["source"], "skipped": f"its protocol ({exact['transient']} + "
                f"{exact['keep']} taps) is not this report's ({t} + {k})"}
    return {"source": exact["source"], "kinds": exact["kinds"],
            "agreement_with_dem": _agree(exact["kinds"], dem),
            "closures": {c: _agree(v["kinds"], exact["kinds"]) for c, v in closures.items()}}


def _agree(a, b):
    return float(np.mean([x == y for x, y in zip(a, b)]))


# ----------------------------------------------------------------------------- C8
def plan_c8(plan, s):
    plan_c1(plan, s)
    plan_c3(plan, s)


def evidence_c8(plan, s):
    rows = []
    pts = [FIGS["fig1"]] + [pt for v in STUDIES.values() for pt in v]
    for pt in pts:
        run = plan.run(pt)
        if run.positions is None:
            continue
        c = _cls(plan, s, pt) if pt != FIGS["fig1"] else \
            classify_taps("dem", run.params, run.tap_samples[1:s.c1_taps + 1])
        if c.kind not in ("rest", "periodic") or _point(pt) in [r["point"] for r in rows]:
            continue
        p = run.params
        n = run.positions.shape[0]
        y1, yb = run.positions[:, 0], run.ybar_t[:n]
        offset = run.ybar[0] - run.y[0][0]
        excursion = float(np.max(np.abs(y1 - y1[0])) / p.d)
        paper = float(np.max(np.abs(y1 - yb / p.N)) / p.d)
        block = float(np.max(np.abs(y1 - (yb - offset))) / p.d)
        rows.append({"point": _point(pt), "kind": c.kind, "taps": round(run.t[n - 1] / p.T),
                     "y1_excursion": excursion, "paper_error": paper, "block_error": block,
                     "paper_ratio": paper / excursion, "block_ratio": block / excursion,
                     "N_y1_over_ybar_at_apex": float(p.N * y1[np.argmax(yb)] / yb.max())})
    return {"points": rows}


CLAIMS = {
    "C1": Claim("C1", "Fig. 1 (a/d = 0.5, f = 15 Hz) is periodic with period 1, and stays so "
                "over 100 taps.", plan_c1, evidence_c1),
    "C2": Claim("C2", "Figs. 2 and 4 are irregular; Fig. 3 (e_f = 1) differs drastically from "
                "Fig. 2, while at lower a/d the same change of e_f has no perceptible effect.",
                plan_c2, evidence_c2),
    "C3": Claim("C3", "In each parameter study (f = 10 Hz, a/d = 0.25 ... 1.5; a/d = 0.5, "
                "f = 5 ... 30 Hz) the regime goes from periodic to chaotic as gamma increases.",
                plan_c3, evidence_c3),
    "C4": Claim("C4", "gamma alone orders the regimes.", plan_atlas, evidence_c4),
    "C5": Claim("C5", "There are periodic windows at large gamma (Fig. 5: a/d = 1, f = 15 and "
                "20 Hz, 50 taps).", plan_c5, evidence_c5),
    "C6": Claim("C6", "The mass centre signals the column's transitions.", plan_atlas,
                evidence_c6),
    "C7": Claim("C7", "The reduced model (eq. 10, gamma_N) signals the same transitions as the "
                "DEM.", plan_c7, evidence_c7),
    "C8": Claim("C8", "y_1 ~ ybar/N holds in periodic cases.", plan_c8, evidence_c8),
}

__all__ = ["CLAIMS", "Claim"]
