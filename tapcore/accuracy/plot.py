"""The report's figure (matplotlib, the ``report`` extra): work-precision, error against step,
restitution and predictability horizon."""

from __future__ import annotations

import math
from pathlib import Path

from ..presets import DEM_FRACTIONS as PRESETS
from .lookup import INTERACTIVE_TOL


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
