"""The exact DEM integrator (``tapcore.dem_exact``) against Verlet at the interactive preset, and
its tangent Lyapunov exponents beside Benettin's finite-size ones.

    python benchmarks/bench_dem_exact.py [--repeat 3] [--N 1,2,3,4,6,8,12,16,20]
        [--lyapunov-taps 100,200] [--skip-cost] [--skip-lyapunov]
        [--separations 1e-9,1e-7,1e-5,1e-4] [--pieces 100] [--separation-taps 20]
        [--skip-separations] [--timeline-taps 3] [--skip-timeline] [--json out.json]
    python benchmarks/bench_dem_exact.py --restitution-table [--repeat 3]
    python benchmarks/bench_dem_exact.py --compile [--repeat 3]

Cost: CPU time per tap (best of ``--repeat`` rounds; this process's CPU time, the machine is
shared) of two taps without recording, continuing each integrator's own state after one tap,
at the paper's Figs. 1, 2 and 4 (``tau_r = 0.4 s``, law A): Verlet at ``dt_default`` (the
interactive preset) and the exact integrator, their ratio (Verlet / exact: above 1 the exact
integrator is faster; the target is 10 at ``N = 20``, Fig. 1), the exact run's events per tap,
its cost in Verlet sphere-steps (``tapcore.dem_choice.EXACT_COST``'s unit) and what ``auto``
picks; then Fig. 1 at stiffer ``K1`` and at ``e = 0.5``, ``0.8`` and ``1``.  The last ``N``
where the exact integrator is faster is printed per figure.  numba's compile is excluded (one
warm-up run of each before the clock).  ``--restitution-table`` measures only
``dem_choice.RESTITUTION_FACTOR`` (Fig. 1, ``e`` from 0.5 to 1, ``N`` up to 12).

``--compile`` measures only numba's first compile: the wall time of one tap of each integrator
(``N = 3``) in fresh processes with an empty numba cache (a fresh machine's first run), and the
kernel functions compiled in more than one version (a literal int argument gets its own).

Lyapunov (``N = 20``): the largest exponent per tap from the tangent dynamics of the exact
integrator after 20 transient taps, the running average after each of ``--lyapunov-taps`` taps
of one run (their relative difference is the convergence), beside Benettin's finite-size estimate (Verlet at the default
step, ``delta0 = 0.03``, 100 taps after 20) and ``classify_taps``' class.

Separations (``N = 20``): Benettin on the exact integrator at each of ``--separations``, over
``--separation-taps`` taps after 20, pulled back once a tap and ``--pieces`` times a tap, beside
the tangent exponent along the same orbit as the pieces' (``tangent(..., pieces=)``) and along
the unsplit one (the two orbits part within taps, so their short averages differ), and how far
apart the states at consecutive tap starts are in the same scaled norm.

Timeline (``N = 20``): where within a tap the events fall and the tangent vector grows, per
window of 50 ms of the rest (the pulse first), at Figs. 1, 2 and 4 and at Fig. 1 with
``e = 0.5``: events, collisions (onsets), forces resumed inside the residual overlap, the
contacts with events (0 = floor) and the log growth of one tangent vector, per tap over
``--timeline-taps`` taps after 20.

Prints tables, then the same numbers as JSON.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import subprocess
import sys
import tempfile
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np

from tapcore import ColumnParams
from tapcore import dem_exact_kernel as K
from tapcore.analysis import classify_taps
from tapcore.analysis.lyapunov import benettin, tangent
from tapcore.dem import simulate_dem
from tapcore.dem_choice import choose, verlet_cost
from tapcore.dem_exact import ExactTrajectory, tap_start_states

FIGS = {"fig1": {"a_over_d": 0.5, "f": 15.0}, "fig2": {"a_over_d": 1.5, "f": 15.0},
        "fig4": {"a_over_d": 1.0, "f": 30.0}}
#: Stiffer columns at Fig. 1, where ``auto``'s table picks the exact integrator at larger N.
STIFF = [(8, 1e7), (12, 1e7), (8, 1e8), (12, 1e8)]
#: Other restitutions at Fig. 1, around the last ``N`` where ``auto`` picks exact.
RESTITUTIONS = [(N, e) for e in (0.5, 0.8, 1.0) for N in (3, 6, 8, 12)]


def per_tap(p, integrator, repeat):
    """``(CPU seconds per tap, events per tap)`` of two taps continuing one."""
    state = simulate_dem(p, 1, record=(), integrator=integrator).final_state
    best, events = float("inf"), None
    for _ in range(repeat):
        t0 = time.process_time()
        res = simulate_dem(p, 2, record=(), integrator=integrator, state=state)
        best = min(best, (time.process_time() - t0) / 2)
        events = res.stats.get("events_per_tap")
    return best, (None if events is None else sum(events) / len(events))


def cost_rows(Ns, repeat):
    cases = [(fig, ColumnParams(N=N, **kw)) for fig, kw in FIGS.items() for N in Ns]
    cases += [(f"fig1 K1={K1:.0e}", ColumnParams(N=N, K1=K1)) for N, K1 in STIFF]
    cases += [(f"fig1 e={e:g}", ColumnParams(N=N, e=e)) for N, e in RESTITUTIONS]
    rows = []
    for fig, p in cases:
        N = p.N
        tv, _ = per_tap(p, "verlet", repeat)
        te, ev = per_tap(p, "exact", repeat)
        rows.append({"fig": fig, "N": N, "verlet_s": tv, "exact_s": te, "ratio": tv / te,
                     "events_per_tap": ev, "exact_sphere_steps": te / tv * verlet_cost(p),
                     "auto": choose(p)[0]})
        r = rows[-1]
        print(f"{fig:13s} {N:4d} {tv:10.4f} {te:10.4f} {r['ratio']:8.2f} {ev:10.0f} "
              f"{r['exact_sphere_steps']:12.3g} {r['auto']:>7s}", flush=True)
    return rows


def cost_section(Ns, repeat):
    print("cost per tap (CPU s), tau_r = 0.4 s, law A; ratio = Verlet / exact")
    print(f"{'fig':13s} {'N':>4s} {'verlet':>10s} {'exact':>10s} {'ratio':>8s} {'events':>10s} "
          f"{'exact (s-s)':>12s} {'auto':>7s}")
    rows = cost_rows(Ns, repeat)
    for fig in FIGS:
        paying = [r["N"] for r in rows if r["fig"] == fig and r["ratio"] > 1.0]
        slower = [r["N"] for r in rows if r["fig"] == fig and r["ratio"] <= 1.0]
        print(f"{fig}: exact faster at N = {paying}, slower at N = {slower}")
    picked = [r for r in rows if r["auto"] == "exact"]
    print(f"auto picks exact in {len(picked)} cases; exact slower in "
          f"{sum(r['ratio'] <= 1.0 for r in picked)} of them, min ratio there "
          f"{min((r['ratio'] for r in picked), default=float('nan')):.2f}")
    return rows


#: The restitution table's grid (Fig. 1, default ``K1``): ``dem_choice.RESTITUTION_FACTOR``.
TABLE_E = (0.5, 0.7, 0.8, 0.9, 0.95, 0.98, 1.0)
TABLE_N = (1, 2, 3, 4, 6, 8, 12)


def restitution_table(repeat):
    """The exact integrator's cost at Fig. 1 in Verlet sphere-steps over ``TABLE_E x TABLE_N``,
    and its ratio to the cost at ``e = 0.95`` in the same run: ``dem_choice``'s factor."""
    cost = {}
    print(f"{'e':>5s} {'N':>4s} {'verlet':>10s} {'exact':>10s} {'ratio':>8s} {'events':>10s} "
          f"{'exact (s-s)':>12s}")
    for e in TABLE_E:
        for N in TABLE_N:
            p = ColumnParams(N=N, e=e)
            tv, _ = per_tap(p, "verlet", repeat)
            te, ev = per_tap(p, "exact", repeat)
            cost[e, N] = te / tv * verlet_cost(p)
            print(f"{e:5.2f} {N:4d} {tv:10.4f} {te:10.4f} {tv / te:8.2f} {ev:10.0f} "
                  f"{cost[e, N]:12.3g}", flush=True)
    factor = {e: {N: round(cost[e, N] / cost[0.95, N], 2) for N in TABLE_N} for e in TABLE_E}
    print("RESTITUTION_FACTOR =", factor)
    return [{"e": e, "N": N, "exact_sphere_steps": c, "factor": factor[e][N]}
            for (e, N), c in cost.items()]


