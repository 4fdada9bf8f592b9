"""Verdicts from evidence: ``judge(key, evidence) -> (verdict, summary)``.

Every rule reads only the stored evidence, so a report's verdicts can be judged again from its
JSON.  "holds", "holds in part", "does not hold"; a claim whose runs failed is "not computed"
(set by the report, never here).
"""

from __future__ import annotations

import math

from .measures import PERCEPTIBLE

#: A periodic window's period must repeat this many times in the kept tap samples.
WINDOW_REPEATS = 6

HOLDS, PART, NOT = "holds", "holds in part", "does not hold"
NOT_COMPUTED = "not computed"
VERDICTS = (HOLDS, PART, NOT, NOT_COMPUTED)
REGULAR = ("rest", "periodic")
IRREGULAR = ("quasi-periodic", "chaotic")


def _kind(row):
    k = row["kind"]
    return f"{k} (period {row['period']})" if k in REGULAR else k


def c1(ev):
    one = ev["kind"] in REGULAR and ev["period"] == 1
    text = (f"{_kind(ev)} over {ev['taps']} taps: every tap rises {ev['rise_mean']:.2f} d "
            f"(spread {ev['rise_spread']:.1e} d)"
            + (" and returns to rest" if ev["kind"] == "rest" else "") + _state(ev))
    if one and ev["taps"] >= 100:
        return HOLDS, text
    if one:
        return PART, text + f"; checked over {ev['taps']} taps, not 100"
    return NOT, text


def _state(ev):
    """C1's step-free figures: the column's own state at the tap starts."""
    sf = ev.get("step_free")
    if not sf:
        return ""
    return (f"; the column's own state does not repeat: without a step, consecutive tap starts "
            f"differ by {sf['state_step_median']:.2g} (median, scaled positions, velocities and "
            f"a_max) while the mass centre moves by at most {sf['ybar_step_max']:.1g} d (the "
            f"classification's tolerance: {ev['tol']:.1g} d), and the tangent exponent is "
            f"{sf['tangent']:+.3g} per tap: the landing's chaos, below what the mass centre "
            "shows")


def c2(ev):
    figs = ev["figs"]
    irregular = all(figs[f]["kind"] in IRREGULAR for f in ("fig2", "fig4"))
    hi, lo = ev["a/d = 1.5"], ev["a/d = 0.5"]
    drastic = hi["first_1d"] is not None
    quiet = lo.get("max_t", lo["max_tap"]) < ev["perceptible_d"]
    rate = "" if hi["growth_per_tap"] is None else f", growing x{_exp(hi['growth_per_tap'])} a tap"
    text = (f"Fig. 2 {_kind(figs['fig2'])}, Fig. 4 {_kind(figs['fig4'])}; e_f 0.95 -> 1 at "
            f"a/d = 1.5: tap samples part by 1 d at tap "
            f"{hi['first_1d'] if drastic else 'never'} of {ev['taps']}{rate} (max "
            f"{hi['max_tap']:.2g} d); at a/d = 0.5: ybar(t) differs by at most "
            f"{lo.get('max_t', lo['max_tap']):.2g} d")
    n = irregular + drastic + quiet
    return (HOLDS if n == 3 else PART if n else NOT), text


def _exp(x):
    import math
    return f"{math.exp(x):.2g}"


def c3(ev):
    parts, full, part = [], 0, 0
    for name, st in ev.items():
        seq = " -> ".join(r["kind"] for r in st["points"])
        full += st["regular_then_irregular"] and st["chaotic_after"]
        part += st["regular_then_irregular"]
        parts.append(f"{name}: {seq}")
    n = len(ev)
    text = "; ".join(parts) + " as gamma rises"
    if full == n:
        return HOLDS, text + ("; one change from regular to irregular in each, with chaos after "
                              "it" + ("" if all(st["monotone"] for st in ev.values()) else
                                      ", though not ordered within the irregular classes"))
    if part == n:
        return PART, text + "; one change from regular to irregular in each, but the 0-1 " \
            "test does not call any point after it chaotic in every study"
    return (PART if part else NOT), text


