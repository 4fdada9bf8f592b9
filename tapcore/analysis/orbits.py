"""Orbit (bifurcation) diagrams for every model: ``orbit_diagram`` and ``iter_orbit_diagram``.

For each parameter value and each seed (initial state), drop ``transient`` iterates and keep the
next ``keep``:

- the map: iterates of eq. 13, ``v`` (default) or ``theta`` (both kept, in ``aux``), computed in
  parallel with numba ``prange`` over (value, seed);
- the simulated models: the tap samples ``ybar(kT)/d`` (``aux["w"]`` is ``w(kT)/sqrt(g d)``), one
  job per value on a thread pool over their ``nogil`` kernels.

``continuation=True`` starts each value from the last state of the previous one (serially, in
the order of ``values``), per seed.  Without it every value starts from its seeds.

``model`` is a name with its options as keywords (``dt=``, ``integrator=``, ``gravity=``,
``gamma_kind=``: ``tapcore.models``), or a model value (its parameters are then the base).
"""

from __future__ import annotations

import math
import os
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field

import numpy as np

from .. import checks
from ..errors import SimulationError
from ..models import as_model
from . import common
from .periods import Classification, classify

#: Defaults of ``transient`` and ``keep``: (map iterates, simulated taps).
TRANSIENT = {"map": 1000, "sim": 50}
KEEP = {"map": 200, "sim": 50}

#: Relative offset in theta of the seeds placed next to the period-1 points.
SEED_OFFSET = 1e-3

#: Values per parallel block of the map in ``iter_orbit_diagram``.
MAP_BLOCK = 512


@dataclass
class OrbitDiagram:
    """An orbit diagram: ``samples[i, k, s]`` is kept sample ``k`` at ``values[i]``, seed ``s``.

    ``quantity``/``units`` say what the samples are; ``aux`` holds the other coordinate(s) with
    the same shape; ``rest[i, k, s]`` marks samples at rest (map: a relaunch from rest, kind 1 or
    2 of ``map_step``; simulated: ``common.rest_flags``).  ``seed_ids`` names each seed.
    """

    model: str
    param: str
    values: np.ndarray
    samples: np.ndarray
    rest: np.ndarray
    seed_ids: tuple
    quantity: str
    units: str
    aux: dict
    base: dict
    transient: int
    keep: int
    continuation: bool
    gamma_kind: str | None = None
    final_states: list = field(default_factory=list, repr=False)

    def classify(self, **kw) -> list[list[Classification]]:
        """``classify`` of every (value, seed) column; ``kw`` go to ``classify``."""
        return [[self.classify_one(i, s, **kw) for s in range(self.samples.shape[2])]
                for i in range(self.values.size)]

    def classify_one(self, i, s=0, **kw) -> Classification:
        """``classify`` of value ``i``, seed ``s``.

        The map's iterates are classified as pairs ``(theta, v)``, with the 0-1 test on the
        phase ``theta``: in a chaotic sea ``v`` drifts slowly and the test reads it as regular
        (measured at e = 1, gamma = 3.5: K = -0.12 on v, 0.997 on theta).  The simulated
        models' samples ``ybar(kT)/d`` as in ``classify_taps`` (0-1 test on ``w``).
        """
        x = self.samples[i, :, s]
        if "theta" in self.aux:  # the map's iterates
            x = np.stack([self.aux["theta"][i, :, s], self.aux["v"][i, :, s]], axis=1)
            return classify(x, rest=self.rest[i, :, s], **kw)
        return classify(x, rest=self.rest[i, :, s], chaos_samples=self.aux["w"][i, :, s], **kw)

    def periods(self, **kw) -> np.ndarray:
        """``(n_values, n_seeds)`` periods (0 = not periodic)."""
        return np.array([[c.period for c in row] for row in self.classify(**kw)], dtype=int)


def orbit_diagram(model, param, values, *, base=None, transient=None, keep=None,
                  continuation=False, seeds=None, sample="v", workers=None,
                  **options) -> OrbitDiagram:
    """Orbit diagram of ``model`` over ``param`` in ``values`` (see the module docstring).

    ``seeds``: ``None`` is the physical start (at rest on the floor at a tap start).  For the map,
    a list whose items are ``None``, ``(theta0, v0)`` or an integer ``m`` (a start next to the
    period-1 point ``v = m omega T``, ``cos theta* = m omega T (1 - e)/gamma``), or
    ``"period-1"`` for ``[None, 1, 2, 3]``.  For the simulated models a list of ``None``, states
    (a ``final_state``) or callables ``params -> state``.  ``workers``: threads for the simulated
    models (default: the CPU count); ``options``: the model's (e.g. ``dt``, the soft models'
    step).
    """
    spec = _Spec(model, param, values, base, transient, keep, continuation, seeds, sample,
                 workers, options)
    if spec.iterated:
        return _diagram(spec, _map_all(spec), [None] * spec.values.size)
    shape = (spec.values.size, spec.keep, len(spec.seeds))
    samples, rest = np.empty(shape), np.zeros(shape, dtype=bool)
    aux = {name: np.empty(shape) for name in spec.aux_names}
    finals = [None] * spec.values.size
    for i, _value, col in _columns(spec):
        samples[i], rest[i] = col["samples"], col["rest"]
        for name, arr in aux.items():
            arr[i] = col[name]
        finals[i] = col.get("final_states")
    return _diagram(spec, {"samples": samples, "rest": rest, **aux}, finals)


