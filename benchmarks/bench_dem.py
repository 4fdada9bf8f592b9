"""DEM throughput against a plain kernel, the cost of the work beyond it, and the latency of the
first DEM result in a fresh process with a warm numba cache.

    python benchmarks/bench_dem.py [--repeat 5] [--json out.json] [--skip-latency]

Throughput: sphere-steps per second of one tap without recording, at the step
``0.02 sqrt(m/K1)``, for tapcolumn and, on the same column and step, for ``plain_segment``: a
plain numba velocity-Verlet Walton-Braun kernel written from the equations (physics.md, law A)
and nothing else.  Target: tapcolumn >= 1.5x plain at N = 20 and N = 2000.

Overhead: ``bare_segment`` is tapcolumn's vector pass with the physics only (no energy balance,
impacts, penalty, largest-overlap or NaN checks, no chunking).  Target: tapcolumn within 10% of
it at N = 2000.

Each figure is the best of ``--repeat`` rounds by this process's CPU time (the machine is
shared: the wall clock also counts other jobs); within a round the kernels run one after the
other, so the ratios compare like with like.  numba's compile and cache load are excluded.

First result: the wall time of a fresh process that imports tapcore and runs one Fig. 1 tap,
against a fresh process that only imports numpy and numba.  Target: at most 0.5 s more.

Prints tables, then the same numbers as JSON.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import numpy as np
from numba import njit

from tapcore import ColumnParams
from tapcore.dem import equilibrium, simulate_dem

RATIO_TARGET = 1.5
OVERHEAD_TARGET = 0.10
LATENCY_TARGET = 0.5

# (label, parameters): the paper's Fig. 1 tap, both laws, and a 2000-sphere column (tau_r
# shortened so one tap stays short; a flying column costs what a resting one does).
CASES = [
    ("N=20 law A (Fig. 1)", {"N": 20}),
    ("N=20 law B (Fig. 1)", {"N": 20, "contact_law": "bilinear"}),
    ("N=2000 law A", {"N": 2000, "tau_r": 0.05}),
    ("N=2000 law B", {"N": 2000, "tau_r": 0.05, "contact_law": "bilinear"}),
]


# ----------------------------------------------------------------------------- reference kernels
@njit(cache=True, nogil=True)
def plain_segment(y, v, acc, amax, F, pulse, n, h, m, g, r, d, K1, K2f, K2p, a, omega):
    """``n`` velocity-Verlet steps of length ``h`` of the column on the floor ``a sin(omega t)``
    (``pulse``) or at rest: kick, drift, the Walton-Braun forces of the floor and the pairs,
    kick.  ``amax`` is each contact's history, ``F`` a scratch array of ``N`` forces."""
    N = y.shape[0]
    for j in range(1, n + 1):
        y0 = a * math.sin(omega * j * h) if pulse and j < n else 0.0
        for i in range(N):
            v[i] += 0.5 * h * acc[i]
            y[i] += h * v[i]
        for k in range(N):
            if k == 0:
                al = r - (y[0] - y0)
                K2 = K2f
            else:
                al = d - (y[k] - y[k - 1])
                K2 = K2p
            if al <= 0.0:
                amax[k] = 0.0
                F[k] = 0.0
            else:
                amax[k] = max(amax[k], al)
                F[k] = max(0.0, min(K1 * al, K2 * (al - amax[k] * (1.0 - K1 / K2))))
        for i in range(N):
            up = F[i + 1] if i + 1 < N else 0.0
            acc[i] = (F[i] - up) / m - g
            v[i] += 0.5 * h * acc[i]


@njit(cache=True, nogil=True, inline="always")
def _bare_pair(a, am, K1, K2, res):
    nm = max(a, am)
    return max(0.0, min(K1 * a, K2 * (a - nm * res))), (nm if a > 0.0 else 0.0)


