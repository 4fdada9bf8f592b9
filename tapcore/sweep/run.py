"""Run a sweep on Dask: one task per batch, results written by the client as they finish.

By default a local cluster sized to the machine runs it (one single-threaded worker process per
core: a point holds the GIL between its numba calls, and a crashing worker must not take the
client with it).  ``scheduler=ADDRESS`` runs the same sweep on an existing cluster, whose workers
need ``tapcore`` installed at the same version.  A worker that dies loses only the batch it was
running: Dask reruns that task elsewhere, and nothing is written until a batch is whole.
"""

from __future__ import annotations

import os
import sys
import time
import uuid
from dataclasses import dataclass, field

from .grid import GridSpec
from .points import run_batch
from .store import open_or_create, pending_batches, write_batch


@dataclass
class SweepReport:
    """What a call of ``run_sweep`` did: which batches it computed, which were already stored."""

    store: str
    spec: GridSpec
    computed: list = field(default_factory=list)
    skipped: int = 0
    wall_s: float = 0.0
    dashboard: str | None = None


def run_sweep(spec: GridSpec | None, store, *, client=None, scheduler=None, n_workers=None,
              progress=True, on_batch=None, echo=None, max_in_flight=None) -> SweepReport:
    """Compute every point of ``spec`` not yet in ``store`` (a Zarr path), batch by batch.

    ``spec=None`` resumes the grid stored in ``store``.  ``client`` (a ``distributed.Client``),
    else ``scheduler`` (an address), else a new local cluster of ``n_workers`` processes runs
    the batches.  ``on_batch(b, report)`` is called after batch ``b`` is stored; an exception
    from it stops the sweep (what is stored stays stored).  ``echo`` (e.g. ``print``) gets the
    dashboard address and a summary line.
    """
    t0 = time.perf_counter()
    store = os.fspath(store)
    spec = open_or_create(store, spec)
    report = SweepReport(store, spec)
    todo = pending_batches(store, spec)
    report.skipped = spec.n_batches - len(todo)
    say = echo or (lambda *_: None)
    if not todo:
        say(f"{spec.n_points} points in {spec.n_batches} batches: all stored already")
        return report
    with _client(client, scheduler, n_workers) as cl:
        report.dashboard = cl.dashboard_link if _has_dashboard(cl) else None
        say(f"dashboard: {report.dashboard or 'not running'}")
        say(f"{spec.n_points} points in {spec.n_batches} batches; "
            f"{report.skipped} already stored, {len(todo)} to run")
        _check_versions(cl)
        _drive(cl, spec, store, todo, max_in_flight, report, progress, on_batch)
    report.wall_s = time.perf_counter() - t0
    say(f"done: {len(report.computed)} batches computed in {report.wall_s:.1f} s -> {store}")
    return report


def _drive(cl, spec, store, todo, max_in_flight, report, progress, on_batch):
    """Keep ``max_in_flight`` batches in flight (default: twice the cluster's threads, counted
    again after every batch so that a growing cluster gets work); store each as it finishes.
    Few in flight means an interrupt wastes little and results do not pile up on workers."""
    from distributed import as_completed

    bar = _bar(spec, store, progress)
    queue = list(reversed(todo))
    running = {}

    def submit():
        b = queue.pop()
        s = spec.batch_slice(b)
        fut = cl.submit(run_batch, spec, s.start, s.stop, pure=False,
                        key=f"tapcore-batch-{b}-{uuid.uuid4().hex[:8]}")
        running[fut] = b
        return fut

    def top_up():
        window = max_in_flight or 2 * max(1, _n_threads(cl))
        while queue and len(running) < window:
            pending.add(submit())

    pending = as_completed()
    try:
        top_up()
        for fut in pending:
            b = running.pop(fut)
            write_batch(store, spec, b, fut.result())
            report.computed.append(b)
            bar.update(spec.batch_slice(b).stop - spec.batch_slice(b).start)
            if on_batch is not None:
                on_batch(b, report)
            top_up()
    finally:
        bar.close()
        for fut in running:
            fut.cancel()


class _client:
    """The given client, or one to an address, or a new local cluster (closed on exit)."""

    def __init__(self, client, scheduler, n_workers):
        self.given, self.scheduler, self.n_workers = client, scheduler, n_workers
        self.owned = []

    def __enter__(self):
        if self.given is not None:
            return self.given
        from distributed import Client, LocalCluster
        if self.scheduler:
            cl = Client(self.scheduler)
        else:
            # One core per worker: numba's own threads (the map's prange) would oversubscribe.
            cluster = LocalCluster(n_workers=self.n_workers or os.cpu_count(),
                                   threads_per_worker=1, processes=True,
                                   env={"NUMBA_NUM_THREADS": "1"})
            self.owned.append(cluster)
            cl = Client(cluster)
        self.owned.insert(0, cl)
        return cl

    def __exit__(self, *exc):
        for thing in self.owned:
            thing.close()


def _has_dashboard(cl) -> bool:
    try:
        return bool(cl.dashboard_link) and "dashboard" in cl.scheduler_info().get("services", {})
    except (AttributeError, KeyError, TypeError):  # a scheduler that does not say
        return False


def _n_threads(cl) -> int:
    return sum(cl.nthreads().values())


def _check_versions(cl):
    """Refuse workers running another tapcore: their points would not be this sweep's."""
    from .. import __version__

    def version():
        import tapcore
        return tapcore.__version__

    found = set(cl.run(version).values())
    if found - {__version__}:
        raise RuntimeError(f"workers run tapcore {sorted(found)}, the client {__version__}")


def _bar(spec, store, progress):
    from tqdm import tqdm

    from .store import completed_mask
    done = int(completed_mask(store).sum())
    return tqdm(total=spec.n_points, initial=done, unit="pt", disable=not progress,
                file=sys.stderr, desc=f"sweep {spec.model}")
