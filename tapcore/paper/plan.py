"""What the report runs: its settings, the paper's parameter points, and the run requests.

Every run starts from rest (eq. 9) at the paper's column (``ColumnParams()``'s defaults:
``N = 20``, ``tau_r = 0.4 s``, ``e_p = e_f = 0.95``).  A point's period class is read on its tap
samples ``transient + 1 .. transient + keep`` (the shipped atlas' protocol in the full report).
Requests for the same point are merged into one run (the longest, recording the most), so a
point shared by a figure, a study and the atlas runs once.
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass

import numpy as np

from .. import assets
from ..params import ColumnParams
from .runs import Job, run_all

#: The shipped DEM atlas of the paper's two studies (``tapcore sweep``).
ATLAS_STORE = assets.ROOT / "atlas_paper_dem.zarr"
#: The same grid run by the exact integrator (classes only): the DEM against itself in C7.
EXACT_ATLAS_STORE = assets.ROOT / "atlas_paper_dem_exact.zarr"

FIGS = {"fig1": {"a_over_d": 0.5, "f": 15.0}, "fig2": {"a_over_d": 1.5, "f": 15.0},
        "fig3": {"a_over_d": 1.5, "f": 15.0, "e_f": 1.0}, "fig4": {"a_over_d": 1.0, "f": 30.0}}
FIG5 = ({"a_over_d": 1.0, "f": 15.0}, {"a_over_d": 1.0, "f": 20.0})
AMPLITUDES = (0.25, 0.5, 0.75, 1.0, 1.25, 1.5)
FREQUENCIES = (5.0, 10.0, 15.0, 20.0, 25.0, 30.0)
STUDIES = {"study 1 (f = 10 Hz)": [{"f": 10.0, "a_over_d": a} for a in AMPLITUDES],
           "study 2 (a/d = 0.5)": [{"a_over_d": 0.5, "f": f} for f in FREQUENCIES]}
ATLAS = [{"a_over_d": a, "f": f} for a, f in itertools.product(AMPLITUDES, FREQUENCIES)]


@dataclass(frozen=True)
class Settings:
    """One report's sizes.  ``atlas``: run the 6 x 6 DEM atlas (else the studies only, and C4/C7
    read the shipped atlas).  C5 searches around Fig. 5's two points: ``c5_f`` at a/d = 1, and
    ``c5_a``, ``c5_N``, ``c5_e`` at f = 15 and 20 Hz; ``map_f`` is the map's scan of f at a/d = 1
    (start, stop, count); ``c1_exact`` the (transient, kept) taps of C1's step-free run;
    ``c7_long`` the tap samples (after the same transient) on which C7 classifies the atlas a
    second time (0: not)."""

    name: str
    fig_taps: int
    c1_taps: int
    transient: int
    keep: int
    part_taps: int
    atlas: bool
    fig5_taps: int
    c5_transient: int
    c5_keep: int
    c5_f: tuple
    c5_a: tuple
    c5_N: tuple
    c5_e: tuple
    map_f: tuple = (12.0, 24.0, 1201)
    c1_exact: tuple = (20, 20)
    c7_long: int = 0

    def to_dict(self):
        return asdict(self)


FULL = Settings("full", fig_taps=10, c1_taps=100, transient=40, keep=60, part_taps=20,
                atlas=True, fig5_taps=50, c5_transient=50, c5_keep=100,
                c5_f=tuple(np.round(np.arange(14.0, 21.01, 0.5), 2)),
                c5_a=(0.8, 0.85, 0.9, 0.95, 1.05, 1.1, 1.15, 1.2),
                c5_N=(16, 18, 22, 24), c5_e=(0.9, 0.93, 0.97, 0.99), c7_long=300)
QUICK = Settings("quick", fig_taps=10, c1_taps=30, transient=10, keep=20, part_taps=12,
                 atlas=False, fig5_taps=50, c5_transient=10, c5_keep=40,
                 c5_f=(15.0, 17.5, 20.0), c5_a=(), c5_N=(), c5_e=(), map_f=(12.0, 24.0, 241),
                 c1_exact=(3, 3))


def params(point: dict) -> ColumnParams:
    """The paper's column at ``point`` (``"e"`` sets ``e_p`` and ``e_f``)."""
    point = dict(point)
    e = point.pop("e", None)
    if e is not None:
        point.update(e_p=e, e_f=e)
    return ColumnParams(**point)


def c5_points(s: Settings) -> list[dict]:
    """The DEM's search for periodic windows near Fig. 5 (one parameter changed at a time)."""
    pts = [{"a_over_d": 1.0, "f": f} for f in s.c5_f]
    for base in FIG5:
        pts += [{**base, "a_over_d": a} for a in s.c5_a]
        pts += [{**base, "N": n} for n in s.c5_N]
        pts += [{**base, "e": e} for e in s.c5_e]
    out = []
    for p in pts + [dict(b) for b in FIG5]:
        if p not in out:
            out.append(p)
    return out


class Plan:
    """Run requests, merged per point, then run together (``execute``)."""

    def __init__(self):
        self.requests = {}
        self.runs = {}

    def want(self, point: dict, taps: int, record=0, positions=0, model="dem",
             closure="paper"):
        p = params(point)
        key = (model, tuple(sorted(p.values().items())), closure if model == "reduced" else "")
        old = self.requests.get(key, (0, 0, 0, p))
        self.requests[key] = (max(old[0], taps), max(old[1], record), max(old[2], positions), p)
        return key

    def jobs(self):
        return {key: Job.of(key[0], p, taps, rec, pos, key[2] or "paper")
                for key, (taps, rec, pos, p) in self.requests.items()}

    @property
    def dem_taps(self) -> int:
        return sum(t for (m, _, _), (t, _, _, _) in self.requests.items() if m == "dem")

    def execute(self, workers=None, progress=True):
        jobs = self.jobs()
        done = run_all(jobs.values(), workers=workers, progress=progress)
        self.runs = {key: done[job] for key, job in jobs.items()}

    def run(self, point: dict, model="dem", closure="paper"):
        """The run of ``point``; raises the exception its job raised."""
        p = params(point)
        key = (model, tuple(sorted(p.values().items())), closure if model == "reduced" else "")
        out = self.runs[key]
        if isinstance(out, Exception):
            raise out
        return out


def window(run, transient: int, keep: int):
    """Tap samples ``transient + 1 .. transient + keep`` of ``run`` (a ``Run``) as a structured
    array, and the matching sphere states ``(y, v)``."""
    sl = slice(transient + 1, transient + keep + 1)
    if run.k.size < transient + keep + 1:
        raise ValueError(f"run has {run.k.size - 1} taps, the class protocol needs "
                         f"{transient + keep}")
    return run.tap_samples[sl], run.y[sl], run.v[sl]