@njit(cache=True, nogil=True)
def bare_segment(y, v, acc, amax, pulse, n, h, m, g, r, d, K1, K2f, K2p, a, omega):
    """tapcolumn's vector pass (``tapcore.dem_kernel._advance_vector``) with the physics only:
    the same loop, the histories forgotten branch-free where a contact opens."""
    N = y.shape[0]
    f = np.zeros(N + 1)
    vh = np.empty(N)
    y_new = np.empty(N)
    inv_m, hh = 1.0 / m, 0.5 * h
    resf, resp = 1.0 - K1 / K2f, 1.0 - K1 / K2p
    w = v[0] + hh * acc[0]
    vh[0] = w
    yprev = y[0] + h * w
    y_new[0] = yprev
    for i in range(1, N):
        w = v[i] + hh * acc[i]
        vh[i] = w
        yn = y[i] + h * w
        y_new[i] = yn
        f[i], amax[i] = _bare_pair(d - (yn - yprev), amax[i], K1, K2p, resp)
        yprev = yn
    for j in range(1, n + 1):
        y0 = a * math.sin(omega * j * h) if pulse and j < n else 0.0
        f[0], amax[0] = _bare_pair(r - (y_new[0] - y0), amax[0], K1, K2f, resf)
        if j == n:
            break
        a0 = (f[0] - f[1]) * inv_m - g
        w = (vh[0] + hh * a0) + hh * a0
        vh[0] = w
        yprev = y_new[0]
        y[0] = yprev
        yprev = yprev + h * w
        y_new[0] = yprev
        for i in range(1, N):
            ai = (f[i] - f[i + 1]) * inv_m - g
            w = (vh[i] + hh * ai) + hh * ai
            vh[i] = w
            yi = y_new[i]
            y[i] = yi
            yn = yi + h * w
            y_new[i] = yn
            f[i], amax[i] = _bare_pair(d - (yn - yprev), amax[i], K1, K2p, resp)
            yprev = yn
    for i in range(N):
        ai = (f[i] - f[i + 1]) * inv_m - g
        acc[i] = ai
        v[i] = vh[i] + hh * ai
        y[i] = y_new[i]


def _segments(p: ColumnParams, dt: float):
    """The tap's pulse and rest as ``(pulse, n, h)``: equal steps no longer than ``dt``."""
    n1 = math.ceil(p.pulse_duration / dt)
    out = [(True, n1, p.pulse_duration / n1)]
    if p.tau_r > 0:
        n2 = math.ceil(p.tau_r / dt)
        out.append((False, n2, p.tau_r / n2))
    return out


def _reference_rate(kind: str, p: ColumnParams, dt: float) -> float:
    """CPU-time rate of one tap of a reference kernel from the equilibrium start."""
    y, v = equilibrium(p)
    acc = np.zeros(p.N)
    amax = np.maximum(np.r_[p.r - y[0], p.d - np.diff(y)], 0.0)
    F = np.zeros(p.N)
    args = (p.m, p.g, p.r, p.d, p.K1, p.K2_floor, p.K2_pair, p.a, p.omega)
    steps = 0
    c0 = time.process_time()
    for pulse, n, h in _segments(p, dt):
        if kind == "plain":
            plain_segment(y, v, acc, amax, F, pulse, n, h, *args)
        else:
            bare_segment(y, v, acc, amax, pulse, n, h, *args)
        steps += n
    return steps * p.N / (time.process_time() - c0)


def _tapcolumn_rate(p: ColumnParams, dt: float) -> tuple[float, float, int]:
    c0 = time.process_time()
    res = simulate_dem(p, 1, dt=dt, record=())
    cpu = time.process_time() - c0
    n = res.stats["sphere_steps"]
    return n / cpu, n / res.stats["wall_s"], n


# ----------------------------------------------------------------------------- measurements
def throughput(repeat: int) -> list[dict]:
    """One row per case: tapcolumn, and for law A the plain and bare kernels, same step."""
    rows = []
    for label, kw in CASES:
        p = ColumnParams(**kw)
        dt = 0.02 * math.sqrt(p.m / p.K1)
        law_a = p.contact_law == "walton-braun"
        kinds = ("plain", "bare") if law_a else ()
        warm = p.copy(tau_r=0.0)
        _tapcolumn_rate(warm, dt)
        for kind in kinds:
            _reference_rate(kind, warm, dt)
        best = {"tapcolumn": 0.0, "tapcolumn_wall": 0.0}
        for _ in range(repeat):
            cpu_rate, wall_rate, n = _tapcolumn_rate(p, dt)
            best["tapcolumn"] = max(best["tapcolumn"], cpu_rate)
            best["tapcolumn_wall"] = max(best["tapcolumn_wall"], wall_rate)
            for kind in kinds:
                best[kind] = max(best.get(kind, 0.0), _reference_rate(kind, p, dt))
        row = {"case": label, "dt": dt, "sphere_steps": n, **{f"rate_{k}": v for k, v in
                                                              best.items()}}
        if law_a:
            row["ratio_plain"] = best["tapcolumn"] / best["plain"]
            row["overhead_vs_bare"] = best["bare"] / best["tapcolumn"] - 1.0
        rows.append(row)
    return rows