def c4(ev):
    atlas = ev["orderings"]["atlas"]
    gam = atlas["gamma"]["fraction"]
    best = max(atlas, key=lambda g: atlas[g]["fraction"])
    studies = [v["gamma"]["fraction"] for k, v in ev["orderings"].items() if k != "atlas"]
    fr = ", ".join(f"{g} {v['fraction']:.3f}" for g, v in atlas.items())
    text = f"fraction of atlas cell pairs ordered as their classes: {fr}"
    ce = ev.get("gamma_counterexample")
    if ce:
        r, i = ce["regular"], ce["irregular"]
        text += (f"; e.g. a/d = {r['a_over_d']}, f = {r['f']:g} Hz (gamma {r['gamma']:.3g}) is "
                 f"{r['kind']} while a/d = {i['a_over_d']}, f = {i['f']:g} Hz (gamma "
                 f"{i['gamma']:.3g}) is {i['kind']}")
    if gam == 1.0 and all(x in (1.0, None) for x in studies):
        return HOLDS, text
    if atlas[best]["fraction"] > gam:
        return NOT, text + f"; {best} orders them best"
    return PART, text


def is_window(row, key="kind", period="period"):
    """A periodic window: periodic, or periodic through rest with a period above 1 (period-1
    rest is the ordinary low-gamma regime), with flights: a tap sample at least 0.1 d above
    rest (a column that never leaves the floor by more is at rest to within 0.1 d), seen
    repeating at least ``WINDOW_REPEATS`` times in the kept samples."""
    flies = row.get("height", 1.0) >= PERCEPTIBLE
    sure = row[period] * WINDOW_REPEATS <= row.get("samples", math.inf)
    return flies and sure and (row[key] == "periodic" or (row[key] == "rest" and row[period] > 1))


def c5(ev):
    strict = [r for r in ev["points"] if is_window(r)]
    loose = [r for r in ev["points"]
             if is_window(r, "kind_within_perceptible", "period_within_perceptible")]
    atlas = [c for c in ev["atlas_periodic_within_perceptible"]
             if is_window(c, "kind_within_perceptible", "period_within_perceptible")]
    at_fig5 = [r for r in strict + loose if r["a_over_d"] == 1.0 and r["f"] in (15.0, 20.0)
               and "N" not in r and "e" not in r]
    m = ev["map"]
    wins = m["numeric"]["from rest or a period-1 orbit"]["windows"]
    rest = m["numeric"]["from rest"]["windows"]
    span = f"f = {m['f'][0]:g}-{m['f'][1]:g} Hz at a/d = 1"
    text = (f"DEM ({len(ev['points'])} points near Fig. 5, {ev['taps']} taps each): "
            f"{len(strict)} periodic" + (f" ({_where(strict)})" if strict else "")
            + f", {len(loose)} periodic to within 0.1 d"
            + (f" ({_where(loose)})" if loose else "")
            + "; over the atlas, periodic to within 0.1 d at "
            + (_where(atlas, "period_within_perceptible", "kind_within_perceptible") if atlas
               else "no cell but the rest ones")
            + f"; the map (eq. 13, gamma with g) over {span}: {len(wins)} periodic windows "
            f"(total width {sum(w['to'] - w['from'] for w in wins):.2f} Hz), {len(rest)} "
            f"reached from rest")
    inside = [r for r in ev["points"] if r.get("in_map_window")]
    if inside:
        text += (f"; inside {len(inside)} of them the DEM is "
                 + ", ".join(sorted({r["kind"] for r in inside})))
    if at_fig5:
        return HOLDS, text
    return (PART if strict or loose or atlas else NOT), text


def _where(rows, period="period", kind="kind"):
    out = []
    for r in rows[:4]:
        extra = "".join(f", {k} = {r[k]}" for k in ("N", "e") if k in r)
        out.append(f"a/d = {r['a_over_d']}, f = {r['f']:g}{extra} (gamma {r['gamma']:.3g}): "
                   f"{r[kind]} (period {r[period]})")
    return "; ".join(out) + (" ..." if len(rows) > 4 else "")


