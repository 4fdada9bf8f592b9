"""The reduced model's closures against the DEM: the numbers behind docs/closures.md.

    python benchmarks/closures.py           # about 7 minutes on 2 cores (5 with --samples 0)
    python benchmarks/closures.py --quick   # the default column only

Prints: the compact column's restitution against N and e; the column closure's calibrated
landing restitution; how closely each closure's z follows the DEM's ybar over 10 taps at Fig. 1
and at other columns (the calibration tap is at a/d = 0.6, f = 12 Hz, none of them); the
period class agreement over the shipped 6 x 6 atlas; its sensitivity to the restitutions; and
a model with one internal degree of freedom, the column as two blocks, against the same atlas,
and finer ones (4, 5 and 10 blocks); and how each of these agreements changes when the classes are read on ``--samples`` tap samples
(default 300) instead of the atlas' 60, after the same 40 transient taps.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

from tapcore import ColumnParams, closures, simulate_dem
from tapcore.analysis import classify, classify_taps
from tapcore.analysis.common import REST_TOL_W, REST_TOL_Y
from tapcore.models import model
from tapcore.reduced import CLOSURES, simulate_reduced
from tapcore.reduced_exact import simulate_reduced_exact

ROOT = Path(__file__).resolve().parent.parent


def tracking(p, taps=10):
    """max |ybar_DEM - z|/d over ``taps`` taps for each closure, and the DEM's largest rise."""
    dem = simulate_dem(p, taps, record=("ybar",))
    out = {"dem_rise": float((dem.ybar.max() - dem.ybar[0]) / p.d)}
    for c in CLOSURES:
        red = simulate_reduced(p, taps, closure=c, record=("ybar",), record_dt=1e-4)
        out[c] = float(np.max(np.abs(np.interp(dem.t, red.t, red.ybar) - dem.ybar)) / p.d)
    return out


def _atlas_cells():
    """The shipped DEM atlas' cells: ``(params, cell, spec)`` each."""
    from tapcore.sweep import GridSpec, open_atlas
    ds = open_atlas(ROOT / "assets" / "atlas_paper_dem.zarr")
    spec = GridSpec.from_json(ds.attrs["grid"])
    for a in ds.a_over_d.values:
        for f in ds.f.values:
            yield ColumnParams(**spec.base, a_over_d=float(a), f=float(f)), \
                ds.sel(a_over_d=a, f=f), spec


def atlas_agreement(kick=0.0, land=0.0):
    """Fraction of the shipped atlas' cells where the column ball (restitutions shifted by
    ``kick``, ``land``) has the DEM's class; and the other closures' (unshifted)."""
    agree, misses = {}, []
    names = ["column"] if (kick or land) else list(CLOSURES)
    for name in names:
        hits = []
        for p, cell, spec in _atlas_cells():
            b = closures.ball(p, name)
            if kick or land:
                b = replace(b, e_kick=b.e_kick + kick, e_land=b.e_land + land)
            r = simulate_reduced_exact(p, spec.transient + spec.taps, record=(), closure=b)
            c = classify_taps("reduced", p, r.tap_samples[-spec.taps:])
            hits.append(c.code + 1 == int(cell.regime))
            if name == "column" and not hits[-1]:
                misses.append(_miss(cell, p, c.kind))
        agree[name] = float(np.mean(hits))
    return agree, misses


def blocks(p, e_between, e_floor, k=2):
    """The column coarsened to ``k`` blocks of ``n = N/k`` spheres: the DEM at ``N = k`` with
    each block's mass ``n m`` and height ``n d``, its spring ``n`` springs ``K1`` in series,
    and the restitutions ``e_between`` (block on block) and ``e_floor``; the same drive."""
    if p.N % k:
        raise ValueError(f"k = {k} blocks do not divide N = {p.N} spheres")
    n = p.N / k
    return p.copy(N=k, d=n * p.d, rho=p.rho / n ** 2, K1=p.K1 / n, e_p=e_between,
                  e_f=e_floor, a_over_d=p.a_over_d / n)


def block_class(p, e_between, e_floor, taps, transient, windows=None, k=2):
    """The ``k`` blocks' period class, read as the DEM's is: on ``ybar`` over the column's
    ``d``, at rest within the same tolerances of the blocks' own rest height; with ``windows``,
    one class for each of the first ``windows[i]`` of the ``taps`` samples (one run)."""
    q = blocks(p, e_between, e_floor, k)
    run = simulate_dem(q, transient + taps, record=()).tap_samples[-taps:]
    rest = (np.abs(run["ybar"] - model("dem", q).rest_height()) / p.d <= REST_TOL_Y) & \
        (np.abs(run["w"]) / np.sqrt(p.g * p.d) <= REST_TOL_W)
    y, w = run["ybar"] / p.d, run["w"] / np.sqrt(p.g * p.d)
    if windows is None:
        return classify(y, rest=rest, chaos_samples=w)
    return tuple(classify(y[:n], rest=rest[:n], chaos_samples=w[:n]) for n in windows)


