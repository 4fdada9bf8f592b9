"""The report's PNG figures, drawn from its JSON alone (so ``--replot`` redraws them)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

KIND_CODES = {"rest": 0, "periodic": 1, "quasi-periodic": 2, "chaotic": 3}
KIND_COLOURS = ("#4c72b0", "#55a868", "#dd8452", "#c44e52")


def plot_all(report: dict, out: Path) -> list[Path]:
    """Every figure whose data the report holds; a figure whose data is missing is skipped."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs, claims = report.get("figures", {}), report["claims"]
    makers = {f"fig{i}": (lambda ax, i=i: _column(ax, figs[f"fig{i}"])) for i in range(1, 5)}
    makers.update({
        "fig5": lambda ax: _fig5(ax, figs["fig5"]),
        "parting": lambda ax: _parting(ax, claims["C2"]["evidence"]),
        "ordering": None,
        "windows": lambda ax: _windows(ax, claims["C5"]["evidence"]),
        "atlas": None,
        "c8": lambda ax: _c8(ax, figs["fig1"]),
    })
    paths = []
    for name, make in makers.items():
        try:
            if name == "ordering":
                fig = _ordering(plt, claims["C4"]["evidence"])
            elif name == "atlas":
                fig = _atlas(plt, claims["C7"]["evidence"])
            else:
                fig, ax = plt.subplots(figsize=(11, 5.5))
                make(ax)
                fig.tight_layout()
        except (KeyError, TypeError, ValueError, IndexError):
            plt.close("all")
            continue
        path = out / f"{name}.png"
        fig.savefig(path, dpi=80)
        plt.close(fig)
        paths.append(path)
    return paths


def _column(ax, d):
    if "error" in d:
        raise KeyError(d["error"])
    t = np.array(d["t"])
    pos = np.array(d["positions"])
    ax.plot(t[:pos.shape[0]], pos, color="0.45", lw=0.6)
    ax.plot(t, d["ybar"], "k:", lw=2.2, label="mass centre (DEM)")
    if d.get("z"):
        ax.plot(d["z"]["t"], d["z"]["ybar"], "r--", lw=1.2, label="z, column closure")
    T = t[-1] / d["taps"]
    ax.plot(T * np.arange(d["taps"]), np.zeros(d["taps"]), "k^", ms=7, clip_on=False)
    pt = d["point"]
    extra = "".join(f", {k} = {v}" for k, v in pt.items() if k not in ("a_over_d", "f"))
    ax.set(xlabel="t (s)", ylabel="y / d", ylim=(0, None),
           title=f"a/d = {pt['a_over_d']}, f = {pt['f']:g} Hz{extra}, N = 20")
    ax.legend(loc="upper right", fontsize=8)


def _fig5(ax, d):
    for (f, tr), ls in zip(d.items(), ("-", ":")):
        ax.plot(tr["t"], tr["ybar"], ls, color="k", lw=1.0, label=f"f = {float(f):g} Hz")
    ax.set(xlabel="t (s)", ylabel="ybar / d", title="a/d = 1, 50 taps (DEM)")
    ax.legend(fontsize=8)


def _parting(ax, ev):
    for name, ls in (("a/d = 1.5", "-o"), ("a/d = 0.5", "-s")):
        sep = np.maximum(np.array(ev[name]["sep"]), 1e-12)
        ax.semilogy(np.arange(sep.size), sep, ls, ms=3, label=f"{name}, f = 15 Hz")
    ax.axhline(ev["perceptible_d"], color="0.5", lw=0.8, ls="--", label="0.1 d")
    ax.set(xlabel="tap k", ylabel="|ybar_k(e_f = 1) - ybar_k(e_f = 0.95)| / d",
           title="C2: how fast the tap samples part")
    ax.legend(fontsize=8)


