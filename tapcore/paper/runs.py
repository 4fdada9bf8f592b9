"""The report's simulations: planned as jobs, run once each on a thread pool, with progress.

A ``Job`` is one run from rest: the DEM (or the reduced model with a closure) at ``params`` for
``taps`` taps, keeping every tap sample of the mass centre and of each sphere, recording
``ybar(t)`` over ``record_taps`` taps and the spheres' positions over ``positions_taps``.
Claims ask for jobs; equal jobs are run once.  The DEM's kernels release the GIL, so a thread
per core runs them in parallel.

``DEM_OPTIONS`` are passed to every DEM run of the report (e.g. an integrator, once
``simulate_dem`` has more than one): the DEM is one setting here.
"""

from __future__ import annotations

import math
import os
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import numpy as np

from ..errors import SimulationError
from ..params import ColumnParams

#: Options of every DEM run (``tapcore paper --dem-option NAME=VALUE``).
DEM_OPTIONS: dict = {}

#: ``ybar(t)`` samples per tap in recorded taps.
SAMPLES_PER_TAP = 200


@dataclass(frozen=True)
class Job:
    """One run from rest (see the module docstring); hashable, so equal jobs are run once."""

    model: str  # "dem" or "reduced"
    values: tuple  # sorted ColumnParams values
    taps: int
    record_taps: int = 0
    positions_taps: int = 0
    closure: str = "paper"

    @classmethod
    def of(cls, model, params: ColumnParams, taps, record_taps=0, positions_taps=0,
           closure="paper") -> Job:
        return cls(model, tuple(sorted(params.values().items())), int(taps), int(record_taps),
                   int(positions_taps), closure if model == "reduced" else "paper")

    @property
    def params(self) -> ColumnParams:
        return ColumnParams(**dict(self.values))

    @property
    def cost(self) -> int:
        """Taps of the DEM (the reduced model costs ~1e-3 of a DEM tap)."""
        return self.taps if self.model == "dem" else 0


@dataclass
class Run:
    """What a ``Job`` produced: tap samples ``k``, ``ybar``, ``w`` (``taps + 1``, from the start),
    the spheres' ``y`` and ``v`` at every tap start (``(taps + 1, N)``; the reduced model: its
    ball), and the recordings ``t``, ``ybar_t``, ``positions`` (``None`` if not asked)."""

    job: Job
    k: np.ndarray
    ybar: np.ndarray
    w: np.ndarray
    y: np.ndarray
    v: np.ndarray
    t: np.ndarray | None = None
    ybar_t: np.ndarray | None = None
    positions: np.ndarray | None = None
    wall_s: float = 0.0
    stats: dict = field(default_factory=dict)

    @property
    def params(self) -> ColumnParams:
        return self.job.params

    @property
    def tap_samples(self) -> np.ndarray:
        from ..result import TAP_DTYPE
        out = np.zeros(self.k.size, dtype=TAP_DTYPE)
        out["k"], out["ybar"], out["w"] = self.k, self.ybar, self.w
        out["t"] = self.k * self.params.T
        return out


def run_job(job: Job, on_tap=None) -> Run:
    """Run ``job``; ``on_tap()`` is called after each DEM tap (for the progress bar)."""
    import time

    t0 = time.perf_counter()
    p = job.params
    if job.model == "reduced":
        return _reduced_run(job, p, t0)
    record_dt = p.T / SAMPLES_PER_TAP
    it = _iterate(job, p, record_dt)
    k, yb, w, ys, vs = [], [], [], [], []
    t_rec, y_rec, pos = [], [], []
    stats = {}
    for n, res in enumerate(it):
        if n == 0:  # the start: the first chunk holds it
            k.append(res.tap_samples["k"][0])
            yb.append(res.tap_samples["ybar"][0])
            w.append(res.tap_samples["w"][0])
            ys.append(_start_y(job, p))
            vs.append(np.zeros_like(ys[-1]))
        k.append(res.tap_samples["k"][-1])
        yb.append(res.tap_samples["ybar"][-1])
        w.append(res.tap_samples["w"][-1])
        ys.append(np.atleast_1d(_state_y(res.final_state)).copy())
        vs.append(np.atleast_1d(_state_v(res.final_state)).copy())
        if n < job.record_taps:
            t_rec.append(res.t)
            y_rec.append(res.ybar)
            if n < job.positions_taps:
                pos.append(res.positions)
        stats = res.stats
        if on_tap is not None and job.model == "dem":
            on_tap()
    run = Run(job, np.array(k), np.array(yb), np.array(w), np.array(ys), np.array(vs),
              wall_s=time.perf_counter() - t0, stats=dict(stats))
    if t_rec:
        run.t, run.ybar_t = np.concatenate(t_rec), np.concatenate(y_rec)
    if pos:
        run.positions = np.concatenate(pos)
    return run