def c6(ev):
    from .measures import regularity
    pts = ev["points"]
    same = sum(r["kind"] == r["majority"] for r in pts)
    same_reg = sum(regularity(r["kind"]) == regularity(r["majority"]) for r in pts)
    n = len(pts)
    agree = sum(r["agree"] for r in pts) / n
    st = ev["studies"]
    reg = [v["regular/irregular"] for v in st.values()]
    match = [v["mass_centre"] == v["majority"] for v in reg]
    text = (f"the mass centre's class is the spheres' majority class at {same} of {n} points "
            f"(regular or not alike at {same_reg}; on average {agree:.0%} of the spheres share "
            f"its class); along the studies it turns irregular where the spheres' majority does "
            f"in {sum(match)} of {len(match)} ("
            + "; ".join(f"{k}: {v['regular/irregular']['spheres_same']}/"
                        f"{v['regular/irregular']['n_spheres']} spheres with it" for k, v in
                        st.items()) + ")")
    if all(match) and same_reg == n:
        return HOLDS, text
    return (PART if any(match) else NOT), text


def c7(ev):
    cl = ev["closures"]
    paper = cl["paper"]
    match = [v["dem"] == v["reduced"] for v in paper["studies"].values()]
    text = (f"same class as the DEM ({ev['atlas_source']}) in "
            + ", ".join(f"{v['agreement']:.0%} of cells with closure '{k}'" for k, v in cl.items())
            + " (regular or not alike: "
            + ", ".join(f"{v['agreement_regular_irregular']:.0%}" for v in cl.values())
            + "; against the labels the shipped atlas stores: "
            + ", ".join(f"{v['agreement_stored_labels']:.0%}" for v in cl.values())
            + f"); eq. 10 turns irregular where the DEM does in {sum(match)} of {len(match)} "
            "studies" + _itself(ev.get("dem_exact")) + _longer(ev.get("long_window")))
    agreement = paper["agreement"]
    if ev.get("long_window"):  # a class read on the atlas' window must survive a longer one
        agreement = min(agreement, ev["long_window"]["closures"]["paper"]["agreement"])
    if agreement >= 0.8 and all(match):
        return HOLDS, text
    if agreement >= 0.5 or any(match):
        return PART, text
    return NOT, text


def _longer(long):
    """The atlas classified again on more tap samples."""
    if not long:
        return ""
    cl = long["closures"]
    n = long["dem_changed"]
    return (f"; read on {long['samples']} tap samples instead, the DEM changes class in "
            f"{n} cell{'' if n == 1 else 's'}, the closures in "
            + ", ".join(str(v["changed"]) for v in cl.values())
            + ", and they agree with the DEM in "
            + ", ".join(f"{v['agreement']:.0%}" for v in cl.values()))


def _itself(exact):
    """The DEM against itself: the same cells run without a step."""
    if not exact:
        return ""
    if "skipped" in exact:
        return f"; the DEM without a step: not compared ({exact['skipped']})"
    return (f"; the DEM run again without a step (exact integrator) has its own class in "
            f"{exact['agreement_with_dem']:.0%} of cells, and the closures agree with that run "
            "in " + ", ".join(f"{v:.0%}" for v in exact["closures"].values()))


def c8(ev):
    rows = ev["points"]
    if not rows:
        return NOT_COMPUTED, "no periodic case among the runs"
    worst = max(rows, key=lambda r: r["paper_ratio"])
    text = (f"{len(rows)} periodic cases: |y_1 - ybar/N| reaches {worst['paper_error']:.2f} d "
            f"against y_1's own excursion {worst['y1_excursion']:.2f} d (ratio "
            f"{worst['paper_ratio']:.2f}, at a/d = {worst['point']['a_over_d']}, "
            f"f = {worst['point']['f']:g} Hz); y_1 = ybar - (N-1)d/2 errs by "
            f"{max(r['block_error'] for r in rows):.2f} d at most; both are exact at rest")
    r = worst["paper_ratio"]
    return (HOLDS if r < 0.1 else PART if r < 0.5 else NOT), text


JUDGES = {"C1": c1, "C2": c2, "C3": c3, "C4": c4, "C5": c5, "C6": c6, "C7": c7, "C8": c8}


def judge(key: str, evidence: dict) -> tuple[str, str]:
    return JUDGES[key](evidence)
