"""Benchmark: impact-map iterations per second (1 and 2 threads) and hard-ball taps per second.

    python benchmarks/bench_map.py [--json out.json] [--repeat 5]

The map runs 2000 parameter values x 2000 iterations (an orbit diagram's worth; target
< 0.3 s on 2 cores, >= 2e7 iterations/s on one).  Threads are set with ``numba.set_num_threads``,
the in-process equivalent of ``NUMBA_NUM_THREADS``.  Each case is run once first so numba's
compile (or cache load) is excluded; the table shows the best of ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import json
import os

import numba
import numpy as np
from timing import best_time

from tapcore import ColumnParams
from tapcore.hard_ball import simulate_hard_ball
from tapcore.impact_map import impact_map_lyapunov, impact_map_orbit

N_VALUES, N_ITER = 2000, 2000


def bench_map(repeat):
    gamma = np.linspace(0.1, 20.0, N_VALUES)
    rows = []
    for threads in (1, 2):
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        for name, fn in (
                ("orbit", lambda: impact_map_orbit(gamma, 0.95, 28.274, N_ITER)),
                ("orbit from period-1 seed", lambda: impact_map_orbit(
                    gamma, 0.95, 28.274, N_ITER, theta0=0.7, v0=28.274)),
                ("lyapunov (a row stops at its first relaunch)", lambda: impact_map_lyapunov(
                    gamma, 0.95, 28.274, N_ITER, theta0=0.7, v0=28.274, transient=0))):
            s, cpu = best_time(fn, repeat)
            rows.append({"case": f"map {name}", "threads": numba.get_num_threads(),
                         "seconds": s, "cpu_s": cpu, "rate": N_VALUES * N_ITER / s,
                         "rate_per_cpu_s": N_VALUES * N_ITER / cpu, "unit": "iterations/s"})
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return rows


def bench_hard_ball(repeat):
    cases = [("Fig. 1 (f=15, a/d=0.5)", {"f": 15.0, "a_over_d": 0.5}, "g/N"),
             ("Fig. 1 (f=15, a/d=0.5)", {"f": 15.0, "a_over_d": 0.5}, "g"),
             ("Fig. 2 (f=15, a/d=1.5)", {"f": 15.0, "a_over_d": 1.5}, "g"),
             ("Fig. 4 (f=30, a/d=1)", {"f": 30.0, "a_over_d": 1.0}, "g"),
             ("sticking (f=15, a/d=0.1, e_f=0.3)", {"f": 15.0, "a_over_d": 0.1, "e_f": 0.3}, "g")]
    taps = 1000
    rows = []
    for name, kw, gravity in cases:
        p = ColumnParams(**kw)
        res = simulate_hard_ball(p, taps, gravity=gravity, record=())
        s, cpu = best_time(lambda p=p, gravity=gravity: simulate_hard_ball(
            p, taps, gravity=gravity, record=()), repeat)
        rows.append({"case": f"hard ball {name}, gravity {gravity}", "threads": 1, "seconds": s,
                     "cpu_s": cpu, "rate": taps / s, "rate_per_cpu_s": taps / cpu,
                     "unit": "taps/s",
                     "events_per_tap": res.stats["steps"] / taps})
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", help="also write the rows to this file")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    load = os.getloadavg()
    rows = bench_map(args.repeat) + bench_hard_ball(args.repeat)
    print(f"load average before: {load[0]:.2f} (1 min) on {os.cpu_count()} cores")
    print(f"{'case':<56} {'thr':>3} {'wall s':>8} {'cpu s':>8} {'rate':>10} {'rate/cpu':>10}"
          f"  unit")
    for r in rows:
        extra = f"  ({r['events_per_tap']:.1f} events/tap)" if "events_per_tap" in r else ""
        print(f"{r['case']:<56} {r['threads']:>3} {r['seconds']:>8.4f} {r['cpu_s']:>8.4f} "
              f"{r['rate']:>10.4g} {r['rate_per_cpu_s']:>10.4g}  {r['unit']}{extra}")
    out = json.dumps({"benchmark": "bench_map", "load_average": load, "rows": rows}, indent=1)
    print(out)
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(out)


if __name__ == "__main__":
    main()
