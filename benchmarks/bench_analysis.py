"""Benchmarks of tapcore.analysis: prints a table and a JSON line.

    python benchmarks/bench_analysis.py [--dem-values 4] [--dem-taps 10] [--repeat 3]

- map orbit diagram, 2000 values x 2000 iterations (1000 transient + 1000 kept), gamma sweep,
  prange over values (target < 0.3 s on 2 cores), with and without continuation;
- reduced model orbit diagram, 200 values x 200 taps (100 + 100), a/d sweep at the paper's N = 20,
  thread pool (target < 5 s);
- DEM orbit diagram at N = 20 and the default step: a few values x a few taps, timed column by
  column through iter_orbit_diagram, extrapolated to 100 values x 100 taps.

Every case is run once first so that numba's compile (or cache load) is excluded; the best of
``--repeat`` runs is reported.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np
from timing import best_time

from tapcore import ColumnParams
from tapcore.analysis import iter_orbit_diagram, orbit_diagram


def bench_map(repeat):
    base = ColumnParams(f=10.0)
    gammas = np.linspace(1.0, 10.0, 2000)
    rows = []
    for cont in (False, True):
        t, cpu = best_time(lambda cont=cont: orbit_diagram("map", "gamma", gammas, base=base,
                                                         transient=1000, keep=1000,
                                                         continuation=cont),
                         repeat)
        label = " (continuation)" if cont else ""
        rows.append({"case": f"map 2000 values x 2000 iterations{label}",
                     "seconds": t, "cpu_s": cpu, "target_s": 0.3 if not cont else None,
                     "iterations_per_s": 2000 * 2000 / t})
    t, cpu = best_time(lambda: orbit_diagram("map", "gamma", gammas, base=base, transient=1000,
                                           keep=1000, seeds="period-1"), repeat)
    rows.append({"case": "map 2000 values x 2000 iterations x 4 seeds", "seconds": t,
                 "cpu_s": cpu, "target_s": None, "iterations_per_s": 4 * 2000 * 2000 / t})
    return rows


def bench_reduced(repeat):
    base = ColumnParams()
    values = np.linspace(0.1, 1.5, 200)
    t, cpu = best_time(lambda: orbit_diagram("reduced", "a_over_d", values, base=base,
                                           transient=100, keep=100), repeat)
    return [{"case": "reduced N=20, 200 values x 200 taps", "seconds": t, "cpu_s": cpu,
             "target_s": 5.0, "taps_per_s": 200 * 200 / t}]


def bench_dem(n_values, taps):
    base = ColumnParams()
    values = np.linspace(0.25, 1.5, n_values)
    orbit_diagram("dem", "a_over_d", values[:1], base=base, transient=0, keep=1)  # compile
    t0, c0 = time.perf_counter(), time.process_time()
    stamps = []
    for i, _v, _col in iter_orbit_diagram("dem", "a_over_d", values, base=base,
                                          transient=taps // 2, keep=taps - taps // 2):
        stamps.append((i, time.perf_counter() - t0))
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    per_tap = wall / (n_values * taps)
    return [{"case": f"DEM N=20 default dt, {n_values} values x {taps} taps", "seconds": wall,
             "cpu_s": cpu, "target_s": None, "taps_per_s": n_values * taps / wall,
             "column_done_at_s": [round(s, 2) for _, s in stamps],
             "extrapolated_100x100_s": per_tap * 100 * 100}]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--dem-values", type=int, default=4)
    ap.add_argument("--dem-taps", type=int, default=10)
    args = ap.parse_args()
    load0 = os.getloadavg()[0]  # other work on the machine skews wall times; say how much
    rows = bench_map(args.repeat) + bench_reduced(max(1, args.repeat - 2)) + \
        bench_dem(args.dem_values, args.dem_taps)
    print(f"cores: {os.cpu_count()}, load average at start: {load0:.1f}")
    print(f"{'case':<52} {'wall s':>8} {'cpu s':>7} {'target':>7} {'rate':>18}")
    for r in rows:
        rate = r.get("iterations_per_s") or r.get("taps_per_s")
        unit = "it/s" if "iterations_per_s" in r else "taps/s"
        target = "" if r["target_s"] is None else f"<{r['target_s']:g}"
        print(f"{r['case']:<52} {r['seconds']:8.3f} {r['cpu_s']:7.2f} {target:>7} "
              f"{rate:11.3g} {unit}")
        if "extrapolated_100x100_s" in r:
            print(f"  columns finished at {r['column_done_at_s']} s (progressive); "
                  f"100 x 100 extrapolated: {r['extrapolated_100x100_s']:.0f} s")
    print(json.dumps({"bench_analysis": rows}))


if __name__ == "__main__":
    main()