def _ordering(plt, ev):
    cells = ev["cells"]
    from ..params import ColumnParams
    from .measures import groupings
    ps = [ColumnParams(a_over_d=c["a_over_d"], f=c["f"]) for c in cells]
    codes = np.array([KIND_CODES[c["kind"]] for c in cells])
    groups = groupings(ps)
    fig, axs = plt.subplots(1, len(groups), figsize=(14, 3.6), sharey=True)
    jitter = np.random.default_rng(0).uniform(-0.12, 0.12, codes.size)
    for ax, (name, x) in zip(axs, groups.items()):
        ax.scatter(x, codes + jitter, c=[KIND_COLOURS[k] for k in codes], s=18)
        fr = ev["orderings"]["atlas"][name]["fraction"]
        ax.set(xscale="linear" if name == "a/d" else "log", xlabel=name,
               title=f"{name}: {fr:.3f}")
    axs[0].set_yticks(range(4), list(KIND_CODES))
    fig.suptitle(f"C4: atlas classes ({ev['atlas_source']}) against each grouping; title: "
                 "fraction of pairs ordered", fontsize=9)
    fig.tight_layout()
    return fig


def _windows(ax, ev):
    rows = [r for r in ev["points"] if "N" not in r and "e" not in r and r["a_over_d"] == 1.0]
    for w in ev["map"]["numeric"]["from rest or a period-1 orbit"]["windows"]:
        ax.axvspan(w["from"] - 0.005, w["to"] + 0.005, color="#55a868", alpha=0.35, lw=0)
    for r in rows:
        ax.plot(r["f"], KIND_CODES[r["kind"]], "o", color=KIND_COLOURS[KIND_CODES[r["kind"]]])
        ax.plot(r["f"], KIND_CODES[r["column_kind"]] + 0.15, "x", color="k")
    ax.set_yticks(range(4), list(KIND_CODES))
    ax.set(xlabel="f (Hz) at a/d = 1", ylim=(-0.5, 3.5),
           title="C5: DEM class (dots), column closure (crosses); shaded: the map's periodic "
                 "windows (eq. 13, any seed)")


def _atlas(plt, ev):
    from .plan import AMPLITUDES, FREQUENCIES
    grids = [("DEM", ev["dem"])] + [(f"closure '{k}': {v['agreement']:.0%}", v["kinds"])
                                    for k, v in ev["closures"].items()]
    fig, axs = plt.subplots(1, len(grids), figsize=(4 * len(grids), 3.8))
    from matplotlib.colors import ListedColormap
    cmap = ListedColormap(KIND_COLOURS)
    for ax, (title, kinds) in zip(axs, grids):
        g = np.array([KIND_CODES[k] for k in kinds]).reshape(len(AMPLITUDES), len(FREQUENCIES))
        ax.imshow(g, origin="lower", cmap=cmap, vmin=-0.5, vmax=3.5, aspect="auto")
        ax.set_xticks(range(len(FREQUENCIES)), [f"{f:g}" for f in FREQUENCIES])
        ax.set_yticks(range(len(AMPLITUDES)), [f"{a:g}" for a in AMPLITUDES])
        ax.set(xlabel="f (Hz)", ylabel="a/d", title=title)
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for c in KIND_COLOURS]
    fig.legend(handles, list(KIND_CODES), loc="lower center", ncol=4, fontsize=8)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    return fig


def _c8(ax, d):
    t = np.array(d["t"])
    pos = np.array(d["positions"])
    n = pos.shape[0]
    y1 = pos[:, 0] - pos[0, 0]
    yb = np.array(d["ybar"][:n]) - d["rest_ybar"]
    ax.plot(t[:n], y1, "b-", lw=1.2, label="y_1 - y_1(rest)  (DEM, sphere 1)")
    ax.plot(t[:n], yb / pos.shape[1], "r--", lw=1.2, label="(ybar - ybar_rest)/N  (paper)")
    ax.plot(t[:n], yb, "k:", lw=1.2, label="ybar - ybar_rest  (block, column)")
    ax.set(xlabel="t (s)", ylabel="height above rest / d", title="C8 at Fig. 1")
    ax.legend(fontsize=8)