#: The restitutions of the blocks' one-tap misfit table.
MISFIT_VALUES = np.linspace(0.2, 0.98, 9)
#: The coarsenings beyond two blocks that the benchmark fits and scores.
MORE_BLOCKS = (4, 5, 10)


def block_misfit(values=MISFIT_VALUES, k=2):
    """rms ``|ybar_DEM - ybar_blocks|/d`` over one tap at ``CALIBRATION`` for each pair of
    restitutions (block on block: rows, on the floor: columns) of ``k`` blocks, as ``e_land``
    is calibrated."""
    p = ColumnParams(**closures.CALIBRATION)
    dem = simulate_dem(p, 1, record=("ybar",), record_dt=p.T / 2000)
    out = np.empty((values.size, values.size))
    for i, eb in enumerate(values):
        for j, ef in enumerate(values):
            run = simulate_dem(blocks(p, eb, ef, k), 1, record=("ybar",), record_dt=p.T / 8000)
            z = np.interp(dem.t, run.t, run.ybar)
            out[i, j] = np.sqrt(np.mean((z - dem.ybar) ** 2)) / p.d
    return values, out


def block_report(e_between, e_floor, k=2):
    """The ``k`` blocks against the DEM: the atlas' class agreement, and at Fig. 1 the largest
    ``|ybar_DEM - ybar_blocks|/d`` over 10 taps and the class over the atlas' protocol."""
    hits = []
    for p, cell, spec in _atlas_cells():
        c = block_class(p, e_between, e_floor, spec.taps, spec.transient, k=k)
        hits.append(c.code + 1 == int(cell.regime))
    p = ColumnParams(a_over_d=0.5, f=15.0)
    dem = simulate_dem(p, 10, record=("ybar",))
    run = simulate_dem(blocks(p, e_between, e_floor, k), 10, record=("ybar",),
                       record_dt=p.T / 2000)
    return {"k": k, "e_between": e_between, "e_floor": e_floor, "atlas": float(np.mean(hits)),
            "fig1": float(np.max(np.abs(np.interp(dem.t, run.t, run.ybar) - dem.ybar)) / p.d),
            "fig1_class": block_class(p, e_between, e_floor, spec.taps, spec.transient,
                                      k=k).kind}


def more_blocks(ks=MORE_BLOCKS):
    """Finer coarsenings, each at its least one-tap misfit over the ``MISFIT_VALUES`` grid (as
    the two blocks are fitted) and at the spheres' own restitutions, scored against the atlas
    and at Fig. 1; printed as a table."""
    p = ColumnParams()
    print(f"\nmore blocks:\n  {'k':>3} {'e_between':>9} {'e_floor':>8} {'misfit':>7} "
          f"{'atlas':>6} {'Fig. 1 max':>10} {'Fig. 1 class':>15}")
    rows = []
    for k in ks:
        values, misfit = block_misfit(k=k)
        i, j = np.unravel_index(np.argmin(misfit), misfit.shape)
        for (eb, ef), name in (((values[i], values[j]), "one-tap fit"),
                               ((p.e_p, p.e_f), "the spheres' e")):
            row = {**block_report(float(eb), float(ef), k), "from": name,
                   "misfit": float(misfit.min()) if name == "one-tap fit" else None}
            rows.append(row)
            fit = f"{'':7}" if row["misfit"] is None else f"{row['misfit']:7.3f}"
            print(f"  {k:3d} {eb:9.3f} {ef:8.3f} {fit} {row['atlas']:6.1%} "
                  f"{row['fig1']:9.2f}d {row['fig1_class']:>15}  {name}")
    return rows


def _miss(cell, p, kind):
    """A cell where the column ball's class is not the DEM's: the DEM's mass centre at the tap
    starts, above its rest height (is the column still up when the next tap comes?)."""
    from tapcore.sweep import REGIME_CODES
    up = cell.ybar.values - model("dem", p).rest_height() / p.d
    return {"a_over_d": p.a_over_d, "f": p.f, "dem": REGIME_CODES[int(cell.regime)],
            "column": kind, "median_up": float(np.median(up)), "max_up": float(up.max()),
            "up_fraction": float(np.mean(up > 0.1))}


