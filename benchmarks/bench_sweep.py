"""Sweep throughput on Dask: DEM points per second with 1 and 2 workers, scheduling overhead.

    python benchmarks/bench_sweep.py [--points 32] [--taps 10] [--batch-sizes 1,8]
                                     [--preset interactive] [--json out]

Each worker is a single-threaded process (the default local cluster).  Timings exclude the
cluster's start and numba's first call: every worker runs one point before the clock starts.
A sweep's wall time includes creating the store, scheduling, moving the results to the client
and writing them.  ``compute`` is the sum of the points' own wall times, measured inside the
workers; ``overhead`` = (wall x workers - compute) / compute; ``efficiency`` = the 2-worker rate
over twice the 1-worker rate; ``cpu s/point`` is the points' thread CPU time (``s/point``
above it means the workers waited for a core: other load); ``worker RSS`` is the largest
worker's resident memory after the sweep.  Run it on a quiet machine: other load shows up as
lost efficiency.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def grid(n_points, taps, batch_size, preset):
    from tapcore.sweep import GridSpec
    n_f = 4
    a = np.round(np.linspace(0.25, 1.5, n_points // n_f), 4).tolist()
    return GridSpec("dem", {"a_over_d": a, "f": [10.0, 15.0, 20.0, 25.0]}, taps=taps,
                    transient=0, preset=preset, lyapunov=False, batch_size=batch_size,
                    base={"N": 20})


def warm(spec):
    """One point on this worker, so numba's cache is loaded before timing."""
    from tapcore.sweep import run_point
    run_point(spec, 0)
    return True


def measure(client, spec, workdir):
    import xarray as xr

    from tapcore.sweep import run_sweep
    client.run(warm, spec)
    store = os.path.join(workdir, f"bench-{time.monotonic_ns()}.zarr")
    t0 = time.perf_counter()
    run_sweep(spec, store, client=client, progress=False)
    wall = time.perf_counter() - t0
    ds = xr.open_zarr(store, chunks=None)
    compute, cpu = float(ds.wall_s.values.sum()), float(ds.cpu_s.values.sum())
    shutil.rmtree(store)
    rss = max(client.run(_rss).values())
    return wall, compute, cpu, rss


def _rss():
    import psutil
    return psutil.Process().memory_info().rss


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=32)
    ap.add_argument("--taps", type=int, default=10)
    ap.add_argument("--batch-sizes", default="1,8")
    ap.add_argument("--preset", default="interactive", help="the DEM step preset")
    ap.add_argument("--json", help="also write the rows as JSON here")
    args = ap.parse_args(argv)

    from distributed import Client, LocalCluster

    preset = args.preset
    rows = []
    workdir = tempfile.mkdtemp(prefix="bench-sweep-")
    try:
        for batch_size in [int(b) for b in args.batch_sizes.split(",")]:
            spec = grid(args.points, args.taps, batch_size, preset)
            rate = {}
            for n_workers in (1, 2):
                with (LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, env={"NUMBA_NUM_THREADS": "1"})
                      as cluster, Client(cluster) as cl):
                    wall, compute, cpu, rss = measure(cl, spec, workdir)
                rate[n_workers] = spec.n_points / wall
                rows.append({"workers": n_workers, "batch_size": batch_size,
                             "points": spec.n_points, "taps": spec.taps, "preset": preset,
                             "wall_s": wall, "compute_s": compute,
                             "compute_per_point_s": compute / spec.n_points,
                             "cpu_per_point_s": cpu / spec.n_points,
                             "points_per_s": rate[n_workers],
                             "overhead": (wall * n_workers - compute) / compute,
                             "efficiency": rate[n_workers] / (n_workers * rate[1]),
                             "worker_rss_mb": rss / 2**20})
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    print_table(rows)
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(rows, fh, indent=1)


def print_table(rows):
    head = ("workers", "batch", "points", "taps", "preset", "wall s", "compute s",
            "s/point", "cpu s/point", "points/s", "overhead", "efficiency", "worker RSS MB")
    print(" | ".join(head))
    print(" | ".join("---" for _ in head))
    for r in rows:
        print(" | ".join([str(r["workers"]), str(r["batch_size"]), str(r["points"]),
                          str(r["taps"]), r["preset"], f"{r['wall_s']:.2f}",
                          f"{r['compute_s']:.2f}", f"{r['compute_per_point_s']:.3f}",
                          f"{r['cpu_per_point_s']:.3f}",
                          f"{r['points_per_s']:.2f}", f"{100 * r['overhead']:.1f}%",
                          f"{100 * r['efficiency']:.0f}%", f"{r['worker_rss_mb']:.0f}"]))


if __name__ == "__main__":
    main()