def _diagram(spec, cols, finals):
    aux = {name: cols[name] for name in spec.aux_names}
    return OrbitDiagram(spec.model, spec.param, spec.values, cols["samples"], cols["rest"],
                        spec.seed_ids, spec.quantity, spec.units, aux, spec.base.values(),
                        spec.transient, spec.keep, spec.continuation,
                        spec.gamma_kind if spec.iterated else None, finals)


def iter_orbit_diagram(model, param, values, *, base=None, transient=None, keep=None,
                       continuation=False, seeds=None, sample="v", workers=None, **options):
    """Yield ``(index, value, samples)`` columns (``samples``: ``(keep, n_seeds)``) as they finish.

    The map and any ``continuation=True`` diagram yield in the order of ``values``; the simulated
    models without continuation yield in finishing order.  Same arguments as ``orbit_diagram``.
    Stopping the iteration early cancels the values not yet started.
    """
    spec = _Spec(model, param, values, base, transient, keep, continuation, seeds, sample,
                 workers, options)
    for i, value, col in _columns(spec):
        yield i, value, col["samples"]


class _Spec:
    """Validated arguments of an orbit diagram."""

    def __init__(self, model, param, values, base, transient, keep, continuation, seeds,
                 sample, workers, options):
        self.base_model = as_model(model, base, **options)
        self.model = self.base_model.name
        self.iterated = not self.base_model.simulated  # the map: iterates, not taps
        self.base = self.base_model.params
        self.gamma_kind = self.base_model.gamma_kind
        self.param = common.check_param(self.base_model, param)
        self.values = np.atleast_1d(np.asarray(values, dtype=float))
        if self.values.ndim != 1 or self.values.size == 0:
            raise ValueError(f"values has shape {self.values.shape}; expected a non-empty 1-D list")
        kind = "map" if self.iterated else "sim"
        self.transient = checks.integer(
            "transient", TRANSIENT[kind] if transient is None else transient, 0)
        self.keep = checks.integer("keep", KEEP[kind] if keep is None else keep, 1)
        self.continuation = bool(continuation)
        if self.continuation and self.param == "N" and not self.iterated:
            raise ValueError("continuation=True cannot carry a state across values of N")
        self.workers = (max(1, os.cpu_count() or 1) if workers is None
                        else checks.integer("workers", workers, 1))
        if self.iterated:
            self._init_map(seeds, sample)
        else:
            self._init_simulated(seeds)

    def _init_map(self, seeds, sample):
        self.table = common.map_table(self.base, self.param, self.values, self.gamma_kind)
        if sample not in ("v", "theta"):
            raise ValueError(f"sample = {sample!r} is not one of ('v', 'theta') for the map")
        self.quantity = sample
        self.units = ("v = 2 omega V / g (eq. 13)" if sample == "v"
                      else "theta = omega t mod omega T (rad)")
        self.aux_names = ("theta", "v")
        self.seeds = [None, 1, 2, 3] if seeds == "period-1" else list(seeds or [None])
        self.seed_ids = tuple(_map_seed_id(s) for s in self.seeds)

    def _init_simulated(self, seeds):
        self.models = [self.base_model.with_params(common.params_for(self.base, self.param, v))
                       for v in self.values]
        self.quantity, self.units = "ybar/d", "ybar(kT)/d (mass centre at the tap starts)"
        self.aux_names = ("w",)
        self.seeds = list(seeds) if seeds is not None else [None]
        self.seed_ids = tuple("rest" if s is None else f"seed{j}"
                              for j, s in enumerate(self.seeds))


def _map_seed_id(seed):
    if seed is None:
        return "rest"
    if isinstance(seed, (int, np.integer)):
        return f"v={int(seed)}wT"
    theta0, v0 = seed
    return f"({theta0:g},{v0:g})"


def _columns(spec):
    if spec.iterated:
        yield from _map_blocks(spec)
    elif spec.continuation:
        yield from _sim_continued(spec)
    else:
        yield from _sim_parallel(spec)


# -- the map ----------------------------------------------------------------------------------
def _map_start(seed, gamma, e, omega_T):
    """Initial ``(theta0, v0)`` of a map seed (see ``orbit_diagram``)."""
    if seed is None:
        return 0.0, gamma
    if isinstance(seed, (int, np.integer)):
        m = int(seed)
        if m < 1:
            raise ValueError(f"period-1 seed m = {m} must be >= 1")
        c = m * omega_T * (1.0 - e) / gamma if gamma > 0 else 2.0
        theta = math.acos(c) if 0.0 < c < 1.0 else math.pi / 4
        return theta * (1.0 + SEED_OFFSET), m * omega_T
    theta0, v0 = float(seed[0]), float(seed[1])
    if not (0.0 <= theta0 < omega_T and v0 >= 0.0):
        raise ValueError(f"map seed (theta0, v0) = ({theta0}, {v0}) must have theta0 in "
                         f"[0, omega_T = {omega_T}) and v0 >= 0")
    return theta0, v0


