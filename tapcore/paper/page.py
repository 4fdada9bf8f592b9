"""The report's Markdown page and its verdict table, written from the report's JSON alone."""

from __future__ import annotations

FIGURE_TEXT = {
    "fig1": "Fig. 1: a/d = 0.5, f = 15 Hz (spheres, mass centre dotted, the column closure's z "
            "dashed; triangles: tap starts)",
    "fig2": "Fig. 2: a/d = 1.5, f = 15 Hz",
    "fig3": "Fig. 3: Fig. 2 with e_f = 1",
    "fig4": "Fig. 4: a/d = 1, f = 30 Hz",
    "fig5": "Fig. 5: ybar/d at a/d = 1, f = 15 Hz (solid) and 20 Hz (dotted), 50 taps",
    "parting": "C2: distance of the tap samples of e_f = 0.95 and e_f = 1",
    "ordering": "C4: the atlas' classes against each grouping",
    "windows": "C5: the DEM near Fig. 5 and the map's periodic windows",
    "atlas": "C7: period classes over the 6 x 6 atlas, DEM and reduced model",
    "c8": "C8: y_1 against the closures' prediction at Fig. 1",
}


def table(report: dict) -> str:
    """The verdict table (Markdown)."""
    rows = ["| claim | the paper says | verdict | measured |", "|---|---|---|---|"]
    for key, c in report["claims"].items():
        said = c["statement"].replace("|", "\\|")
        got = (c.get("summary") or c.get("reason", "")).replace("|", "\\|")
        rows.append(f"| {key} | {said} | **{c['verdict']}** | {got} |")
    return "\n".join(rows)


def markdown(report: dict, figures: list[str]) -> str:
    s = report["settings"]
    out = [
        "# The paper's claims, tested on this DEM",
        "",
        ("Rosato, Blackmore, Tricoche, Urban and Zuo, *Dynamical systems model and discrete "
        "element simulations of a tapped granular column*: each claim is tested on this "
        "project's DEM (Walton-Braun contacts) at the paper's column, N = 20 spheres, "
        "tau_r = 0.4 s, e_p = e_f = 0.95, with d = 0.01 m, rho = 1200 kg/m^3, K1 = 2.8e5 N/m "
        "(physics.md), every run from rest.  Verdicts come from the rules in "
        "`tapcore/paper/verdicts.py`, applied to the numbers below; each claim's command "
        "reproduces it."),
        "",
        (f"Report `{s['name']}` (tapcore {report['tapcore_version']}): {report['runs']} runs, "
        f"{report['dem_taps']} DEM taps, {report['wall_s'] / 60:.1f} min on "
        f"{report['machine']['cpus']} cores (load {report['machine']['load_1min']:.1f}; "
        f"{report.get('cpu_s', 0) / 60:.1f} CPU min).  "
        f"Period classes: `tapcore.analysis.classify` on the tap samples "
        f"{s['transient'] + 1}-{s['transient'] + s['keep']} (rest, periodic, quasi-periodic by "
        f"the 0-1 test, chaotic)."),
        "",
        table(report),
        "",
    ]
    out += _figures(figures)
    for key, c in report["claims"].items():
        out += _claim(key, c)
    out += _closures(report)
    return "\n".join(out) + "\n"


def _figures(figures):
    out = ["## Figures", ""]
    for name, text in FIGURE_TEXT.items():
        if f"{name}.png" in figures:
            out += [f"![{text}]({name}.png)", "", f"*{text}*", ""]
    return out


def _claim(key, c):
    out = [f"## {key}: {c['verdict']}", "", f"*{c['statement']}*", ""]
    if c["verdict"] == "not computed":
        return out + [f"Not computed: {c.get('reason', '')}", "", f"`{c['command']}`", ""]
    out += [c["summary"] + ".", "", f"Reproduce: `{c['command']}`", ""]
    ev = c["evidence"]
    out += DETAILS.get(key, lambda ev: [])(ev)
    return out


def _rows(head, rows):
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    out += ["| " + " | ".join(str(x) for x in r) + " |" for r in rows]
    return out + [""]


def _kind(r):
    return f"{r['kind']} ({r['period']})" if r["kind"] in ("rest", "periodic") else r["kind"]


def _c3(ev):
    out = []
    for name, st in ev.items():
        out += [f"{name}:", ""]
        out += _rows(["a/d", "f (Hz)", "gamma", "class", "0-1 K"],
                     [(r["a_over_d"], r["f"], f"{r['gamma']:.3g}", _kind(r),
                       "-" if r["K"] is None else f"{r['K']:.2f}") for r in st["points"]])
    return out


