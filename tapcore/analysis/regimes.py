"""Regime maps: period classes and largest exponents over two parameters.

``regime_map(model, (param_x, values_x), (param_y, values_y), ...)`` classifies the asymptotic
samples at every grid point (``classify``: ``kinds[iy, ix]`` indexes ``KINDS``, ``periods``) and,
with ``lyapunov=True``, estimates the largest exponent (the map: QR per iterate; the others:
Benettin per tap, continuing the classified run).

- The map: each row ``y`` is one parallel orbit diagram over ``x`` plus one vectorised
  ``impact_map_lyapunov`` call; ``gamma`` may only be the x parameter.
- The simulated models: one job per grid point on a thread pool over their ``nogil`` kernels.
  ``iter_regime_map`` yields the points as they finish (finishing order), so the DEM's map is
  progressive; ``regime_map(..., progress=callback)`` calls ``callback(done, total)``.
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass

import numpy as np

from .. import checks
from ..errors import SimulationError
from ..models import as_model
from . import common
from .orbits import KEEP, TRANSIENT, orbit_diagram
from .periods import MIN_SAMPLES, classify_taps

#: ``RegimeMap.kinds`` code of a grid point whose run failed.
FAILED = -1


@dataclass
class RegimeMap:
    """``kinds[iy, ix]`` (codes of ``KINDS``; ``FAILED`` where the run raised
    ``SimulationError``, its message in ``failures[(iy, ix)]``), ``periods[iy, ix]``,
    ``exponents[iy, ix]`` (NaN where not computed or failed; ``-inf`` for locked orbits)."""

    model: str
    param_x: str
    values_x: np.ndarray
    param_y: str
    values_y: np.ndarray
    kinds: np.ndarray
    periods: np.ndarray
    exponents: np.ndarray
    failures: dict


def regime_map(model, x, y, *, base=None, transient=None, keep=None, lyapunov=True,
               workers=None, progress=None, **options) -> RegimeMap:
    """Grid of period classes (and largest exponents) of ``model`` over ``x`` and ``y``.

    ``x``, ``y`` are ``(param, values)`` pairs; see the module docstring.  ``model`` is a name
    with its ``options`` (e.g. ``dt``, the soft models' step) or a model value.
    """
    grid = _Grid(model, x, y, base, transient, keep, options)
    shape = (grid.ys.size, grid.xs.size)
    kinds, periods = np.zeros(shape, dtype=int), np.zeros(shape, dtype=int)
    exps = np.full(shape, np.nan)
    failures = {}
    total = kinds.size
    for done, (ix, iy, cl, lam) in enumerate(
            iter_regime_map(grid.model, x, y, transient=transient, keep=keep,
                            lyapunov=lyapunov, workers=workers), 1):
        if isinstance(cl, SimulationError):
            kinds[iy, ix], failures[(iy, ix)] = FAILED, str(cl)
        else:
            kinds[iy, ix], periods[iy, ix], exps[iy, ix] = cl.code, cl.period, lam
        if progress is not None:
            progress(done, total)
    return RegimeMap(grid.model.name, grid.px, grid.xs, grid.py, grid.ys, kinds, periods, exps,
                     failures)


def iter_regime_map(model, x, y, *, base=None, transient=None, keep=None, lyapunov=True,
                    workers=None, **options):
    """Yield ``(ix, iy, Classification, largest_exponent)`` per grid point as it finishes.

    A point whose run raised ``SimulationError`` yields the error in place of the
    classification (and NaN), so one bad point does not lose the map.
    """
    grid = _Grid(model, x, y, base, transient, keep, options)
    if not grid.model.simulated:
        yield from _map_rows(grid, lyapunov)
        return
    jobs = [(ix, iy) for iy in range(grid.ys.size) for ix in range(grid.xs.size)]
    n_workers = (max(1, os.cpu_count() or 1) if workers is None
                 else checks.integer("workers", workers, 1))
    with ThreadPoolExecutor(max_workers=n_workers) as pool:
        futures = [pool.submit(_sim_point, grid, ix, iy, lyapunov) for ix, iy in jobs]
        try:
            for fut in as_completed(futures):
                yield fut.result()
        finally:
            for fut in futures:
                fut.cancel()


class _Grid:
    def __init__(self, model, x, y, base, transient, keep, options):
        self.model = as_model(model, base, **options)
        (self.px, xs), (self.py, ys) = x, y
        common.check_param(self.model, self.px)
        common.check_param(self.model, self.py)
        if self.py == "gamma":
            raise ValueError("param_y = 'gamma': put gamma on the x axis (the map's rows are "
                             "built from ColumnParams, which has no gamma)")
        self.xs = np.atleast_1d(np.asarray(xs, dtype=float))
        self.ys = np.atleast_1d(np.asarray(ys, dtype=float))
        self.base = self.model.params
        kind = "sim" if self.model.simulated else "map"
        self.transient = checks.integer("transient",
                                        TRANSIENT[kind] if transient is None else transient, 0)
        self.keep = checks.integer("keep", KEEP[kind] if keep is None else keep, MIN_SAMPLES)

    def model_at(self, ix, iy):
        row = common.params_for(self.base, self.py, self.ys[iy])
        return self.model.with_params(common.params_for(row, self.px, self.xs[ix]))


def _map_rows(grid, lyapunov):
    from ..impact_map import impact_map_lyapunov

    for iy, yv in enumerate(grid.ys):
        row = grid.model.with_params(common.params_for(grid.base, grid.py, yv))
        od = orbit_diagram(row, grid.px, grid.xs, transient=grid.transient, keep=grid.keep)
        exps = np.full(grid.xs.size, np.nan)
        if lyapunov:
            t = common.map_table(row.params, grid.px, grid.xs, row.gamma_kind)
            exps = impact_map_lyapunov(t[:, 0], t[:, 1], t[:, 2], max(grid.keep, 100),
                                       transient=grid.transient)[0]
        for ix in range(grid.xs.size):
            yield ix, iy, od.classify_one(ix), float(exps[ix])


def _sim_point(grid, ix, iy, lyapunov):
    from .lyapunov import benettin

    m = grid.model_at(ix, iy)
    try:
        res = m.simulate(grid.transient + grid.keep)
        tail = res.tap_samples[-grid.keep:]
        cl = classify_taps(m, None, tail)
        lam = math.nan
        if lyapunov:
            lam = benettin(m, n=grid.keep, transient=0, state=res.final_state).largest
    except SimulationError as err:
        return ix, iy, err, math.nan
    return ix, iy, cl, lam
