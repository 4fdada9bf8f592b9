"""Compute: one process-wide pool of job threads, fair compute slots, and each session's runner.

Every session's run is a job in one thread pool, but a job only computes while it holds one of
``WORKERS`` compute slots (default ``os.cpu_count()``: the numba kernels release the GIL, so more
would only slow every session down).  Slots are taken per tap chunk and handed on first-come
first-served, so thirty sessions interleave tap by tap instead of queueing behind each other's
whole runs; a job superseded while it waits passes its slot on unused.

``TAPCOLUMN_WORKERS`` (``os.cpu_count()``; launcher ``--workers``): compute slots, read when the
server starts.  ``TAPCOLUMN_JOB_THREADS`` (64): job threads, mostly waiting for a slot.
"""

from __future__ import annotations

import os
import threading
import time
from collections import deque
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

from .limits import env_number

#: Compute slots: kernels running at once, process-wide.
WORKERS = env_number("TAPCOLUMN_WORKERS", os.cpu_count() or 1)
#: Job threads: they mostly wait for a slot; the pool never grows past this.
JOB_THREADS = env_number("TAPCOLUMN_JOB_THREADS", 64)
POOL = ThreadPoolExecutor(max_workers=JOB_THREADS, thread_name_prefix="tapcolumn")
#: A job started within this many seconds of its session's previous one waits this long before
#: its first chunk: a slider stepped quickly (keyboard, autorepeat) computes only the last value,
#: also on a loaded machine.
SETTLE_S = 0.25


class FairGate:
    """``permits`` compute slots handed out in arrival order (no barging: a releasing thread
    gives its slot straight to the longest waiter, so one session cannot starve the others).

    A run's first chunk (``first=True``) goes before every later chunk: a student who just
    released a slider waits for the slot behind other first taps only, not behind the rest of
    thirty runs already streaming.
    """

    def __init__(self, permits: int):
        self.permits = permits
        self._free = permits
        self._first: deque[threading.Event] = deque()
        self._queue: deque[threading.Event] = deque()
        self._lock = threading.Lock()

    @property
    def busy(self) -> int:
        return self.permits - self._free

    @property
    def waiting(self) -> int:
        return len(self._first) + len(self._queue)

    @contextmanager
    def slot(self, first: bool = False):
        with self._lock:
            turn = None
            ahead = self._first if first else self._first or self._queue
            if self._free and not ahead:
                self._free -= 1
            else:
                turn = threading.Event()
                (self._first if first else self._queue).append(turn)
        if turn is not None:
            turn.wait()
        try:
            yield
        finally:
            with self._lock:
                if self._first:
                    self._first.popleft().set()
                elif self._queue:
                    self._queue.popleft().set()
                else:
                    self._free += 1


GATE = FairGate(WORKERS)
#: numba-parallel kernels (the impact map's) run one at a time: the workqueue threading layer
#: does not take concurrent launches from several threads. Held only around a kernel call
#: (never while waiting for a compute slot), as the event loop takes it for a zoom.
PARALLEL = threading.Lock()


def gated(chunks, alive, gate: FairGate = GATE):
    """Iterate ``chunks`` (a model's per-tap generator) one compute slot per chunk; stop as soon
    as the job is superseded, without computing another chunk."""
    it = iter(chunks)
    first = True
    while True:
        with gate.slot(first):
            first = False
            if not alive():
                return
            try:
                chunk = next(it)
            except StopIteration:
                return
        yield chunk


def call_gated(alive, fn, *args, gate: FairGate = GATE, **kw):
    """``fn(*args, **kw)`` in a compute slot, or ``None`` if the job was superseded meanwhile."""
    with gate.slot():
        return fn(*args, **kw) if alive() else None


class Runner:
    """Runs one job at a time per session in the shared pool; a new job supersedes the old.

    A job is a callable ``job(alive, gen)`` that does its work in short chunks and calls ``alive()``
    between them; ``alive()`` turns false as soon as a newer job is submitted or the runner is
    closed (the generation counter), so a superseded run stops within one chunk.
    """

    def __init__(self, settle_s: float = SETTLE_S, gate: FairGate = GATE):
        self.generation = 0
        self.closed = False
        self.active = 0  # jobs started and not yet returned (tests watch this)
        self.settle_s, self.gate = settle_s, gate
        self._last_start = None
        self._lock = threading.Lock()

    def submit(self, job, on_error=None) -> int:
        with self._lock:
            if self.closed:
                return self.generation
            self.generation += 1
            gen = self.generation

        def alive() -> bool:
            return not self.closed and self.generation == gen

        def run():
            if not alive():
                return
            with self._lock:
                self.active += 1
            try:
                job(alive, gen)
            except Exception as exc:  # noqa: BLE001 -- shown in the page by on_error
                if on_error is not None and alive():
                    on_error(exc)
            finally:
                with self._lock:
                    self.active -= 1

        POOL.submit(run)
        return gen

    def settle(self, alive) -> bool:
        """Wait out a burst of submissions; ``False`` if this job was superseded meanwhile."""
        now = time.monotonic()
        previous, self._last_start = self._last_start, now
        if previous is not None and now - previous < self.settle_s:
            time.sleep(self.settle_s)
        return alive()

    def gated(self, chunks, alive, settle: bool = False):
        """``gated`` on this runner's gate, after settling a burst if ``settle``."""
        if settle and not self.settle(alive):
            return iter(())
        return gated(chunks, alive, self.gate)

    def call(self, alive, fn, *args, **kw):
        return call_gated(alive, fn, *args, gate=self.gate, **kw)

    def cancel(self) -> None:
        with self._lock:
            self.generation += 1

    def close(self) -> None:
        with self._lock:
            self.closed = True
            self.generation += 1
