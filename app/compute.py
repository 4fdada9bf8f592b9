"""The app's one door into tapcore: model calls (counted), and cancellable background runs.

No Panel here and no physics: this module turns a ``ColumnParams`` into tapcore calls and hands
the results on.  Models that have not landed in tapcore yet are reported as unavailable, never
faked.
"""

from __future__ import annotations

import importlib
import threading
from collections import Counter

from . import server

#: Where each model lives in tapcore (the shared API contract).
MODEL_PATHS = {
    "dem": ("tapcore.dem", "iter_dem"),
    "reduced": ("tapcore.reduced", "simulate_reduced"),
    "hard_ball": ("tapcore.hard_ball", "simulate_hard_ball"),
    "map": ("tapcore.impact_map", "impact_map_orbit"),
    "lyapunov": ("tapcore.impact_map", "impact_map_lyapunov"),
    "classify": ("tapcore.analysis", "classify"),
    "preset_dt": ("tapcore.accuracy", "preset_dt"),
}

#: Heavy work shares one process-wide pool whose compute slots are sized to the machine
#: (``server.WORKERS``): the kernels release the GIL, so more would only slow every session.
POOL_SIZE = server.WORKERS
_POOL = server.POOL


def model(kind: str):
    """The tapcore function for ``kind``, or ``None`` while it is not available yet."""
    module_name, attr = MODEL_PATHS[kind]
    try:
        module = importlib.import_module(module_name)
    except ImportError:
        return None
    return getattr(module, attr, None)


def missing(kinds) -> list[str]:
    """The kinds among ``kinds`` that tapcore does not provide yet."""
    return [k for k in kinds if model(k) is None]


class ModelCalls(Counter):
    """How many times each model ran: what a scene computes is tested by counting it."""


class Runner:
    """Runs one job at a time per session in the shared pool; a new job supersedes the old.

    A job is a callable ``job(alive, gen)`` that does its work in short chunks and calls ``alive()``
    between them; ``alive()`` turns false as soon as a newer job is submitted or the runner is
    closed (the generation counter), so a superseded run stops within one chunk.
    """

    def __init__(self):
        self.generation = 0
        self.closed = False
        self.active = 0  # jobs started and not yet returned (tests watch this)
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

        _POOL.submit(run)
        return gen

    def cancel(self) -> None:
        with self._lock:
            self.generation += 1

    def close(self) -> None:
        with self._lock:
            self.closed = True
            self.generation += 1
