"""The driver layer every simulated model runs through (the DEM, the reduced model with either
integrator, the hard ball): the argument checks, the start state, the per-tap iterator and the
assembly of the one ``Result``.  A model module holds only its physics and two functions:

- ``start(state)``: the state to advance, a new object: the model's rest state when ``state`` is
  ``None``, else a checked copy of an earlier ``final_state`` (``check_state``);
- ``run(taps, record, record_dt, state, fresh)``: advance ``state`` in place by ``taps`` whole
  taps and return its ``Result`` (``final_state`` is ``state``); ``fresh`` says the run starts
  from rest, so its samples include the start.

``simulate`` and ``iterate`` check the common arguments once and call them; ``iterate`` yields
one ``Result`` per tap, each continued from a copy of the last ``final_state``, so the chunks
concatenate to the one long run, bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from . import checks
from .result import IMPACT_DTYPE, TAP_DTYPE, Result

#: What a run can record besides its tap samples (``t`` comes with either).
RECORDABLE = ("ybar", "positions")
#: The most recorded values a tap may hold (``record_dt`` finer than this is refused): 80 MB.
MAX_RECORD_PER_TAP = 10_000_000


@dataclass(kw_only=True)
class TapState:
    """What every model's state at a tap start ``t = k T`` holds (``state=`` continues it).

    ``model`` names the run that made it (a state continues only its own model), ``params`` the
    ``ColumnParams`` values it was run with; ``dissipated`` and ``floor_work`` accumulate over
    all the runs that led here.
    """

    model: str
    k: int
    t: float
    params: dict
    dissipated: float = 0.0
    floor_work: float = 0.0

    def copy(self):
        return replace(self, params=dict(self.params))


# ----------------------------------------------------------------------------- argument checks
def check_taps(taps) -> int:
    return checks.integer("taps", taps, 0)


def default_record_dt(params) -> float:
    """Sampling interval for ``t``/``ybar``/``positions`` when ``record_dt=None``: 20 samples per
    pulse and 200 per tap at least (smooth plots of every bounce)."""
    return min(params.pulse_duration / 20.0, params.T / 200.0)


def check_record(record, record_dt, params, recordable=RECORDABLE) -> tuple[tuple, float]:
    """``record`` as a tuple of names in ``recordable``, and the sampling interval."""
    record = tuple(record) if record is not None else ()
    bad = [x for x in record if x not in recordable]
    if bad:
        raise ValueError(f"record = {record!r}: {bad} not in {recordable}")
    if record_dt is None:
        return record, default_record_dt(params)
    record_dt = checks.number("record_dt", record_dt, 0, lo_open=True)
    values = params.T / record_dt * (1 + ("positions" in record) * params.N)
    if record and values > MAX_RECORD_PER_TAP:
        raise ValueError(f"record_dt = {record_dt:.3g} s would record {values:.3g} values a tap "
                         f"(T = {params.T:.3g} s), above {MAX_RECORD_PER_TAP:.0e}; raise "
                         f"record_dt, or record fewer series")
    return record, record_dt


def check_dt(dt, dt_stable: float, dt_default: float) -> float:
    """A Verlet step: ``dt_default`` for ``None``, else a number in ``(0, dt_stable)``: at
    ``omega dt = 2`` itself Verlet's oscillation grows (a double eigenvalue -1)."""
    if dt is None:
        return dt_default
    checks.number("dt", dt, 0, lo_open=True)
    if dt >= dt_stable:
        raise ValueError(f"dt = {dt:.6g} s is not below the stability limit dt_stable = "
                         f"{dt_stable:.6g} s (2/omega_max); the default is {dt_default:.6g} s")
    return float(dt)


def check_state(state, cls, model: str, what: str):
    """A copy of ``state`` if it is a ``cls`` made by ``model``, else ``ValueError`` saying that
    it must be ``what`` (e.g. "a 'dem' result")."""
    if not isinstance(state, cls) or state.model != model:
        got = type(state).__name__ + (f" of {state.model!r}" if isinstance(state, TapState)
                                      else "")
        raise ValueError(f"state must be the final_state of {what}, got {got}")
    return state.copy()


# ----------------------------------------------------------------------------- the drivers
def simulate(run, start, params, taps, record, record_dt, state, recordable=RECORDABLE):
    """``run`` for ``taps`` taps from ``start(state)`` (see the module docstring)."""
    taps = check_taps(taps)
    record, record_dt = check_record(record, record_dt, params, recordable)
    fresh = state is None
    return run(taps, record, record_dt, start(state), fresh)


def iterate(run, start, params, taps, record, record_dt, state, recordable=RECORDABLE):
    """One ``Result`` per tap (forever if ``taps`` is None); the arguments are checked now."""
    taps = None if taps is None else check_taps(taps)
    record, record_dt = check_record(record, record_dt, params, recordable)
    fresh = state is None
    return _per_tap(run, taps, record, record_dt, start(state), fresh)


def _per_tap(run, taps, record, record_dt, state, fresh):
    done = 0
    while taps is None or done < taps:
        res = run(1, record, record_dt, state, fresh)
        fresh = False
        state = res.final_state.copy()
        done += 1
        yield res


# ----------------------------------------------------------------------------- the result
def tap_samples(k, t, ybar, w) -> np.ndarray:
    """The Poincare samples (``TAP_DTYPE``) from their columns."""
    out = np.zeros(len(k), dtype=TAP_DTYPE)
    out["k"], out["t"], out["ybar"], out["w"] = k, t, ybar, w
    return out


def floor_impacts(chunks) -> np.ndarray:
    """``IMPACT_DTYPE`` rows from the kernels' ``(n, 3)`` buffers of ``(t, phase, v)``."""
    out = np.zeros(sum(len(c) for c in chunks), dtype=IMPACT_DTYPE)
    if len(out):
        rows = np.concatenate(chunks)
        out["t"], out["phase"], out["v"] = rows[:, 0], rows[:, 1], rows[:, 2]
    return out


def energy_stats(residual, dissipated, floor_work, floor_work_abs, fallback_scale) -> dict:
    """The energy balance ``residual = E - E0 + D - W`` of a run, over ``energy_scale``: the
    floor's total absolute work, or ``fallback_scale`` if the floor did none."""
    scale = floor_work_abs if floor_work_abs > 0 else fallback_scale
    return {"energy_residual": float(abs(residual) / scale),
            "energy_residual_abs": float(abs(residual)), "energy_scale": scale,
            "dissipated": float(dissipated), "floor_work": float(floor_work),
            "floor_work_abs": float(floor_work_abs)}


def result(model, params, samples, impacts, state, stats, record, t=None, ybar=None,
           positions=None, extra=None) -> Result:
    """The ``Result``: ``t`` if anything was recorded, ``ybar``/``positions`` if asked for."""
    return Result(model=model, params=params.values(), tap_samples=samples,
                  floor_impacts=impacts, final_state=state, stats=stats,
                  t=t if record else None, ybar=ybar if "ybar" in record else None,
                  positions=positions if "positions" in record else None,
                  extra=dict(extra or {}))
