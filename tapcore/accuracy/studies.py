"""The studies of the work-precision report: what each run measures, at which steps.

- DEM steps from the contact time / 10 down to the paper's ``1e-3 sqrt(m/K1)`` and below, against
  a reference at 1/8 of the paper's step, itself checked against 1/16;
- the reduced model with each integrator (Verlet at several steps, exact), against the exact;
- the restitution of one floor impact; the chaotic case's predictability horizon and its
  tap-sample distribution against a reference's.

Wall times exclude numba's compile (``warm_up`` runs every kernel first).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..dem import dem_state, equilibrium, simulate_dem
from ..params import ColumnParams
from ..presets import paper_dt
from ..reduced import reduced_model, simulate_reduced
from ..reduced_exact import FREE, ReducedExactState, simulate_reduced_exact
from .measures import (
    divergence_time,
    first_tap_error,
    growth_rate,
    interpolation_error,
    pulse_error,
    tap_error,
    wasserstein,
)

#: The paper's Fig. 1 (periodic) and Fig. 2 (chaotic) cases.
CASES = {"fig1": {"f": 15.0, "a_over_d": 0.5}, "fig2": {"f": 15.0, "a_over_d": 1.5}}
LAWS = ("walton-braun", "bilinear")


@dataclass
class Settings:
    """What one report computes.  Steps are ``dt = contact_time / n`` for ``n`` in ``steps``
    (plus the paper's step and its ``below`` fraction); the reference is the paper's step over
    ``ref_divisor``, checked against twice that divisor."""

    name: str
    N: int
    taps: int
    steps: tuple
    below: tuple
    ref_divisor: int
    reduced_steps: tuple
    restitution_steps: tuple
    horizon_taps: int
    horizon_steps: tuple
    stats_taps: int
    stats_transient: int
    stats_steps: tuple
    stats_ref: int
    paper_in_horizon: bool = True
    ref_steps: int | None = None  # reference t_c/ref_steps instead of the paper's (tests)
    extra: dict = field(default_factory=dict)


FULL = Settings(name="full", N=20, taps=2, steps=(10, 20, 50, 100, 200, 500, 1000),
                below=(0.5,), ref_divisor=8, reduced_steps=(10, 30, 100, 300, 1000, 3000),
                restitution_steps=(10, 20, 50, 100, 200, 500, 1000), horizon_taps=8,
                horizon_steps=(10, 30, 100, 300, 1000), stats_taps=300, stats_transient=10,
                stats_steps=(10, 30), stats_ref=100)


QUICK = Settings(name="quick", N=5, taps=1, steps=(10, 30, 100), below=(), ref_divisor=2,
                 reduced_steps=(10, 100), restitution_steps=(10, 100), horizon_taps=3,
                 horizon_steps=(10, 30), stats_taps=24, stats_transient=2, stats_steps=(10,),
                 stats_ref=30, paper_in_horizon=False)


def case_params(case: str, law: str, N: int) -> ColumnParams:
    return ColumnParams(N=N, contact_law=law, **CASES[case])


def _record_dt(p: ColumnParams, dt: float) -> float:
    """Every step of a coarse run; 1 us for fine ones (reference interpolation error ~1e-8 d)."""
    return max(dt, 1e-6)


def timed(fn, *args, **kw):
    """``fn(*args, **kw)`` and its wall time (the kernels are compiled by ``warm_up``)."""
    t0 = time.perf_counter()
    res = fn(*args, **kw)
    return res, time.perf_counter() - t0


def warm_up() -> None:
    """Compile (or load) every kernel the report times, so no timing includes it."""
    for law in LAWS:
        p = ColumnParams(N=3, contact_law=law, tau_r=0.01, a_over_d=1.5)
        simulate_dem(p, 1)
        simulate_reduced(p, 1)
        simulate_reduced_exact(p, 1)


def dem_study(case: str, law: str, s: Settings, log) -> dict:
    """First-tap and tap-sample errors, energy residual and cost of the DEM against its step."""
    p = case_params(case, law, s.N)
    tc, hp = p.contact_time, paper_dt(p)
    h_ref = hp / s.ref_divisor if s.ref_steps is None else tc / s.ref_steps
    ref, w_ref = timed(simulate_dem, p, s.taps, dt=h_ref, record_dt=_record_dt(p, h_ref))
    check, _ = timed(simulate_dem, p, s.taps, dt=h_ref / 2, record_dt=_record_dt(p, h_ref))
    log(f"  {case} {law}: reference dt = {h_ref:.3g} s ({w_ref / s.taps:.1f} s/tap)")
    conv = {"dt_ref": h_ref, "dt_check": h_ref / 2,
            "first_tap": first_tap_error(check, ref, p), "tap": tap_error(check, ref, p),
            "pulse": pulse_error(check, ref, p), "interpolation": interpolation_error(ref, p),
            "growth": growth_rate(check.t, np.abs(check.ybar - np.interp(check.t, ref.t, ref.ybar))
                              / p.d)}
    dts = [(f"t_c/{n}", tc / n) for n in s.steps]
    if s.ref_steps is None:
        dts += [("paper", hp)] + [(f"paper*{b:g}", hp * b) for b in s.below]
    rows = []
    for label, dt in sorted(dts, key=lambda x: -x[1]):
        if dt >= p.dt_stable:
            continue
        run, wall = timed(simulate_dem, p, s.taps, dt=dt, record_dt=_record_dt(p, dt))
        rows.append({"label": label, "dt": dt, "dt_over_tc": dt / tc,
                     "dt_over_stable": dt / p.dt_stable, "dt_over_paper": dt / hp,
                     "first_tap": first_tap_error(run, ref, p), "tap": tap_error(run, ref, p),
                     "pulse": pulse_error(run, ref, p),
                     "energy_residual": run.stats["energy_residual"],
                     "max_overlap": run.stats["max_overlap"], "wall_per_tap": wall / s.taps,
                     "sphere_steps_per_tap": run.stats["steps"] * p.N / s.taps})
    return {"case": case, "law": law, "model": "dem", "N": s.N, "taps": s.taps,
            "contact_time": tc, "dt_stable": p.dt_stable, "paper_dt": hp, "reference": conv,
            "rows": rows}


def reduced_study(case: str, law: str, s: Settings, log) -> dict:
    """The reduced model: Verlet at several steps and the exact integrator, against the exact."""
    p = case_params(case, law, s.N)
    model = reduced_model(p)
    tc = p.contact_time_floor * p.N  # its contact lasts N times one sphere's
    ref, _ = timed(simulate_reduced_exact, p, s.taps, record_dt=1e-6)
    best = min(timed(simulate_reduced_exact, p, s.taps, record=())[1] for _ in range(3))
    rows = [{"label": "exact", "integrator": "exact", "dt": None, "first_tap": 0.0, "tap": 0.0,
             "pulse": 0.0,
             "energy_residual": ref.stats["energy_residual"], "wall_per_tap": best / s.taps,
             "events_per_tap": ref.stats["steps"] / s.taps}]
    for n in s.reduced_steps:
        dt = tc / n
        if dt > model.dt_stable:
            continue
        run, wall = timed(simulate_reduced, p, s.taps, dt=dt, record_dt=_record_dt(p, dt))
        rows.append({"label": f"t_c/{n}", "integrator": "verlet", "dt": dt,
                     "dt_over_tc": dt / tc, "dt_over_stable": dt / model.dt_stable,
                     "first_tap": first_tap_error(run, ref, p), "tap": tap_error(run, ref, p),
                     "pulse": pulse_error(run, ref, p),
                     "energy_residual": run.stats["energy_residual"],
                     "wall_per_tap": wall / s.taps})
    conv = {"interpolation": interpolation_error(ref, p),
            "exact_energy_residual": ref.stats["energy_residual"]}
    log(f"  {case} {law}: reduced, exact {best / s.taps * 1e3:.2f} ms/tap")
    return {"case": case, "law": law, "model": "reduced", "N": s.N, "taps": s.taps,
            "contact_time": tc, "dt_stable": model.dt_stable, "reference": conv, "rows": rows}


def restitution_study(law: str, s: Settings) -> dict:
    """``|v_out/v_in - e_f|`` of one floor impact (no gravity to speak of, still floor)."""
    p = ColumnParams(N=1, contact_law=law, g=1e-6, a_over_d=0.0, f=1000.0, tau_r=1e-3)
    v_in, gap = 0.1, 1e-5
    tc = p.contact_time_floor
    rows = []
    for n in s.restitution_steps + ("paper",):
        dt = paper_dt(p) if n == "paper" else tc / n
        res = simulate_dem(p, 1, dt=dt, record=(), state=dem_state(p, [p.r + gap], [-v_in]))
        (imp,) = res.floor_impacts
        rows.append({"label": n if n == "paper" else f"t_c/{n}", "dt": dt, "dt_over_tc": dt / tc,
                     "dt_over_stable": dt / p.dt_stable,
                     "error": abs(imp["v"] / v_in - p.e_f)})
    st = ReducedExactState(k=0, t=0.0, Y=p.r + gap, V=-v_in, mode=FREE, a_max=0.0,
                           params=p.values())
    (imp,) = simulate_reduced_exact(p, 1, record=(), state=st).floor_impacts
    return {"law": law, "e": p.e_f, "v_in": v_in, "contact_time": tc, "dem": rows,
            "exact": abs(imp["v"] / v_in - p.e_f)}


def horizon_study(law: str, s: Settings, log) -> dict:
    """Fig. 2 (chaotic): when the error reaches 0.1 d, against the step."""
    p = case_params("fig2", law, s.N)
    tc, hp = p.contact_time, paper_dt(p)
    h_ref = hp if s.paper_in_horizon else tc / (3 * max(s.horizon_steps))
    ref, _ = timed(simulate_dem, p, s.horizon_taps, dt=h_ref, record_dt=_record_dt(p, h_ref))
    check, _ = timed(simulate_dem, p, s.horizon_taps, dt=h_ref / 2,
                      record_dt=_record_dt(p, h_ref))
    rows = []
    for n in s.horizon_steps:
        run, _ = timed(simulate_dem, p, s.horizon_taps, dt=tc / n, record_dt=_record_dt(p, tc / n))
        err = np.abs(run.ybar - np.interp(run.t, ref.t, ref.ybar)) / p.d
        rows.append({"label": f"t_c/{n}", "dt": tc / n, "dt_over_tc": 1.0 / n,
                     "horizon": divergence_time(run, ref, p),
                     "first_tap": first_tap_error(run, ref, p),
                     "growth": growth_rate(run.t, err)})
    ref_h = divergence_time(check, ref, p)
    log(f"  fig2 {law}: horizon of the reference pair {ref_h:.3g} s")
    return {"law": law, "taps": s.horizon_taps, "dt_ref": h_ref, "ref_horizon": ref_h,
            "rows": rows}


def stats_study(law: str, s: Settings, log) -> dict:
    """Fig. 2: distance between tap-sample distributions (the orbit diagram) and the step."""
    p = case_params("fig2", law, s.N)
    tc = p.contact_time
    n_all = s.stats_taps + s.stats_transient

    def samples(dt, shift=0.0):
        state = None
        if shift:
            y, v = equilibrium(p)
            state = dem_state(p, y + shift * p.d, v)
        res = simulate_dem(p, n_all, dt=dt, record=(), state=state)
        return res.tap_samples["ybar"][-s.stats_taps:] / p.d

    t0 = time.perf_counter()
    ref = samples(tc / s.stats_ref)
    twin = samples(tc / s.stats_ref, shift=1e-9)
    log(f"  fig2 {law}: statistics reference {time.perf_counter() - t0:.0f} s")
    rows = []
    for n in s.stats_steps:
        a = samples(tc / n)
        rows.append({"label": f"t_c/{n}", "dt": tc / n, "dt_over_tc": 1.0 / n,
                     "wasserstein": wasserstein(a, ref), "mean": float(a.mean()),
                     "std": float(a.std())})
    return {"law": law, "taps": s.stats_taps, "transient": s.stats_transient,
            "dt_ref": tc / s.stats_ref, "noise_floor": wasserstein(twin, ref),
            "ref_mean": float(ref.mean()), "ref_std": float(ref.std()), "rows": rows}