def _reduced_run(job, p, t0) -> Run:
    """The reduced model in two calls (recorded taps, then the rest): its ball's state per tap
    is not kept (``y``, ``v`` hold the mass centre's tap samples)."""
    import time

    from ..reduced import simulate_reduced
    first = simulate_reduced(p, job.record_taps, record=("ybar",), record_dt=p.T / SAMPLES_PER_TAP,
                             closure=job.closure)
    rest = simulate_reduced(p, job.taps - job.record_taps, record=(), closure=job.closure,
                            state=first.final_state)
    ts = np.concatenate([first.tap_samples, rest.tap_samples])
    run = Run(job, ts["k"], ts["ybar"], ts["w"], ts["ybar"][:, None], ts["w"][:, None],
              wall_s=time.perf_counter() - t0, stats=dict(rest.stats))
    if job.record_taps:
        run.t, run.ybar_t = first.t, first.ybar
    return run


def _iterate(job, p, record_dt):
    """One ``Result`` per tap, each continuing the last, recording while asked."""
    if job.model == "dem":
        from ..dem import simulate_dem

        def chunk(record, state):
            return simulate_dem(p, 1, record=record, record_dt=record_dt, state=state,
                                **DEM_OPTIONS)
    else:
        from ..reduced import simulate_reduced

        def chunk(record, state):
            return simulate_reduced(p, 1, record=record, record_dt=record_dt, state=state,
                                    closure=job.closure)
    state = None
    for n in range(job.taps):
        record = ("ybar", "positions") if n < job.positions_taps else \
            (("ybar",) if n < job.record_taps else ())
        res = chunk(record, state)
        state = res.final_state
        yield res


def _start_y(job, p):
    if job.model == "dem":
        from ..dem import equilibrium
        return equilibrium(p)[0]
    from ..closures import ball
    return np.array([ball(p, job.closure).Y0])


def _state_y(state):
    return state.y if hasattr(state, "y") else state.Y


def _state_v(state):
    return state.v if hasattr(state, "v") else state.V


class Progress:
    """A tqdm bar over the planned DEM taps (thread-safe ``tap()``), silent when disabled."""

    def __init__(self, total, enabled=True, desc="tapcore paper"):
        self.lock = threading.Lock()
        self.bar = None
        if enabled:
            import sys

            from tqdm import tqdm
            self.bar = tqdm(total=total, unit="tap", desc=desc, file=sys.stderr,
                            smoothing=0.05, mininterval=1.0)

    def tap(self):
        if self.bar is not None:
            with self.lock:
                self.bar.update(1)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def run_all(jobs, workers=None, progress=True) -> dict:
    """Run each distinct job once; ``{job: Run or the exception it raised}``.

    Larger jobs start first (the pool then ends together); one failing job loses only its own
    result.
    """
    jobs = sorted(set(jobs), key=lambda j: -j.cost)
    bar = Progress(sum(j.cost for j in jobs), enabled=progress)
    n = max(1, os.cpu_count() or 1) if workers is None else int(workers)

    def one(job):
        try:
            return job, run_job(job, on_tap=bar.tap)
        except (SimulationError, ValueError, RuntimeError, FloatingPointError) as err:
            return job, err

    try:
        with ThreadPoolExecutor(max_workers=n) as pool:
            return dict(pool.map(one, jobs))
    finally:
        bar.close()


def sqrt_gd(p: ColumnParams) -> float:
    return math.sqrt(p.g * p.d)
