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
from ..params import ColumnParams
from . import _models
from .orbits import KEEP, TRANSIENT, orbit_diagram
from .periods import classify_taps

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
               gamma_kind="gamma", workers=None, progress=None, dt=None) -> RegimeMap:
    """Grid of period classes (and largest exponents) of ``model`` over ``x`` and ``y``.

    ``x``, ``y`` are ``(param, values)`` pairs; see the module docstring.  ``dt``: the soft
    models' step (``None``: their default).
    """
    grid = _Grid(model, x, y, base, transient, keep, gamma_kind, dt)
    shape = (grid.ys.size, grid.xs.size)
    kinds, periods = np.zeros(shape, dtype=int), np.zeros(shape, dtype=int)
    exps = np.full(shape, np.nan)
    failures = {}
    total = kinds.size
    for done, (ix, iy, cl, lam) in enumerate(
            iter_regime_map(model, x, y, base=base, transient=transient, keep=keep,
                            lyapunov=lyapunov, gamma_kind=gamma_kind, workers=workers,
                            dt=dt), 1):
        if isinstance(cl, SimulationError):
            kinds[iy, ix], failures[(iy, ix)] = FAILED, str(cl)
        else:
            kinds[iy, ix], periods[iy, ix], exps[iy, ix] = cl.code, cl.period, lam
        if progress is not None:
            progress(done, total)
    return RegimeMap(grid.model, grid.px, grid.xs, grid.py, grid.ys, kinds, periods, exps,
                     failures)


def iter_regime_map(model, x, y, *, base=None, transient=None, keep=None, lyapunov=True,
                    gamma_kind="gamma", workers=None, dt=None):
    """Yield ``(ix, iy, Classification, largest_exponent)`` per grid point as it finishes.

    A point whose run raised ``SimulationError`` yields the error in place of the
    classification (and NaN), so one bad point does not lose the map.
    """
    grid = _Grid(model, x, y, base, transient, keep, gamma_kind, dt)
    if grid.model == "map":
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
    def __init__(self, model, x, y, base, transient, keep, gamma_kind, dt=None):
        self.model = _models.check_model(model)
        (self.px, xs), (self.py, ys) = x, y
        _models.check_param(model, self.px)
        _models.check_param(model, self.py)
        if self.py == "gamma":
            raise ValueError("param_y = 'gamma': put gamma on the x axis (the map's rows are "
                             "built from ColumnParams, which has no gamma)")
        self.xs = np.atleast_1d(np.asarray(xs, dtype=float))
        self.ys = np.atleast_1d(np.asarray(ys, dtype=float))
        self.base = ColumnParams() if base is None else base
        kind = "map" if model == "map" else "sim"
        self.transient = checks.integer("transient",
                                        TRANSIENT[kind] if transient is None else transient, 0)
        self.keep = checks.integer("keep", KEEP[kind] if keep is None else keep, 1)
        self.gamma_kind = gamma_kind
        if dt is not None and model == "map":
            raise ValueError(f"dt = {dt!r}: the impact map has no time step")
        self.dt = dt

    def params(self, ix, iy):
        row = _models.params_for(self.base, self.py, self.ys[iy])
        return _models.params_for(row, self.px, self.xs[ix])


def _map_rows(grid, lyapunov):
    from ..impact_map import impact_map_lyapunov

    for iy, yv in enumerate(grid.ys):
        row = _models.params_for(grid.base, grid.py, yv)
        od = orbit_diagram("map", grid.px, grid.xs, base=row, transient=grid.transient,
                           keep=grid.keep, gamma_kind=grid.gamma_kind)
        exps = np.full(grid.xs.size, np.nan)
        if lyapunov:
            t = _models.map_table(row, grid.px, grid.xs, grid.gamma_kind)
            exps = impact_map_lyapunov(t[:, 0], t[:, 1], t[:, 2], max(grid.keep, 100),
                                       transient=grid.transient)[0]
        for ix in range(grid.xs.size):
            yield ix, iy, od.classify_one(ix), float(exps[ix])


def _sim_point(grid, ix, iy, lyapunov):
    from .lyapunov import benettin

    params = grid.params(ix, iy)
    try:
        res = _models.simulate(grid.model, params, grid.transient + grid.keep, dt=grid.dt)
        tail = res.tap_samples[-grid.keep:]
        cl = classify_taps(grid.model, params, tail)
        lam = math.nan
        if lyapunov:
            lam = benettin(grid.model, params, grid.keep, 0, state=res.final_state,
                           dt=grid.dt).largest
    except SimulationError as err:
        return ix, iy, err, math.nan
    return ix, iy, cl, lam
