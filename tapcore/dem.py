"""The discrete element model of the tapped column, eqs. 1-7.

``N`` spheres on a floor moving as eq. 1, forces from law A (Walton-Braun) or law B (bilinear,
eqs. 3-4) with the penalty F (see ``tapcore.contact``), integrated by velocity Verlet.

Choices (``docs/physics.md``, "Contact law A", "Contact law B", "The penalty F", "Time step and
presets"):

- Velocity Verlet, kick-drift-kick, second order.  Law B's approach/separate sign, and the
  penalty's "approaching", come from the overlap change over the step, i.e. the half-step relative
  velocity.
- Steps never cross the floor's velocity jumps: tap ``k`` is a pulse segment ``[kT, kT + pi/omega]``
  of ``n1 = ceil((pi/omega)/dt)`` equal steps and a rest segment ``[kT + pi/omega, (k+1)T]`` of
  ``n2 = ceil(tau_r/dt)`` equal steps (none when ``tau_r = 0``).  Times are ``kT + offset + j h``,
  never accumulated, so tap samples fall on step boundaries and a run continued from
  ``final_state`` equals one long run bit for bit.  ``stats["dt"]`` is the largest step used.
- One numba kernel (``tapcore.dem_kernel.advance``, two layouts) integrates a bounded chunk of
  one segment in place; Python loops over taps, segments and chunks, flushes the floor-impact
  buffer when it fills and checks for NaN after every chunk.  Nothing per step is stored.
- Start (the paper's linear solve): ``a_0 = N m g / k``, ``a_i = (N - i) m g / k`` with ``k = K1``
  (law A, on its loading branch: ``a_max = a``) or ``kappa`` (law B), velocities zero.
- Energy balance: ``E = sum(m v^2/2 + m g y) + recoverable elastic energy``, ``D`` the energy
  dissipated by the laws and the penalty (law B's and the penalty's accumulated step by step,
  law A's read from the contacts' histories, see ``tapcore.dem_kernel``), ``W`` the floor's work
  ``int F_floor v0 dt`` (trapezoid on step boundaries); ``residual = E(t) - E(0) + D - W``.
  Measured (tests/test_dem.py): second order in ``dt`` for law A, forced or not; first order for
  law B, whose force jumps at every turning point, so long law-B columns need a smaller ``dt``
  than ``dt_default`` (N = 200, one tap at ``dt_default`` = 0.02 ``dt_stable``, shortened by
  ``EPS_REF/eps`` for law B: residual 1e-2 of the floor work at e = 0.95, 5e-2 at e = 0.8).
- Law B's zero-velocity dead band is ``DEAD_BAND sqrt(g d)`` (see ``tapcore.contact``).
- ``integrator`` picks this Verlet integrator or the exact one (``tapcore.dem_exact``, no step);
  ``"auto"`` takes the faster where the exact one applies (``tapcore.dem_choice``).

The column's set-up and state, which both integrators and the reduced model's Verlet ball share,
are ``tapcore.dem_column``; the numba kernel is ``tapcore.dem_kernel``, the driving that every
model shares ``tapcore.driver``.
"""

from __future__ import annotations

import math
import time
from functools import partial

import numpy as np

from .contact import PASSED_THROUGH, PENALTY_OMEGA_H
from .dem_choice import choose
from .dem_column import (
    DEMState,
    VerletColumn,
    dem_column,
    dem_state,
    equilibrium,
    make_state,
    overlaps,
    verlet_column,
)
from .dem_kernel import advance, energy, history_loss, mean, new_accumulators, static_accelerations
from .driver import (
    check_dt,
    check_state,
    default_record_dt,
    energy_stats,
    floor_impacts,
    iterate,
    simulate,
    tap_samples,
)
from .driver import result as driver_result
from .errors import SimulationError
from .floor import tap_segments
from .params import ColumnParams
from .result import Result

#: Sphere-steps per kernel call: ~30 ms of work, the granularity of NaN checks and cancellation.
CHUNK_SPHERE_STEPS = 5_000_000

#: Floor impacts buffered inside the kernel before Python flushes them.
IMPACT_BUFFER = 1024

#: Verlet steps a tap may take (``ValueError`` beyond): K1 = 1e9 at the defaults takes 3e7.
MAX_STEPS_PER_TAP = 1_000_000_000