#: One fresh process's first taps: compile times and the kernels' functions in several versions.
COMPILE_PROBE = """
import json, time
from numba.core.registry import CPUDispatcher
from tapcore import ColumnParams, dem_exact_kernel, roots
from tapcore.dem import simulate_dem
out = {}
for integ in ("exact", "verlet"):
    t0 = time.perf_counter()
    simulate_dem(ColumnParams(N=3), 1, record=(), integrator=integ)
    out[integ] = time.perf_counter() - t0
out["versions"] = {f"{m.__name__}.{n}": len(f.overloads) for m in (dem_exact_kernel, roots)
                   for n in dir(m) if isinstance(f := getattr(m, n), CPUDispatcher)
                   and len(f.overloads) > 1}
print(json.dumps(out))
"""


def compile_rows(repeat):
    """``COMPILE_PROBE`` in ``repeat`` fresh processes, each with an empty numba cache."""
    rows = []
    for k in range(repeat):
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            run = subprocess.run([sys.executable, "-c", COMPILE_PROBE], env=env, check=True,
                                 capture_output=True, text=True)
        rows.append(json.loads(run.stdout.strip().splitlines()[-1]))
        r = rows[-1]
        print(f"{k:5d} {r['exact']:10.1f} {r['verlet']:10.1f}  {r['versions'] or 'none'}",
              flush=True)
    return rows


