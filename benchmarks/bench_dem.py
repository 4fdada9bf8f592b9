"""DEM throughput (sphere-steps per second, one core, no positions recorded) and the latency of
the first DEM result in a fresh process with a warm numba cache.

    python benchmarks/bench_dem.py [--repeat 3] [--json out.json]

Targets (issue 2): >= 1.5e8 sphere-steps/s for N = 20 and N = 2000; first result < 1 s.
Each case is warmed up first (numba's compile and cache load are excluded) and the best of
``--repeat`` runs is reported.  Prints a table, then the same numbers as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

from tapcore import ColumnParams  # noqa: E402
from tapcore.dem import simulate_dem  # noqa: E402

TARGET = 1.5e8
LATENCY_TARGET = 1.0

# (label, parameters, taps): the paper's Fig. 1 tap, both laws, and a 2000-sphere column
# (tau_r shortened so one tap stays a few seconds; a flying column is integrated like a resting one).
CASES = [
    ("N=20 law A (Fig. 1)", dict(N=20), 1),
    ("N=20 law B (Fig. 1)", dict(N=20, contact_law="bilinear"), 1),
    ("N=2000 law A", dict(N=2000, tau_r=0.05), 1),
    ("N=2000 law B", dict(N=2000, tau_r=0.05, contact_law="bilinear"), 1),
]

_FIRST_RESULT = """
import time
t0 = time.perf_counter()
from tapcore import ColumnParams
from tapcore.dem import simulate_dem
res = simulate_dem(ColumnParams(), 1)
print(time.perf_counter() - t0)
"""


def throughput(params: ColumnParams, taps: int, repeat: int) -> dict:
    simulate_dem(params.copy(tau_r=0.0), 1, record=())  # compile / load the cache
    best = None
    for _ in range(repeat):
        res = simulate_dem(params, taps, record=())
        if best is None or res.stats["wall_s"] < best.stats["wall_s"]:
            best = res
    s = best.stats
    return {"steps": s["steps"], "sphere_steps": s["sphere_steps"], "wall_s": s["wall_s"],
            "rate": s["sphere_steps"] / s["wall_s"]}


def first_result_latency() -> dict:
    cmd = [sys.executable, "-c", _FIRST_RESULT]
    subprocess.run(cmd, check=True, capture_output=True)  # make sure the cache is warm
    t0 = time.perf_counter()
    out = subprocess.run(cmd, check=True, capture_output=True, text=True)
    process = time.perf_counter() - t0
    return {"import_to_result_s": float(out.stdout.strip()), "process_s": process}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", help="also write the JSON here")
    args = ap.parse_args(argv)
    rows = []
    print(f"{'case':<22} {'steps':>9} {'sphere-steps':>13} {'wall s':>8} {'sphere-steps/s':>15}"
          f"  target 1.5e8")
    for label, kw, taps in CASES:
        r = throughput(ColumnParams(**kw), taps, args.repeat)
        r["case"] = label
        rows.append(r)
        print(f"{label:<22} {r['steps']:>9d} {r['sphere_steps']:>13.3e} {r['wall_s']:>8.3f} "
              f"{r['rate']:>15.3e}  {'met' if r['rate'] >= TARGET else 'MISSED'}")
    lat = first_result_latency()
    print(f"first DEM result, fresh process, warm cache: {lat['import_to_result_s']:.3f} s from "
          f"import ({lat['process_s']:.3f} s with interpreter start)  target < 1 s: "
          f"{'met' if lat['process_s'] < LATENCY_TARGET else 'MISSED'}")
    out = {"throughput": rows, "first_result": lat, "target_rate": TARGET}
    print(json.dumps(out, indent=1))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return out


if __name__ == "__main__":
    main()