def _c4(ev):
    head = ["cells", *next(iter(ev["orderings"].values()))]
    rows = [(name, *(("-" if v["fraction"] is None else f"{v['fraction']:.3f}")
                     for v in o.values())) for name, o in ev["orderings"].items()]
    return [(f"Fraction of cell pairs of different classes ordered as their classes (ties half; "
             f"classes: {ev['atlas_source']}).  At one e, gamma = 2 (1 + e) Gamma: the two "
             "order alike."), ""] + _rows(head, rows)


def _c5(ev):
    rows = [(r["a_over_d"], r["f"], r.get("N", 20), r.get("e", 0.95), f"{r['gamma']:.3g}",
             "yes" if r.get("in_map_window") else "", _kind(r), r["kind_within_perceptible"],
             r["column_kind"]) for r in ev["points"]]
    out = _rows(["a/d", "f (Hz)", "N", "e", "gamma", "in a map window", "DEM class",
                 "within 0.1 d", "column closure"], rows)
    m = ev["map"]
    for name, res in m["numeric"].items():
        if name != "seeds":
            out.append(f"- map (eq. 13, gamma with g), {name} ({m['numeric']['seeds']}): "
                       f"{_wins(res['windows'])}; at Fig. 5: "
                       + ", ".join(f"{f} Hz {k}" for f, k in res["at_fig5"].items()))
    for kind, res in m["period1"].items():
        out.append(f"- stable period-1 orbits of the map with {kind} "
                   f"({res['gamma_range'][0]:.3g}-{res['gamma_range'][1]:.3g}): "
                   f"{_wins(res['windows'], 'm')}")
    return out + [""]


def _wins(wins, label="period"):
    if not wins:
        return "none"
    text = ", ".join(f"{w['from']:.2f}-{w['to']:.2f} Hz ({label} "
                     f"{'/'.join(map(str, w['periods']))})" for w in wins[:8])
    return text + (f" and {len(wins) - 8} more" if len(wins) > 8 else "")


def _c6(ev):
    rows = [(r["a_over_d"], r["f"], r["kind"], r["majority"], f"{r['agree']:.0%}")
            for r in ev["points"]]
    return _rows(["a/d", "f (Hz)", "mass centre", "spheres' majority", "spheres agreeing"],
                 rows)


def _c7(ev):
    exact = ev.get("dem_exact", {}).get("closures", {})
    long = ev.get("long_window")
    longer = long["closures"] if long else {}
    rows = [(k, f"{v['agreement']:.0%}", f"{exact[k]:.0%}" if k in exact else "-",
             f"{longer[k]['agreement']:.0%}" if k in longer else "-",
             "; ".join(f"{n}: DEM {s['dem']}, reduced {s['reduced']}"
                       for n, s in v["studies"].items())) for k, v in ev["closures"].items()]
    on = f"on {long['samples']} samples" if long else "on more samples"
    return _rows(["closure", "same class as the DEM", "as the DEM without a step",
                  f"as the DEM, both {on}", "class changes (index along gamma)"], rows)


def _c8(ev):
    rows = [(r["point"]["a_over_d"], r["point"]["f"], r["taps"], f"{r['y1_excursion']:.3f}",
             f"{r['paper_error']:.3f}", f"{r['block_error']:.3f}") for r in ev["points"]]
    return _rows(["a/d", "f (Hz)", "taps", "max |y_1 - y_1 rest|/d", "max |y_1 - ybar/N|/d",
                  "max |y_1 - (ybar - c)|/d"], rows)


DETAILS = {"C3": _c3, "C4": _c4, "C5": _c5, "C6": _c6, "C7": _c7, "C8": _c8}


def _closures(report):
    cl = report.get("closures", {})
    if not cl:
        return []
    rows = [(k, f"{b['mass']:.4g}", f"{b['gravity']:.4g}", f"{b['e_kick']:.4f}",
             f"{b['e_land']:.4f}", f"{b['gamma']:.4g}") for k, b in cl["fig1"].items()]
    cal = cl["calibration"]
    return ["## The reduced model's closures", "",
            ("The ball each closure makes of eq. 8 at Fig. 1 (derivation: docs/closures.md).  "
            f"The column closure's landing restitution is calibrated on one DEM tap at "
            f"a/d = {cal['a_over_d']}, f = {cal['f']:g} Hz, tau_r = {cal['tau_r']} s; every "
            "point above is another."), ""] + _rows(
        ["closure", "mass (kg)", "gravity (m/s^2)", "e_kick", "e_land", "map gamma"], rows)