__all__ = [
    "DEMState",
    "VerletColumn",
    "default_record_dt",
    "dem_column",
    "dem_state",
    "equilibrium",
    "iter_dem",
    "iterate_column",
    "make_state",
    "simulate_column",
    "simulate_dem",
    "verlet_column",
]

# ----------------------------------------------------------------------------- the run
def _start(column: VerletColumn, state) -> DEMState:
    """The state a run advances: the column's start, or a copy of ``state``."""
    if state is None:
        return make_state(column, *column.start)
    state = check_state(state, DEMState, column.name, f"a {column.name!r} result")
    if state.y.shape != (column.n,):
        raise ValueError(f"state has {state.y.shape[0]} spheres, the model {column.n}")
    if state.params != column.params.values():
        # Changed parameters: forces of the old ones no longer apply.
        state.f_floor = float(static_accelerations(state.y, state.a_max, 0.0, column.kernel,
                                                   state.acc))
        state.params = column.params.values()
        state.t = state.k * column.params.T
    return state


def _segments(params: ColumnParams, dt: float) -> list[tuple]:
    """``(pulse, n, h, u0)`` of each segment of a tap: ``n`` equal steps of ``h <= dt``."""
    steps = [(pulse, max(1, math.ceil(length / dt)), u0, length)
             for pulse, u0, _, length in tap_segments(params)]
    return [(pulse, n, length / n, u0) for pulse, n, u0, length in steps]


def _error_message(column: VerletColumn, err: np.ndarray, h: float) -> str:
    kind, contact, t, wh = int(err[0]), int(err[1]), err[2], err[3]
    where = "the floor contact of sphere 1" if contact == 0 else \
        f"the contact of spheres {contact} and {contact + 1}"
    if kind == PASSED_THROUGH:
        return (f"{column.name}: at t = {t:.9g} s a sphere passed through {where} (overlap "
                f"reached the centre distance); use the penalty (penalty=True), a gentler tap or "
                f"a smaller dt (now {h:.3g} s)")
    return (f"{column.name}: at t = {t:.9g} s the penalty at {where} made the step unstable "
            f"(omega_loc h = {wh:.3g} > {PENALTY_OMEGA_H}) with dt = {h:.3g} s. The step must be "
            f"below {h * PENALTY_OMEGA_H / wh:.3g} s for this overlap, and smaller still if the "
            f"overlap grows: this tap is too violent for these springs (raise K1, or tap "
            f"gently)")