def _window_classes(p, regime, spec, samples, fit):
    """One atlas cell's classes on the atlas' window and on ``samples`` taps (same transient):
    the DEM (Verlet at the atlas' preset), each closure's ball and the two blocks."""
    from tapcore.sweep import REGIME_CODES
    tr, n = spec.transient, spec.taps
    dem = simulate_dem(p, tr + samples, record=(), integrator="verlet").tap_samples[tr + 1:]
    row = {"a_over_d": p.a_over_d, "f": p.f, "atlas": REGIME_CODES[regime],
           "dem": (classify_taps("dem", p, dem[:n]).kind, classify_taps("dem", p, dem).kind)}
    for name in CLOSURES:
        run = simulate_reduced_exact(p, tr + samples, record=(), closure=closures.ball(p, name))
        s = run.tap_samples[tr + 1:]
        row[name] = (classify_taps("reduced", p, s[:n]).kind, classify_taps("reduced", p, s).kind)
    row["blocks"] = tuple(c.kind for c in block_class(p, *fit, samples, tr, (n, samples)))
    return row


def long_windows(samples, fit):
    """Each atlas cell classified on the atlas' samples and on ``samples`` (two processes);
    ``fit`` are the two blocks' restitutions."""
    cells = [(p, int(cell.regime), spec) for p, cell, spec in _atlas_cells()]
    with ProcessPoolExecutor(2) as ex:
        futures = [ex.submit(_window_classes, p, r, spec, samples, fit) for p, r, spec in cells]
        return [f.result() for f in futures]


