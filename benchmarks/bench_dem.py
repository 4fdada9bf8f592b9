"""DEM throughput (sphere-steps per second, one core, no positions recorded) and the latency of
the first DEM result in a fresh process with a warm numba cache.

    python benchmarks/bench_dem.py [--repeat 5] [--json out.json]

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

from tapcore import ColumnParams
from tapcore.dem import simulate_dem

TARGET = 1.5e8
LATENCY_TARGET = 1.0

# (label, parameters, taps): the paper's Fig. 1 tap, both laws, and a 2000-sphere column
# (tau_r shortened so one tap stays short; a flying column costs what a resting one does).
CASES = [
    ("N=20 law A (Fig. 1)", {"N": 20}, 1),
    ("N=20 law B (Fig. 1)", {"N": 20, "contact_law": "bilinear"}, 1),
    ("N=2000 law A", {"N": 2000, "tau_r": 0.05}, 1),
    ("N=2000 law B", {"N": 2000, "tau_r": 0.05, "contact_law": "bilinear"}, 1),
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
    """Best of ``repeat`` runs, by wall time and by this process's CPU time (on a shared
    machine the wall clock also counts the time other jobs hold the core)."""
    simulate_dem(params.copy(tau_r=0.0), 1, record=())  # compile / load the cache
    wall, cpu = [], []
    for _ in range(repeat):
        c0 = time.process_time()
        res = simulate_dem(params, taps, record=())
        cpu.append(time.process_time() - c0)
        wall.append(res.stats["wall_s"])
    n = res.stats["sphere_steps"]
    return {"steps": res.stats["steps"], "sphere_steps": n, "wall_s": min(wall),
            "cpu_s": min(cpu), "rate_wall": n / min(wall), "rate_cpu": n / min(cpu)}


# numba probes for BLAS (``import scipy.linalg.cython_blas``) when it loads its first cached
# kernel.  tapcore does not depend on scipy; the app's extra does (datashader), and scipy 1.17's
# import costs ~0.2 s there.  "core" hides scipy, as an install of tapcore alone has none.
_HIDE_SCIPY = "import sys; sys.modules['scipy'] = None\n"


def first_result_latency(repeat: int = 7) -> dict:
    """Median and worst of ``repeat`` fresh processes, for this environment and for tapcore's
    own dependencies."""
    out = {}
    for env, prelude in (("this environment", ""), ("core (no scipy)", _HIDE_SCIPY)):
        cmd = [sys.executable, "-c", prelude + _FIRST_RESULT]
        subprocess.run(cmd, check=True, capture_output=True)  # make sure the cache is warm
        runs = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            res = subprocess.run(cmd, check=True, capture_output=True, text=True)
            runs.append((time.perf_counter() - t0, float(res.stdout.strip())))
        runs.sort()
        process, from_import = runs[len(runs) // 2]
        out[env] = {"import_to_result_s": from_import, "process_s": process,
                    "process_worst_s": runs[-1][0]}
    return out


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", help="also write the JSON here")
    args = ap.parse_args(argv)
    rows = []
    print(f"{'case':<22} {'steps':>9} {'sphere-steps':>13} {'wall s':>8} {'cpu s':>8} "
          f"{'rate (wall)':>12} {'rate (cpu)':>12}  target 1.5e8/s")
    for label, kw, taps in CASES:
        r = throughput(ColumnParams(**kw), taps, args.repeat)
        r["case"] = label
        rows.append(r)
        verdict = "met" if r["rate_wall"] >= TARGET else (
            "met on cpu time" if r["rate_cpu"] >= TARGET else "MISSED")
        print(f"{label:<22} {r['steps']:>9d} {r['sphere_steps']:>13.3e} {r['wall_s']:>8.3f} "
              f"{r['cpu_s']:>8.3f} {r['rate_wall']:>12.3e} {r['rate_cpu']:>12.3e}  {verdict}")
    lat = first_result_latency()
    for env, r in lat.items():
        print(f"first DEM result, fresh process, warm cache, {env}: median {r['process_s']:.3f} s "
              f"with interpreter start ({r['import_to_result_s']:.3f} s from import), worst "
              f"{r['process_worst_s']:.3f} s  target < 1 s: "
              f"{'met' if r['process_worst_s'] < LATENCY_TARGET else 'MISSED'}")
    out = {"throughput": rows, "first_result": lat, "target_rate": TARGET}
    print(json.dumps(out, indent=1))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return out


if __name__ == "__main__":
    main()