def lyapunov_rows(lengths):
    rows = []
    for fig, kw in FIGS.items():
        p = ColumnParams(N=20, **kw)
        t0 = time.process_time()
        b = benettin("dem", p, integrator="verlet")
        tb = time.process_time() - t0
        samples = simulate_dem(p, 120, record=(), integrator="verlet").tap_samples[20:]
        cls = classify_taps("dem", p, samples).kind
        row = {"fig": fig, "benettin": b.largest, "benettin_cpu_s": tb, "class": cls}
        t0 = time.process_time()
        running = tangent("dem", p, n=max(lengths), integrator="exact").running
        row["tangent_cpu_s"] = time.process_time() - t0
        for n in lengths:
            row[f"tangent_{n}"] = float(running[n - 1])
        a, b2 = row[f"tangent_{lengths[0]}"], row[f"tangent_{lengths[-1]}"]
        row["tangent_rel_change"] = abs(a - b2) / max(abs(b2), 1e-300)
        rows.append(row)
        print(f"{fig:5s} {cls:>15s} {row['benettin']:10.4f} "
              + " ".join(f"{row[f'tangent_{n}']:10.4f}" for n in lengths)
              + f" {row['tangent_rel_change']:8.3f}", flush=True)
    return rows


def tap_start_spread(p, state, taps):
    """How far apart the column's states at consecutive tap starts are, in the tangent's scaled
    norm (``ExactTrajectory.scales``), over ``taps`` taps from ``state``: the median, the range,
    and the medians of the positions', velocities' and ``a_max``'s parts."""
    D, N = np.diff(tap_start_states(p, state, taps), axis=0), p.N
    d = np.linalg.norm(D, axis=1)
    part = {k: float(np.median(np.linalg.norm(D[:, s], axis=1))) for k, s in
            (("positions", slice(0, N)), ("velocities", slice(N, 2 * N)),
             ("a_max", slice(2 * N, 3 * N)))}
    return {"spread_median": float(np.median(d)), "spread_min": float(d.min()),
            "spread_max": float(d.max()), **{f"spread_{k}": v for k, v in part.items()}}