def _print_windows(rows, atlas, samples):
    models = list(CLOSURES) + ["blocks"]
    same = all(r["dem"][0] == r["atlas"] for r in rows)
    print(f"  the DEM's class on the atlas' {atlas} samples is the atlas' in every cell: {same}")
    print(f"  same class as the DEM, each read on ({atlas}, {atlas}), ({atlas}, n) and (n, n) "
          f"samples, n = {samples} (model's window, DEM's window):")
    for m in models:
        agree = [np.mean([r[m][i] == r["dem"][j] for r in rows]) for i, j in ((0, 0), (0, 1),
                                                                             (1, 1))]
        print(f"  {m:>8}: " + ", ".join(f"{a:.0%}" for a in agree))
    print(f"  the cells where a class changes from {atlas} to {samples} samples ({atlas} -> "
          f"{samples}):")
    print(f"  {'a/d':>5} {'f':>5} " + " ".join(f"{m:>26}" for m in ["dem"] + models))
    for r in rows:
        if any(r[m][0] != r[m][1] for m in ["dem"] + models):
            print(f"  {r['a_over_d']:5.2f} {r['f']:5.1f} " + " ".join(
                f"{r[m][0] + ' -> ' + r[m][1] if r[m][0] != r[m][1] else r[m][0]:>26}"
                for m in ["dem"] + models))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", type=Path, help="also write the numbers here")
    ap.add_argument("--samples", type=int, default=None,
                    help="tap samples of the long classification (default 300, 0 with --quick; "
                         "0 skips it)")
    args = ap.parse_args(argv)
    if args.samples is None:
        args.samples = 0 if args.quick else 300
    atlas_samples = next(_atlas_cells())[2].taps
    if args.samples and not args.samples >= atlas_samples:
        ap.error(f"--samples {args.samples}: 0, or at least the atlas' {atlas_samples}")
    t0 = time.perf_counter()
    out = {"chain": {}, "columns": [], "sensitivity": []}
    print("compact column's restitution e_kick (one DEM collision, no gravity):")
    for e in ((0.95,) if args.quick else (0.8, 0.9, 0.95, 0.99)):
        row = {N: closures.column_restitution(ColumnParams(N=N, e_p=e, e_f=e))
               for N in ((1, 20) if args.quick else (1, 2, 5, 10, 20, 40, 100))}
        out["chain"][e] = row
        print(f"  e = {e}: " + ", ".join(f"N={N}: {v:.4f}" for N, v in row.items()))
    cols = [{}] if args.quick else [{}, {"N": 10}, {"N": 40}, {"e_p": 0.9, "e_f": 0.9},
                                    {"e_p": 0.99, "e_f": 0.99}, {"e_f": 1.0}]
    drives = [{"a_over_d": 0.5, "f": 15.0}] + ([] if args.quick else
                                               [{"a_over_d": 1.0, "f": 10.0}])
    print("\nmax |ybar_DEM - z| / d over 10 taps (column closure: e_kick, e_land):")
    print(f"  {'column':26} {'drive':18} {'N(1-e)':>7} {'e_kick':>7} {'e_land':>7} "
          f"{'DEM rise':>9} " + " ".join(f"{c:>9}" for c in CLOSURES))
    for col in cols:
        for drive in drives:
            p = ColumnParams(**col, **drive)
            b = closures.ball(p, "column")
            tr = tracking(p)
            out["columns"].append({"column": col, "drive": drive, "e_kick": b.e_kick,
                                   "e_land": b.e_land, **tr})
            print(f"  {json.dumps(col):26} {drive['a_over_d']:>4}, {drive['f']:>4} Hz     "
                  f"{p.N * (1 - p.e_p):7.2f} {b.e_kick:7.4f} {b.e_land:7.4f} "
                  f"{tr['dem_rise']:8.2f}d " + " ".join(f"{tr[c]:9.3g}" for c in CLOSURES))
    print("\nsame class as the shipped DEM atlas (6 x 6):")
    base, misses = atlas_agreement()
    out["atlas"], out["misses"] = base, misses
    print("  " + ", ".join(f"{k}: {v:.1%}" for k, v in base.items()))
    print("  the column closure's misses: the DEM's ybar/d at the tap starts, above rest")
    print(f"  {'a/d':>5} {'f':>5} {'DEM':>15} {'column':>15} {'median':>7} {'max':>6} {'> 0.1 d':>8}")
    for m in misses:
        print(f"  {m['a_over_d']:5.2f} {m['f']:5.1f} {m['dem']:>15} {m['column']:>15} "
              f"{m['median_up']:7.3f} {m['max_up']:6.2f} {m['up_fraction']:8.0%}")
    if not args.quick:
        print("column closure with shifted restitutions:")
        for dk, dl in ((0, -0.1), (0, -0.05), (0, 0.05), (0, 0.1), (-0.02, 0), (0.02, 0)):
            a = atlas_agreement(dk, dl)[0]["column"]
            out["sensitivity"].append({"d_kick": dk, "d_land": dl, "agreement": a})
            print(f"  e_kick {dk:+.2f}, e_land {dl:+.2f}: {a:.1%}")
    print("\ntwo blocks of N/2 spheres (the DEM at N = 2), against the DEM:")
    values, misfit = block_misfit()
    out["two_block_misfit"] = {"values": values.tolist(), "misfit": misfit.tolist()}
    print("  one-tap misfit at the calibration drive, rms |ybar_DEM - ybar|/d (rows: block on "
          "block, columns: on the floor):")
    print("        " + " ".join(f"{v:6.3f}" for v in values))
    for v, row in zip(values, misfit):
        print(f"  {v:6.3f}" + " ".join(f"{x:6.3f}" for x in row))
    half = ColumnParams(N=ColumnParams().N // 2)
    i, j = np.unravel_index(np.argmin(misfit), misfit.shape)
    k = int(np.argmin(misfit[-1]))  # the misfit's valley at the largest block-on-block value
    named = {(closures.landing_restitution(half), closures.column_restitution(half)):
             "e_land, e_kick at N/2", (float(values[i]), float(values[j])): "one-tap fit",
             (float(values[-1]), float(values[k])): "the valley's other end"}
    grid = list(named) + ([] if args.quick else
                          [(eb, ef) for eb in (0.4, 0.55, 0.7) for ef in (0.7, 0.85, 0.95)])
    out["two_blocks"] = []
    print(f"  {'e_between':>9} {'e_floor':>8} {'atlas':>6} {'Fig. 1 max':>10} {'Fig. 1 class':>15}")
    for eb, ef in grid:
        row = block_report(eb, ef)
        out["two_blocks"].append(row)
        print(f"  {eb:9.3f} {ef:8.3f} {row['atlas']:6.1%} {row['fig1']:9.2f}d "
              f"{row['fig1_class']:>15}  {named.get((eb, ef), '')}")
    out["more_blocks"] = [] if args.quick else more_blocks()
    if args.samples:
        fit = (float(values[i]), float(values[j]))
        print(f"\nclasses on {args.samples} tap samples instead of {atlas_samples} (two blocks: "
              f"the one-tap fit {fit[0]:.3f}, {fit[1]:.3f}):")
        out["windows"] = long_windows(args.samples, fit)
        _print_windows(out["windows"], atlas_samples, args.samples)
    print(f"\n({time.perf_counter() - t0:.0f} s)")
    if args.json:
        args.json.write_text(json.dumps(out, indent=1, default=str))


if __name__ == "__main__":
    main()