_FIRST_RESULT = """
from tapcore import ColumnParams
from tapcore.dem import simulate_dem
res = simulate_dem(ColumnParams(), 1)
"""
_BARE_IMPORT = "import numpy, numba\n"

# numba probes for BLAS (``import scipy.linalg.cython_blas``) when it loads its first cached
# kernel.  tapcore does not depend on scipy; the app's extra does (datashader).  "core" hides
# scipy, as an install of tapcore alone has none.
_HIDE_SCIPY = "import sys; sys.modules['scipy'] = None\n"


def _process_time(code: str) -> float:
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)
    return time.perf_counter() - t0


def first_result_latency(repeat: int = 7) -> dict:
    """Median wall times of fresh processes, interleaved: ``import numpy, numba`` alone, and
    the first DEM result (this environment, and with scipy hidden)."""
    codes = {"bare import numpy, numba": _BARE_IMPORT,
             "first DEM result": _FIRST_RESULT,
             "first DEM result, scipy hidden": _HIDE_SCIPY + _FIRST_RESULT}
    for code in codes.values():
        _process_time(code)  # the cache is warm, the files are in the page cache
    runs = {k: [] for k in codes}
    for _ in range(repeat):
        for k, code in codes.items():
            runs[k].append(_process_time(code))
    out = {k: {"median_s": float(np.median(v)), "min_s": min(v), "max_s": max(v)}
           for k, v in runs.items()}
    bare = out["bare import numpy, numba"]["median_s"]
    for k in codes:
        out[k]["over_bare_s"] = out[k]["median_s"] - bare
    return out


# ----------------------------------------------------------------------------- report
def _print_throughput(rows: list[dict]) -> None:
    print(f"{'case':<22} {'sphere-steps':>12} {'tapcolumn/s':>12} {'plain/s':>10} "
          f"{'ratio':>6} {'bare/s':>10} {'overhead':>9}   targets: ratio >= {RATIO_TARGET}, "
          f"overhead < {OVERHEAD_TARGET:.0%} (N = 2000)")
    for r in rows:
        line = f"{r['case']:<22} {r['sphere_steps']:>12.3e} {r['rate_tapcolumn']:>12.3e} "
        if "ratio_plain" in r:
            ok = "met" if r["ratio_plain"] >= RATIO_TARGET else "MISSED"
            line += (f"{r['rate_plain']:>10.3e} {r['ratio_plain']:>6.2f} {r['rate_bare']:>10.3e} "
                     f"{r['overhead_vs_bare']:>8.1%}   ratio {ok}")
            if r["case"].startswith("N=2000"):
                line += ", overhead " + ("met" if r["overhead_vs_bare"] < OVERHEAD_TARGET
                                         else "MISSED")
        print(line)


def _print_latency(lat: dict) -> None:
    for k, r in lat.items():
        extra = "" if k.startswith("bare") else (
            f"  +{r['over_bare_s']:.3f} s over the bare import, target <= {LATENCY_TARGET} s: "
            + ("met" if r["over_bare_s"] <= LATENCY_TARGET else "MISSED"))
        print(f"fresh process, warm cache, {k:<32} median {r['median_s']:.3f} s "
              f"(min {r['min_s']:.3f}, max {r['max_s']:.3f}){extra}")


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--json", help="also write the JSON here")
    ap.add_argument("--skip-latency", action="store_true")
    args = ap.parse_args(argv)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    rows = throughput(args.repeat)
    _print_throughput(rows)
    out = {"throughput": rows, "targets": {"ratio": RATIO_TARGET, "overhead": OVERHEAD_TARGET,
                                           "latency_s": LATENCY_TARGET}}
    if not args.skip_latency:
        out["first_result"] = first_result_latency()
        _print_latency(out["first_result"])
    print(json.dumps(out, indent=1))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1)
    return out


if __name__ == "__main__":
    main()
