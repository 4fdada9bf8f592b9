"""One grid point: run the model, keep its tap samples, classify them, estimate the exponent.

This is the work a Dask task does, a batch of points at a time (``run_batch``); it runs on the
workers, so it only needs ``tapcore`` there.  What it records per point:

* the last ``taps`` samples after ``transient``: ``ybar(kT)/d`` and ``w(kT)`` (m/s) for the
  simulated models (the Poincare map S of eq. 15), ``theta`` and ``v`` for the impact map;
* the period class of ``tapcore.analysis.classify`` and the largest Lyapunov exponent per tap
  (Benettin's, or the exact DEM's tangent dynamics: the grid's ``lyapunov_method``);
* the model's stats and the point's wall and CPU time;
* which integrator ran it (``stats["integrator"]``: the DEM's ``auto`` choice is per point);
* a ``SimulationError``'s message: a point whose run failed is stored as failed, with NaN
  samples, never as a result; if only the exponent's runs failed, the samples and class stay,
  the exponent is NaN and the message starts with ``lyapunov:``.
"""

from __future__ import annotations

import time

import numpy as np

from ..analysis import classify, classify_taps
from ..analysis.lyapunov import benettin, tangent
from ..errors import SimulationError
from ..models import MODELS
from .grid import GridSpec

#: Regime codes stored in the ``regime`` variable: 1 + the index in ``tapcore.analysis.KINDS``,
#: and two of our own.  NOT_COMPUTED (0, also what an unwritten chunk reads as) marks a point
#: not run yet; it is never guessed.  FAILED marks a point whose run raised a SimulationError.
REGIME_CODES = {-1: "failed", 0: "not computed", 1: "rest", 2: "periodic",
                3: "quasi-periodic", 4: "chaotic"}
FAILED, NOT_COMPUTED = -1, 0

#: Numeric ``stats`` keys of each model kept as ``stat_<key>`` variables.
STAT_KEYS = {
    "map": (),
    "hard_ball": (),
    "reduced": ("steps", "dt", "energy_residual"),
    "dem": ("steps", "dt", "max_overlap", "energy_residual"),
}

#: Names and units of the two sample variables of each model.
SAMPLE_VARS = {
    "map": (("theta", "rad"), ("v", "1")),
    "simulated": (("ybar", "d"), ("w", "m/s")),
}

ERROR_LEN = 300
INTEGRATOR_LEN = 8


def sample_vars(model: str):
    return SAMPLE_VARS["simulated" if MODELS[model].simulated else "map"]


def run_batch(spec: GridSpec, start: int, stop: int) -> dict:
    """Points ``start..stop-1`` of ``spec``: a dict of arrays with a leading point axis."""
    points = [run_point(spec, i) for i in range(start, stop)]
    return {k: np.stack([p[k] for p in points]) for k in points[0]}


def run_point(spec: GridSpec, i: int) -> dict:
    t0, c0 = time.perf_counter(), time.thread_time()
    (s1, _), (s2, _) = sample_vars(spec.model)
    out = {s1: np.full(spec.taps, np.nan), s2: np.full(spec.taps, np.nan),
           "regime": np.int8(NOT_COMPUTED), "period": np.int16(0), "K01": np.nan,
           "lyapunov": np.nan, "error": np.str_(""), "integrator": np.str_("")}
    out.update({f"stat_{k}": np.nan for k in STAT_KEYS[spec.model]})
    try:
        if not MODELS[spec.model].simulated:
            _map_point(spec, i, out)
        else:
            _simulated_point(spec, i, out)
    except SimulationError as err:
        out["regime"] = np.int8(FAILED)
        out["error"] = np.str_(f"SimulationError: {err}"[:ERROR_LEN])
    out["error"] = np.asarray(out["error"], dtype=f"<U{ERROR_LEN}")
    out["integrator"] = np.asarray(out["integrator"], dtype=f"<U{INTEGRATOR_LEN}")
    out["wall_s"] = time.perf_counter() - t0
    out["cpu_s"] = time.thread_time() - c0  # below wall_s when the machine is oversubscribed
    return out


# -- the impact map ---------------------------------------------------------------------------
def map_args(spec: GridSpec, i: int) -> tuple[float, float, float]:
    """``(gamma, e, omega_T)`` of point ``i``: ``e = e_f``, ``gamma`` with ``g`` or ``g/N``
    (or the point's own ``gamma`` axis value)."""
    return spec.point_model(i).map_args(spec.point_coords(i).get("gamma"))


def _map_point(spec, i, out):
    from ..impact_map import impact_map_lyapunov, impact_map_orbit
    gamma, e, omega_T = map_args(spec, i)
    theta, v = impact_map_orbit(gamma, e, omega_T, spec.transient + spec.taps)
    out["theta"], out["v"] = theta[-spec.taps:], v[-spec.taps:]
    # A relaunch from rest lands exactly on (0, gamma) (impact_map.map_step, kind 1).
    rest = (out["theta"] == 0.0) & (out["v"] == gamma)
    _classify(out, out["v"], rest)
    if spec.lyapunov:
        _exponent(out, lambda: impact_map_lyapunov(gamma, e, omega_T, spec.taps,
                                                   transient=spec.transient)[0])


# -- the simulated models ---------------------------------------------------------------------
def _simulated_point(spec, i, out):
    m = spec.point_model(i)
    p = m.params
    n = spec.transient + spec.taps
    result = m.simulate(n)
    samples = result.tap_samples[-spec.taps:]
    expected = spec.transient + 1 + np.arange(spec.taps)  # the store's tap coordinate
    if samples.shape[0] != spec.taps or np.any(samples["k"] != expected):
        raise RuntimeError(f"{spec.model} returned tap samples k = {samples['k']} for {n} taps; "
                           f"expected the last {spec.taps}")
    out["ybar"], out["w"] = samples["ybar"] / p.d, samples["w"].copy()
    out["integrator"] = np.str_(result.stats.get("integrator") or "")
    for k in STAT_KEYS[spec.model]:
        value = result.stats.get(k)
        out[f"stat_{k}"] = np.nan if value is None else float(value)  # None: not applicable
    _store_class(out, classify_taps(m, p, samples))
    if spec.lyapunov:
        # over ``taps`` taps from the end of the sampled run, as regime_map does
        method = tangent if spec.lyapunov_method == "tangent" else benettin
        _exponent(out, lambda: float(method(m, n=spec.taps, transient=0,
                                            state=result.final_state).largest))


def _exponent(out, compute):
    """Store the exponent; if its own runs fail, keep the samples and class, say why."""
    try:
        out["lyapunov"] = compute()
    except SimulationError as err:
        out["error"] = np.str_(f"lyapunov: SimulationError: {err}"[:ERROR_LEN])


def _classify(out, samples, rest):
    _store_class(out, classify(samples, rest=rest))


def _store_class(out, c):
    out["regime"], out["period"], out["K01"] = np.int8(1 + c.code), np.int16(c.period), c.K