def separation_rows(separations, pieces, taps):
    rows = []
    for fig, kw in FIGS.items():
        p = ColumnParams(N=20, **kw)
        # every estimate starts after the same 20 taps: 19 run once here, the last by each
        s19 = simulate_dem(p, 19, record=(), integrator="exact").final_state
        run = {"n": taps, "transient": 1, "state": s19, "integrator": "exact"}
        row = {"fig": fig, "tangent": tangent("dem", p, **run).largest,
               "tangent_pieces": tangent("dem", p, pieces=pieces, **run).largest}
        print(f"{fig:5s} tangent {row['tangent']:8.3f}, along the pieces' orbit "
              f"{row['tangent_pieces']:8.3f}", flush=True)
        s20 = simulate_dem(p, 1, record=(), integrator="exact", state=s19).final_state
        row.update(tap_start_spread(p, s20, taps))
        print(f"      consecutive tap starts differ by {row['spread_median']:.2g} (median; "
              f"{row['spread_min']:.2g}-{row['spread_max']:.2g}): positions "
              f"{row['spread_positions']:.2g}, velocities {row['spread_velocities']:.2g}, "
              f"a_max {row['spread_a_max']:.2g}", flush=True)
        for d0 in separations:
            once = benettin("dem", p, delta0=d0, **run).largest
            split = benettin("dem", p, delta0=d0, pieces=pieces, **run).largest
            row[f"once_{d0:g}"], row[f"pieces_{d0:g}"] = once, split
            print(f"      delta0 {d0:8.0e}  once a tap {once:8.3f}  in {pieces} pieces "
                  f"{split:8.3f}  ({split / row['tangent_pieces'] - 1:+.1%} of the tangent "
                  "along it)", flush=True)
        rows.append(row)
    return rows


#: The timeline's windows: the pulse, then the rest in windows of ``TIMELINE_WINDOW`` seconds.
TIMELINE_WINDOW = 0.05
TIMELINE_CASES = {"fig1": FIGS["fig1"], "fig1 e=0.5": {**FIGS["fig1"], "e": 0.5},
                  "fig2": FIGS["fig2"], "fig4": FIGS["fig4"]}


def timeline_rows(taps, transient):
    """Where in a tap the exact integrator's events fall and the tangent vector grows (N = 20):
    per window and case, ``timeline_case``'s sums divided by the taps."""
    rows = []
    for case, kw in TIMELINE_CASES.items():
        p = ColumnParams(N=20, **kw)
        edges, acc, touched = timeline_case(p, taps, transient)
        for i, (a, b) in enumerate(itertools.pairwise(edges)):
            hit = np.flatnonzero(touched[i])
            ev, on, res, growth = acc[i] / taps
            rows.append({"case": case, "from_s": a, "to_s": b, "events": ev, "onsets": on,
                         "resumes": res, "contacts": hit.tolist(), "ln_growth": growth})
            span = f"{hit.min()}-{hit.max()}" if hit.size else "-"
            print(f"{case:11s} {a:6.3f}-{b:5.3f} {ev:8.0f} {on:8.0f} {res:8.0f} "
                  f"{span:>9s} {growth:8.1f}", flush=True)
        total = acc.sum(axis=0) / taps
        print(f"{case:11s} {'whole tap':11s} {total[0]:8.0f} {total[1]:8.0f} "
              f"{total[2]:8.0f} {'':>9s} {total[3]:8.1f}", flush=True)
    return rows


