"""Error against run time: the work-precision report of the stepped models and its look-ups.

``tapcore accuracy [--quick]`` (or ``python -m tapcore.accuracy``) runs the paper's Fig. 1
(periodic, ``f = 15 Hz``, ``a/d = 0.5``) and Fig. 2 (chaotic, ``a/d = 1.5``) cases under both
contact laws, prints a table and a verdict, and writes ``accuracy.json``, ``accuracy.txt`` and
``accuracy.png``:

- errors: the largest ``|ybar - ybar_ref|/d`` over the first tap (the reference interpolated
  onto the run's own samples, its interpolation error estimated and reported), the tap-sample
  error after ``k`` taps, the restitution error of one floor impact, the energy residual;
- chaotic case: the predictability horizon (first time the error reaches 0.1 d) against the
  step, and the distance between the tap-sample distributions (the orbit diagram's histogram),
  quoted against the distance between two reference runs started 1e-9 d apart (its noise floor);
- cost: wall time per simulated tap on this machine, numba's compile excluded.

The step presets it measures are ``tapcore.presets`` (re-exported here with ``preset_dt``).

Modules: ``measures`` (the error measures), ``studies`` (the runs), ``report`` (the presets the
measurements support, the verdict, the table, the files), ``plot`` (the figure), ``lookup`` (the
shipped report for the app: ``load_report``, ``work_precision_curves``, ``estimate_error``),
``cli``.  Importing this package loads only the look-ups; the rest loads on first use.
"""

import importlib

from ..presets import DEM_FRACTIONS as PRESETS
from ..presets import PAPER_STEP, paper_dt, preset_dt
from ..presets import REDUCED_FRACTIONS as REDUCED_PRESETS
from .lookup import (
    INTERACTIVE_TOL,
    REPORT_DIR,
    REPORT_JSON,
    estimate_error,
    load_report,
    resolves_first_tap,
    work_precision_curves,
)

_LAZY = {
    "measures": ("divergence_time", "first_tap_error", "interpolation_error", "pulse_error",
                 "tap_error", "wasserstein"),
    "studies": ("CASES", "FULL", "LAWS", "QUICK", "Settings", "case_params", "dem_study",
                "horizon_study", "reduced_study", "restitution_study", "stats_study"),
    "report": ("build_report", "choose_presets", "exact_speedup", "table", "verdict",
               "write_report"),
    "plot": ("plot",),
    "cli": ("main", "parser"),
}
_WHERE = {name: module for module, names in _LAZY.items() for name in names}

__all__ = [
    "CASES", "FULL", "INTERACTIVE_TOL", "LAWS", "PAPER_STEP", "PRESETS", "QUICK",
    "REDUCED_PRESETS", "REPORT_DIR", "REPORT_JSON", "Settings", "build_report", "case_params",
    "choose_presets", "dem_study", "divergence_time", "estimate_error", "exact_speedup",
    "first_tap_error", "horizon_study", "interpolation_error", "load_report", "main", "paper_dt",
    "parser", "plot", "preset_dt", "pulse_error", "reduced_study", "resolves_first_tap",
    "restitution_study", "stats_study", "table", "tap_error", "verdict", "wasserstein",
    "work_precision_curves", "write_report",
]


def __getattr__(name: str):
    if name not in _WHERE:
        raise AttributeError(f"module 'tapcore.accuracy' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_WHERE))
