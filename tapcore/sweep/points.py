"""One grid point: run the model, keep its tap samples, classify them, estimate the exponent.

This is the work a Dask task does, a batch of points at a time (``run_batch``); it runs on the
workers, so it only needs ``tapcore`` there.  What it records per point:

* the last ``taps`` samples after ``transient``: ``ybar(kT)/d`` and ``w(kT)`` (m/s) for the
  simulated models (the Poincare map S of eq. 15), ``theta`` and ``v`` for the impact map;
* the period class of ``tapcore.analysis.classify`` and the largest Lyapunov exponent per tap;
* the model's stats and the point's wall and CPU time;
* a ``SimulationError``'s message: a point whose run failed is stored as failed, with NaN
  samples, never as a result; if only the exponent's runs failed, the samples and class stay,
  the exponent is NaN and the message starts with ``lyapunov:``.
"""

from __future__ import annotations

import time

import numpy as np

from ..errors import SimulationError
from ..presets import preset_dt
from .grid import GridSpec, option_choices

#: Regime codes stored in the ``regime`` variable: 1 + the index in ``tapcore.analysis.KINDS``,
#: and two of our own.  NOT_COMPUTED (0, also what an unwritten chunk reads as) marks a point
#: whose class was not computed: not run yet, or the analysis was not available.  It is never
#: guessed.  FAILED marks a point whose run raised a SimulationError.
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


def sample_vars(model: str):
    return SAMPLE_VARS["map" if model == "map" else "simulated"]


def run_batch(spec: GridSpec, start: int, stop: int) -> dict:
    """Points ``start..stop-1`` of ``spec``: a dict of arrays with a leading point axis."""
    points = [run_point(spec, i) for i in range(start, stop)]
    return {k: np.stack([p[k] for p in points]) for k in points[0]}


def run_point(spec: GridSpec, i: int) -> dict:
    t0, c0 = time.perf_counter(), time.thread_time()
    (s1, _), (s2, _) = sample_vars(spec.model)
    out = {s1: np.full(spec.taps, np.nan), s2: np.full(spec.taps, np.nan),
           "regime": np.int8(NOT_COMPUTED), "period": np.int16(0), "K01": np.nan,
           "lyapunov": np.nan, "error": np.str_("")}
    out.update({f"stat_{k}": np.nan for k in STAT_KEYS[spec.model]})
    try:
        if spec.model == "map":
            _map_point(spec, i, out)
        else:
            _simulated_point(spec, i, out)
    except SimulationError as err:
        out["regime"] = np.int8(FAILED)
        out["error"] = np.str_(f"SimulationError: {err}"[:ERROR_LEN])
    out["error"] = np.asarray(out["error"], dtype=f"<U{ERROR_LEN}")
    out["wall_s"] = time.perf_counter() - t0
    out["cpu_s"] = time.thread_time() - c0  # below wall_s when the machine is oversubscribed
    return out


# -- the impact map ---------------------------------------------------------------------------
def map_args(spec: GridSpec, i: int) -> tuple[float, float, float]:
    """``(gamma, e, omega_T)`` of point ``i``: ``e = e_f``, ``gamma`` with ``g`` or ``g/N``."""
    p = spec.point_params(i)
    gamma = spec.point_coords(i).get("gamma")
    if gamma is None:
        kind = spec.options.get("gamma_kind", "gamma")
        gamma = p.gamma if kind == "gamma" else p.gamma_N
    return float(gamma), float(p.e_f), float(p.omega_T)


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
    p = spec.point_params(i)
    n = spec.transient + spec.taps
    result = simulate(spec, p, n)
    samples = result.tap_samples[-spec.taps:]
    expected = spec.transient + 1 + np.arange(spec.taps)  # the store's tap coordinate
    if samples.shape[0] != spec.taps or np.any(samples["k"] != expected):
        raise RuntimeError(f"{spec.model} returned tap samples k = {samples['k']} for {n} taps; "
                           f"expected the last {spec.taps}")
    out["ybar"], out["w"] = samples["ybar"] / p.d, samples["w"].copy()
    for k in STAT_KEYS[spec.model]:
        value = result.stats.get(k)
        out[f"stat_{k}"] = np.nan if value is None else float(value)  # None: not applicable
    _classify(out, out["ybar"], _rest_flags(spec.model, p, samples))
    if spec.lyapunov and lyapunov_supported(spec):
        _exponent(out, lambda: _largest_exponent(spec, p, result.final_state))


def _exponent(out, compute):
    """Store the exponent; if its own runs fail, keep the samples and class, say why."""
    try:
        out["lyapunov"] = compute()
    except SimulationError as err:
        out["error"] = np.str_(f"lyapunov: SimulationError: {err}"[:ERROR_LEN])


def simulate(spec: GridSpec, params, taps: int, state=None):
    """Run ``spec.model`` for ``taps`` taps at the preset's step, recording only tap samples."""
    opts = dict(spec.options)
    if spec.model == "hard_ball":
        from ..hard_ball import simulate_hard_ball
        return simulate_hard_ball(params, taps, record=(), state=state, **opts)
    dt = preset_dt(params, spec.preset, spec.model)
    if spec.model == "reduced":
        from ..reduced import simulate_reduced
        return simulate_reduced(params, taps, dt=dt, record=(), state=state, **opts)
    from ..dem import simulate_dem
    return simulate_dem(params, taps, dt=dt, record=(), state=state)


def lyapunov_supported(spec: GridSpec) -> bool:
    """Whether ``tapcore.analysis``'s Benettin estimate runs the model exactly as the sweep does.

    It runs the models at their defaults (the default step, the hard ball under ``g/N``, the
    reduced model's default integrator); under another preset or option the exponent would
    belong to another model, so it is left NaN ("not computed").
    """
    if spec.model == "map":
        return True
    defaults = all(v == option_choices(spec.model, k)[0] for k, v in spec.options.items())
    return spec.preset == "default" and defaults


def _rest_flags(model, params, samples):
    try:
        from ..analysis._models import rest_flags
    except ImportError:
        return None
    return rest_flags(model, params, samples)


def _classify(out, samples, rest):
    try:
        from ..analysis import classify
    except ImportError:
        return  # regime stays NOT_COMPUTED
    c = classify(samples, rest=rest)
    out["regime"], out["period"], out["K01"] = np.int8(1 + c.code), np.int16(c.period), c.K


def _largest_exponent(spec, params, state) -> float:
    """Largest exponent per tap of the tap-to-tap map (Benettin) over ``taps`` taps from
    ``state``, the end of the sampled run (as ``tapcore.analysis.regime_map`` does); NaN if
    the analysis is not available."""
    try:
        from ..analysis.lyapunov import benettin
    except ImportError:
        return np.nan
    return float(benettin(spec.model, params, spec.taps, 0, state=state).largest)