def timeline_case(p, taps, transient):
    """``(edges, sums, touched)`` of ``taps`` taps from the exact run's state after
    ``transient``, in pieces of ~17 ms, one random tangent vector renormalised after every
    piece.  Per window (the pulse, then the rest in windows of ``TIMELINE_WINDOW``): the
    events, how many of them begin a collision (onsets: the contact closes), how many resume a
    force inside law A's residual overlap without the contact opening (a contact bouncing on
    its ``K2`` line), the vector's log growth; and which contacts had events (0 = floor)."""
    onset, resume = (K.OPEN, 0), (K.FREE_H, 0)
    state = simulate_dem(p, transient, record=(), integrator="exact").final_state
    w = np.random.default_rng(0).normal(size=(3 * p.N, 1))
    run = ExactTrajectory(p, state, pieces=26, vectors=w / np.linalg.norm(w))
    edges = [0.0, p.pulse_duration] + list(np.arange(p.pulse_duration + TIMELINE_WINDOW,
                                                      p.T - 1e-9, TIMELINE_WINDOW)) + [p.T]
    acc = np.zeros((len(edges) - 1, 4))
    touched = np.zeros((len(edges) - 1, p.N), bool)
    for _ in range(taps):
        for j, (_pulse, u0, _u1) in enumerate(run.pieces):
            before = run.col.EV[3].copy()
            run.advance(j)
            v = run.vectors
            norm = np.linalg.norm(v)
            run.vectors = v / norm
            i = np.searchsorted(edges, u0, side="right") - 1
            d = run.col.EV[3] - before
            acc[i] += (run.col.EV[2].sum(), d[onset], d[resume], math.log(norm))
            touched[i] |= run.col.EV[2] > 0
    return edges, acc, touched

def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--N", default="1,2,3,4,6,8,12,16,20")
    ap.add_argument("--lyapunov-taps", default="100,200")
    ap.add_argument("--skip-cost", action="store_true")
    ap.add_argument("--skip-lyapunov", action="store_true")
    ap.add_argument("--separations", default="1e-9,1e-7,1e-5,1e-4")
    ap.add_argument("--pieces", type=int, default=100)
    ap.add_argument("--separation-taps", type=int, default=20)
    ap.add_argument("--skip-separations", action="store_true")
    ap.add_argument("--timeline-taps", type=int, default=3)
    ap.add_argument("--skip-timeline", action="store_true")
    ap.add_argument("--restitution-table", action="store_true",
                    help="only measure dem_choice.RESTITUTION_FACTOR")
    ap.add_argument("--json", help="also write the JSON here")
    ap.add_argument("--compile", action="store_true",
                    help="only measure numba's first compile, in fresh processes")
    args = ap.parse_args()
    if args.compile:
        print("first tap in a fresh process with an empty numba cache (wall s, N = 3)")
        print(f"{'run':>5s} {'exact':>10s} {'verlet':>10s}  functions compiled more than once")
        out = {"compile": compile_rows(args.repeat)}
        print(json.dumps(out, indent=1))
        return
    Ns = [int(x) for x in args.N.split(",")]
    for integ in ("verlet", "exact"):  # compile / load the kernels before any clock
        simulate_dem(ColumnParams(N=2), 1, record=(), integrator=integ)
    out = {}
    if args.restitution_table:
        print("exact cost at Fig. 1 by e and N (CPU s per tap; ratio = Verlet / exact)")
        out["restitution_table"] = restitution_table(args.repeat)
        print(json.dumps(out, indent=1))
        return
    if not args.skip_cost:
        out["cost"] = cost_section(Ns, args.repeat)
    if not args.skip_lyapunov:
        lengths = [int(x) for x in args.lyapunov_taps.split(",")]
        print("\nlargest Lyapunov exponent per tap, N = 20 (tangent: exact integrator)")
        print(f"{'fig':5s} {'class':>15s} {'benettin':>10s} "
              + " ".join(f"{'tangent ' + str(n):>10s}" for n in lengths) + f" {'rel.chg':>8s}")
        out["lyapunov"] = lyapunov_rows(lengths)
    if not args.skip_separations:
        print(f"\nBenettin on the exact integrator, N = 20, {args.separation_taps} taps after 20")
        out["separations"] = separation_rows([float(x) for x in args.separations.split(",")],
                                             args.pieces, args.separation_taps)
    if not args.skip_timeline:
        print(f"\nwithin a tap, N = 20, exact integrator, {args.timeline_taps} taps after 20 "
              "(per tap)")
        print(f"{'case':11s} {'window (s)':>11s} {'events':>8s} {'onsets':>8s} "
              f"{'resumes':>8s} {'contacts':>9s} {'ln growth':>8s}")
        out["timeline"] = timeline_rows(args.timeline_taps, 20)
    print(json.dumps(out, indent=1))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