def _map_starts(spec, idx):
    """``(len(idx), n_seeds, 2)`` initial states of the seeds at the values ``idx``."""
    return np.array([[_map_start(s, *spec.table[i]) for s in spec.seeds] for i in idx])


def _map_run(spec, idx):
    """Run the map at the values ``idx`` (a slice) from their seeds, in parallel."""
    from ._map_kernels import orbit_tails

    n_s = len(spec.seeds)
    table = spec.table[idx]
    g, e, wT = (np.repeat(table[:, c], n_s) for c in range(3))
    starts = _map_starts(spec, range(spec.values.size)[idx])
    th0, v0 = starts[..., 0].ravel(), starts[..., 1].ravel()
    out = _map_out(g.size, spec.keep)
    orbit_tails(th0, v0, g, e, wT, spec.transient, *out)
    return _map_reshape(spec, out, table.shape[0])


def _map_run_continued(spec):
    """All values serially, each from the previous value's last state (parallel over seeds)."""
    from ._map_kernels import orbit_tails_continued

    starts = _map_starts(spec, [0])[0]
    n_v, n_s = spec.values.size, len(spec.seeds)
    out = _map_out(n_v * n_s, spec.keep)
    t = spec.table
    orbit_tails_continued(starts[:, 0].copy(), starts[:, 1].copy(), t[:, 0].copy(),
                          t[:, 1].copy(), t[:, 2].copy(), spec.transient, *out)
    return _map_reshape(spec, out, n_v)


def _map_out(jobs, keep):
    return (np.empty((jobs, keep)), np.empty((jobs, keep)),
            np.empty((jobs, keep), dtype=np.int64))


def _map_reshape(spec, out, n_values):
    """Kernel rows ``value * n_seeds + seed`` -> ``(n_values, keep, n_seeds)`` arrays."""
    th, v, kind = (a.reshape(n_values, len(spec.seeds), spec.keep).transpose(0, 2, 1)
                   for a in out)
    if not np.isfinite(v).all():
        raise SimulationError("impact map overflowed in the orbit diagram: v is not finite")
    return {"samples": v if spec.quantity == "v" else th, "theta": th, "v": v,
            "rest": kind != 0}


def _map_all(spec):
    return _map_run_continued(spec) if spec.continuation else _map_run(spec, slice(None))


def _map_blocks(spec):
    """Columns in the order of ``values``, computed a block of values at a time."""
    if spec.continuation:
        blocks = [(slice(None), _map_all(spec))]
    else:
        blocks = [(slice(lo, lo + MAP_BLOCK), None)
                  for lo in range(0, spec.values.size, MAP_BLOCK)]
    for sl, cols in blocks:
        cols = _map_run(spec, sl) if cols is None else cols
        for j, i in enumerate(range(spec.values.size)[sl]):
            yield i, spec.values[i], {k: a[j] for k, a in cols.items()}


# -- the simulated models ---------------------------------------------------------------------
def _sim_seed_state(seed, params):
    return seed(params) if callable(seed) else seed


def _sim_one(spec, i, states):
    """Run every seed at value ``i`` from ``states``; return the column dict."""
    m = spec.models[i]
    params = m.params
    taps = spec.transient + spec.keep
    cols = {"samples": np.empty((spec.keep, len(spec.seeds))),
            "w": np.empty((spec.keep, len(spec.seeds))),
            "rest": np.zeros((spec.keep, len(spec.seeds)), dtype=bool), "final_states": []}
    for s, state in enumerate(states):
        res = m.simulate(taps, state=state)
        tail = res.tap_samples[-spec.keep:]
        if tail.size < spec.keep:
            raise RuntimeError(f"{spec.model} returned {tail.size} tap samples, expected "
                               f">= {spec.keep}")
        cols["samples"][:, s] = tail["ybar"] / params.d
        cols["w"][:, s] = tail["w"] / math.sqrt(params.g * params.d)
        cols["rest"][:, s] = common.rest_flags(m, tail)
        cols["final_states"].append(res.final_state)
    return cols


def _sim_parallel(spec):
    def job(i):
        states = [_sim_seed_state(s, spec.models[i].params) for s in spec.seeds]
        return i, _sim_one(spec, i, states)

    with ThreadPoolExecutor(max_workers=spec.workers) as pool:
        futures = [pool.submit(job, i) for i in range(spec.values.size)]
        try:
            for fut in as_completed(futures):
                i, col = fut.result()
                yield i, spec.values[i], col
        finally:
            for fut in futures:  # a consumer that stops early cancels what has not started
                fut.cancel()


def _sim_continued(spec):
    states = None
    for i in range(spec.values.size):
        if states is None:
            states = [_sim_seed_state(s, spec.models[i].params) for s in spec.seeds]
        col = _sim_one(spec, i, states)
        states = col["final_states"]
        yield i, spec.values[i], col
