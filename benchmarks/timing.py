"""Timing shared by the benchmark scripts (run from a checkout: ``python benchmarks/...``)."""

from __future__ import annotations

import math
import time


def best_time(fn, repeat: int) -> tuple[float, float]:
    """Best wall time of ``repeat`` runs after a warm-up, with that run's CPU time (all threads):
    on a shared machine the CPU time shows the work itself, the wall time includes waiting."""
    fn()  # compile / load the cache
    best = (math.inf, math.inf)
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        fn()
        best = min(best, (time.perf_counter() - t0, time.process_time() - c0))
    return best