class _Recorder:
    """The sample buffers of one run (sized for all its samples: nothing grows per step)."""

    def __init__(self, column, taps, segs, strides, record, state, fresh):
        per_tap = sum(n // s + (1 if n % s else 0) for (_, n, _, _), s in zip(segs, strides))
        nsamp = taps * per_tap + (1 if fresh else 0) if record else 0
        self.t, self.ybar = np.empty(nsamp), np.empty(nsamp)
        self.pos = np.empty((nsamp if "positions" in record else 0, column.n))
        self.n = 0
        if record and fresh:
            self.t[0], self.ybar[0] = state.t, mean(state.y)
            if self.pos.shape[0]:
                self.pos[0] = state.y
            self.n = 1


def _run(column: VerletColumn, dt: float, taps: int, record: tuple, record_dt: float,
         state: DEMState, fresh: bool) -> Result:
    """Integrate ``taps`` whole taps, advancing ``state`` in place (the driver's ``run``)."""
    wall0 = time.perf_counter()
    p, kp = column.params, column.kernel
    segs = _segments(p, dt) if taps > 0 else []
    strides = [max(1, int(min(record_dt / h, 2.0**62))) for _, _, h, _ in segs]
    rec = _Recorder(column, taps, segs, strides, record, state, fresh)
    y, v, a_max = state.y, state.v, state.a_max
    accum = new_accumulators()
    acc0 = accum[0]
    E0 = energy(y, v, a_max, 0.0, kp)
    acc0["floor_force"], acc0["floor_work"], acc0["floor_work0"] = (
        state.f_floor, state.floor_work, state.floor_work)
    acc0["dissipated_closed"] = state.dissipated - history_loss(a_max, kp)
    acc0["energy0"], acc0["dissipated0"] = E0, state.dissipated
    acc0["max_overlap"] = max(0.0, overlaps(column, y).max())
    taps_out = [(state.k, state.t, mean(y), mean(v))] if fresh else []
    impacts, steps, res_end = [], 0, 0.0
    for _ in range(taps):
        for seg, stride in zip(segs, strides):
            _advance_segment(column, state, seg, stride, accum, rec, impacts)
            steps += seg[1]
            res_end = energy(y, v, a_max, 0.0, kp) - E0 \
                + (_dissipated(accum, a_max, kp) - acc0["dissipated0"]) \
                - (acc0["floor_work"] - acc0["floor_work0"])
            acc0["residual_max"] = max(acc0["residual_max"], abs(res_end))
        state.k += 1
        state.t = state.k * p.T
        taps_out.append((state.k, state.t, mean(y), mean(v)))
    state.f_floor = float(acc0["floor_force"])
    state.dissipated = _dissipated(accum, a_max, kp)
    state.floor_work = float(acc0["floor_work"])
    return _result(column, state, taps_out, impacts, record, rec, acc0, steps, segs, res_end,
                   time.perf_counter() - wall0)


def _dissipated(accum, a_max, kp) -> float:
    """``D``: what ended histories and the penalty dissipated plus what open ones hold."""
    return float(accum[0]["dissipated_closed"] + history_loss(a_max, kp))


def _advance_segment(column, state, seg, stride, accum, rec, impacts) -> None:
    """One segment of the current tap, in chunks of ``CHUNK_SPHERE_STEPS``; NaN is checked and
    the impact buffer emptied after each."""
    pulse, n, h, u0 = seg
    y, v = state.y, state.v
    t0 = state.k * column.params.T + u0
    imp, err = np.empty((IMPACT_BUFFER, 3)), np.zeros(4)
    chunk = max(1, CHUNK_SPHERE_STEPS // column.n)
    j, nimp = 0, 0
    while j < n:
        status, j, rec.n, nimp = advance(
            y, v, state.acc, state.a_max, accum, column.kernel, pulse, n, j, min(n, j + chunk),
            h, t0, u0, stride, rec.t, rec.ybar, rec.pos, rec.n, imp, nimp, err)
        if status == 2:
            raise SimulationError(_error_message(column, err, h))
        if not (np.isfinite(y).all() and np.isfinite(v).all()):
            raise SimulationError(f"{column.name}: NaN or inf in the state by t = "
                                  f"{t0 + j * h:.9g} s (tap {state.k}); check the parameters "
                                  f"and the start state")
        if nimp == IMPACT_BUFFER or (j == n and nimp):
            impacts.append(imp[:nimp].copy())
            nimp = 0


def _result(column, state, taps_out, impacts, record, rec, acc0, steps, segs, res_end,
            wall) -> Result:
    p, s = column.params, column.ybar_scale
    k, t, ybar, w = zip(*taps_out) if taps_out else ((), (), (), ())
    samples = tap_samples(k, t, np.array(ybar) * s, np.array(w) * s)
    stats = {
        "steps": int(steps), "wall_s": wall, "dt": max((h for _, _, h, _ in segs), default=0.0),
        "max_overlap": float(acc0["max_overlap"]) / p.d,
        **energy_stats(res_end, state.dissipated - float(acc0["dissipated0"]),
                       float(acc0["floor_work"] - acc0["floor_work0"]),
                       float(acc0["floor_work_abs"]), p.N * p.m * p.g * p.d),
        "sphere_steps": int(steps) * column.n,
    }
    scale = stats["energy_scale"]
    stats["energy_residual_max"] = float(acc0["residual_max"]) / scale
    stats["energy_residual_max_abs"] = float(acc0["residual_max"])
    n = rec.n
    return driver_result(column.name, p, samples, floor_impacts(impacts), state, stats, record,
                         t=rec.t[:n], ybar=rec.ybar[:n] * s, positions=rec.pos[:n],
                         extra=column.extra)


def _check_steps(column: VerletColumn, dt: float) -> float:
    """``dt`` if a tap takes at most ``MAX_STEPS_PER_TAP`` steps of it, else ``ValueError``."""
    steps = column.params.T / dt
    if steps > MAX_STEPS_PER_TAP:
        raise ValueError(f"dt = {dt:.3g} s takes {steps:.3g} steps a tap (T = "
                         f"{column.params.T:.3g} s), above {MAX_STEPS_PER_TAP:.0e}: one tap "
                         "would not end in reasonable time; raise dt, or lower K1 or tau_r" +
                         (", or run the DEM with integrator='exact'" if column.name == "dem"
                          else ""))
    return dt


# ----------------------------------------------------------------------------- public API
def simulate_column(column: VerletColumn, taps: int, *, dt=None, record=("ybar",),
                    record_dt=None, state=None) -> Result:
    """Run ``column`` for ``taps`` taps at step ``dt`` (``None``: its default)."""
    dt = _check_steps(column, check_dt(dt, column.dt_stable, column.dt_default))
    return simulate(partial(_run, column, dt), partial(_start, column), column.params, taps,
                    record, record_dt, state)


def iterate_column(column: VerletColumn, taps=None, *, dt=None, record=("ybar",),
                   record_dt=None, state=None):
    """One ``Result`` per tap of ``column`` (forever if ``taps`` is None)."""
    dt = _check_steps(column, check_dt(dt, column.dt_stable, column.dt_default))
    return iterate(partial(_run, column, dt), partial(_start, column), column.params, taps,
                   record, record_dt, state)


def simulate_dem(params: ColumnParams, taps: int, *, dt=None, record=("ybar",), record_dt=None,
                 state=None, residual="keep", integrator="auto") -> Result:
    """Run the DEM for ``taps`` whole taps and return a ``Result`` (model ``"dem"``).

    ``dt=None`` uses ``params.dt_default``; a ``dt`` not below ``params.dt_stable`` is a
    ``ValueError``.  ``record`` is a subset of ``("ybar", "positions")`` (``t`` comes with either);
    ``record_dt`` defaults to ``default_record_dt(params)``.  Without ``state`` the column starts
    at its static equilibrium (``equilibrium``) and the samples include ``t = 0``; a run continued
    from ``state`` (an earlier ``final_state``) holds only the samples after its start, so the
    two concatenate to the long run.  ``stats`` holds ``steps``, ``wall_s``, ``dt`` (largest step
    used), ``max_overlap`` (over ``d``), ``energy_residual`` (``|E - E0 + D - W|`` at the end
    over ``energy_scale``, the total absolute floor work or ``N m g d`` if none) and the absolute
    values.  ``floor_impacts.v`` is sphere 1's lab-frame velocity after the step that opened the
    floor contact.  ``residual`` is law A's residual-overlap rule, ``"keep"`` or ``"lower"``
    (``residual_code``).  ``integrator`` is ``"auto"``, ``"verlet"`` or ``"exact"``
    (``tapcore.dem_choice``; ``stats["integrator"]`` says which ran and
    ``stats["integrator_choice"]`` why).  Raises ``SimulationError`` on NaN, a sphere passing
    through, or an unstable penalty step.
    """
    name, why = choose(params, integrator, dt, residual)
    if name == "exact":
        from .dem_exact import simulate_dem_exact
        res = simulate_dem_exact(params, taps, record=record, record_dt=record_dt, state=state)
    else:
        res = simulate_column(dem_column(params, residual), taps, dt=dt, record=record,
                              record_dt=record_dt, state=state)
    return _chosen(res, name, why)


def _chosen(res: Result, name: str, why: str) -> Result:
    res.stats["integrator"], res.stats["integrator_choice"] = name, why
    res.extra["integrator"] = name
    return res


def iter_dem(params: ColumnParams, taps=None, *, dt=None, record=("ybar",), record_dt=None,
             state=None, residual="keep", integrator="auto"):
    """Yield one ``Result`` per tap (forever if ``taps`` is None); see ``simulate_dem``.

    Each chunk's ``final_state`` continues into the next, and the chunks concatenate to the one
    long run (only the first, when started fresh, holds the ``t = 0`` samples).
    """
    name, why = choose(params, integrator, dt, residual)
    if name == "exact":
        from .dem_exact import iter_dem_exact
        chunks = iter_dem_exact(params, taps, record=record, record_dt=record_dt, state=state)
    else:
        chunks = iterate_column(dem_column(params, residual), taps, dt=dt, record=record,
                                record_dt=record_dt, state=state)
    return (_chosen(res, name, why) for res in chunks)
