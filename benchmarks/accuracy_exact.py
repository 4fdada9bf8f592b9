"""Cost of the reduced model's integrators against the stiffness: the piecewise-exact one
(events only) and velocity Verlet at the interactive preset, with Verlet's error against exact.

    python benchmarks/accuracy_exact.py [--taps 5] [--repeat 3] [--json out.json]

Fig. 1 parameters (N = 20), law A.  Each case is run once to compile / load the numba cache,
then the best of ``--repeat`` timed runs (wall time) is reported per simulated tap.  Prints a
table, then the same numbers as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from tapcore import ColumnParams
from tapcore.accuracy import preset_dt
from tapcore.reduced import simulate_reduced
from tapcore.reduced_exact import simulate_reduced_exact

K1S = (1e3, 2.8e5, 1e7, 1e9)


def best(fn, repeat):
    fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = fn()
        times.append(time.perf_counter() - t0)
    return res, min(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--taps", type=int, default=5)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json")
    args = ap.parse_args()
    rows = []
    for K1 in K1S:
        p = ColumnParams(K1=K1)
        dt = preset_dt(p, "interactive", "reduced")
        ex, t_ex = best(lambda p=p: simulate_reduced_exact(p, args.taps, record=()), args.repeat)
        ve, t_ve = best(lambda p=p, dt=dt: simulate_reduced(p, args.taps, dt=dt, record=()),
                        args.repeat)
        err = abs(ve.tap_samples["ybar"][-1] - ex.tap_samples["ybar"][-1]) / p.d
        rows.append({"K1": K1, "exact_ms_per_tap": 1e3 * t_ex / args.taps,
                     "exact_events_per_tap": ex.stats["steps"] / args.taps,
                     "exact_energy_residual": ex.stats["energy_residual"],
                     "verlet_dt": dt, "verlet_ms_per_tap": 1e3 * t_ve / args.taps,
                     "verlet_steps_per_tap": ve.stats["steps"] / args.taps,
                     "verlet_tap_error_over_d": err,
                     "speedup": t_ve / t_ex})
    hdr = (f"{'K1 (N/m)':>9} {'exact ms/tap':>13} {'events/tap':>11} {'E resid':>8} "
           f"{'Verlet ms/tap':>14} {'steps/tap':>10} {'Verlet err/d':>13} {'speedup':>8}")
    print(f"reduced model, Fig. 1, N = 20, {args.taps} taps; Verlet at the interactive preset")
    print(hdr)
    print("-" * len(hdr))
    for r in rows:
        print(f"{r['K1']:9.2g} {r['exact_ms_per_tap']:13.3f} {r['exact_events_per_tap']:11.1f} "
              f"{r['exact_energy_residual']:8.1e} {r['verlet_ms_per_tap']:14.3f} "
              f"{r['verlet_steps_per_tap']:10.3g} {r['verlet_tap_error_over_d']:13.2e} "
              f"{r['speedup']:8.0f}")
    text = json.dumps(rows, indent=1)
    print(text)
    if args.json:
        with open(args.json, "w") as fh:
            fh.write(text)


if __name__ == "__main__":
    main()
