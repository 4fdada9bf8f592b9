"""``tapcore compile``: every numba kernel compiled into numba's on-disk cache, up front.

Every kernel is jitted with ``cache=True``: it compiles once per machine (and per version of its
source) and later processes load it from the cache in well under a second.  On a fresh machine
the first process pays for all of them, 70-85 s on 2 cores, about half of it the exact DEM
kernel (docs/performance.md, "First compile of the kernels").  Without this command
the explorer's first page pays for what it runs, behind its status line; after it, that page takes
seconds.

``STEPS`` runs each model and analysis once on a small column (N = 3, a short tap), through the
public API, so the kernels compile with the types the real runs use.  numba compiles per type
signature, not per value: a run at N = 20 loads what N = 3 compiled.
``tests/test_precompile.py`` checks, in a fresh cache, that the explorer's models then compile
nothing.
"""

from __future__ import annotations

import argparse
import sys
import time

from . import config
from .params import ColumnParams

#: The small column every step runs (flights, contacts and rests in one short tap).
SMALL = {"N": 3, "tau_r": 0.01, "a_over_d": 1.5}


def _laws(integrator="verlet"):
    """The small column under each contact law the integrator models (the DEM's exact one:
    law A only)."""
    laws = config.CONTACT_LAWS if integrator == "verlet" else ("walton-braun",)
    return [ColumnParams(**SMALL, contact_law=law) for law in laws]


def _dem(integrator):
    from .models import model
    for p in _laws(integrator):
        m = model("dem", p, integrator=integrator)
        m.simulate(1, record=("ybar", "positions"))
        for _ in m.iterate(1):
            pass


def _dem_tangent():
    from .analysis import lyapunov
    for p in _laws("exact"):
        lyapunov("dem", p, n=1, transient=0, method="tangent", k=2)


def _reduced():
    from .models import model
    for p in _laws():
        for closure, integrator in (("paper", "verlet"), ("paper", "exact"), ("column", "exact")):
            model("reduced", p, closure=closure, integrator=integrator).simulate(1)


def _hard_ball():
    from .models import model
    for p in _laws():
        for gravity in ("g/N", "g"):
            model("hard_ball", p, gravity=gravity).simulate(2)


def _impact_map():
    import numpy as np

    from .analysis import lyapunov, orbit_diagram
    from .impact_map import impact_map_lyapunov, impact_map_orbit
    p = ColumnParams(**SMALL)
    gamma, omega_T = np.array([2.0, 5.0]), np.full(2, p.omega_T)
    impact_map_orbit(gamma, p.e_f, omega_T, 4)
    impact_map_lyapunov(gamma, p.e_f, omega_T, 4, transient=0)
    lyapunov("map", p, n=4, transient=0)
    for continuation in (False, True):
        orbit_diagram("map", "gamma", [2.0, 5.0], base=p, transient=2, keep=2,
                      continuation=continuation)


def _classify():
    import numpy as np

    from .analysis import classify
    classify(np.sin(np.arange(64.0)))


#: (what, how): in the order a first explorer page needs them.
STEPS = [
    ("the DEM, velocity Verlet", lambda: _dem("verlet")),
    ("the DEM, exact between events", lambda: _dem("exact")),
    ("the reduced model (its closures and integrators)", _reduced),
    ("the hard ball", _hard_ball),
    ("the impact map", _impact_map),
    ("the period classification", _classify),
    ("the DEM's tangent dynamics (Lyapunov spectra)", _dem_tangent),
]


def precompile(log=print) -> float:
    """Run ``STEPS``, logging each one's wall time; the total wall time (s)."""
    t_all = time.perf_counter()
    for i, (what, step) in enumerate(STEPS, 1):
        t0 = time.perf_counter()
        log(f"[{i}/{len(STEPS)}] {what} ...")
        step()
        log(f"      {time.perf_counter() - t0:.1f} s")
    return time.perf_counter() - t_all


def parser(prog: str) -> argparse.ArgumentParser:
    return argparse.ArgumentParser(
        prog=prog, description="Compile every numba kernel into numba's on-disk cache, so the "
        "first explorer page and the first run of each model do not wait for it.")


def main(argv=None, prog="tapcore compile") -> int:
    parser(prog).parse_args(argv)
    total = precompile(log=lambda m: print(m, flush=True))
    print(f"compiled (or loaded from the cache) in {total:.1f} s", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
