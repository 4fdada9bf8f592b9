"""One tap of the column side by side with LIGGGHTS 3.8.0: speed and trajectories.

    python benchmarks/peer_liggghts.py [--tau-r 0.4] [--every 1000] [--json out.json]

LIGGGHTS (Debian: ``apt-get install -y liggghts``) runs the same column: ``pair_style gran
model edinburgh/stiffness`` with ``fixKc on``, ``overlapExponent 1``, no adhesion and
restitution 1 (no dashpot) is law A with LIGGGHTS' residual-overlap rule (physics.md, "LIGGGHTS
as a peer"); the floor is a mesh moved by ``fix move/mesh ... linear/variable`` with the secant
velocity ``(y0(t_j) - y0(t_{j-1}))/h`` of the half-sine, so that its position is eq. 1 at
every step.  Both run tapcolumn's steps: the pulse and the rest as separate runs of equal steps.

tapcolumn runs the column twice, with ``residual="lower"`` (LIGGGHTS' rule) and the default
``"keep"``.  Prints the loop times and their ratio, then the largest ``|ybar_tapcolumn -
ybar_LIGGGHTS|/d`` per phase of the tap (pulse, flight, the 50 ms after the landing, the
rest), at the samples every ``--every`` steps.  Defaults: N = 20, d = 0.01 m, a/d = 0.5,
f = 15 Hz, tau_r = 0.4 s, one tap at dt = 9.474e-7 s.  Without ``liggghts`` on PATH it runs
tapcolumn only and says how to install LIGGGHTS.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

import numpy as np

from tapcore import ColumnParams
from tapcore.dem import equilibrium, simulate_dem

DT = 9.474e-7
TARGET = 1e-6  # agreement over the tap, in d, with the residual rule matched


def segments(p: ColumnParams, dt: float) -> list[tuple[int, float]]:
    """``(n, h)`` of the pulse and the rest, as tapcolumn steps them."""
    n1 = math.ceil(p.pulse_duration / dt)
    n2 = math.ceil(p.tau_r / dt)
    return [(n1, p.pulse_duration / n1), (n2, p.tau_r / n2)]


def strides(segs, every: int) -> list[int]:
    """tapcolumn's sample strides for ``record_dt = every h_pulse``, per segment."""
    record_dt = every * segs[0][1] * (1 + 1e-12)
    return [max(1, int(record_dt / h)) for _, h in segs]


def _stl(half: float) -> str:
    v = [(-half, -half), (half, -half), (half, half), (-half, half)]
    tris = [(v[0], v[1], v[2]), (v[0], v[2], v[3])]
    out = ["solid floor"]
    for tri in tris:
        out += ["facet normal 0 0 1", "outer loop"]
        out += [f"vertex {x:.6g} {y:.6g} 0" for x, y in tri]
        out += ["endloop", "endfacet"]
    return "\n".join(out + ["endsolid floor", ""])


def deck(p: ColumnParams, segs, steps: list[int], every_step: bool = True) -> str:
    """The LIGGGHTS input: the column at its equilibrium, one pulse, one rest; neighbour lists
    rebuilt every step (``every_step``) or when an atom moved half the skin (the default)."""
    y = [float(v) for v in equilibrium(p)[0]]
    (n1, h1), (n2, h2) = segs
    K1, ratio_p, ratio_f = p.K1, p.K2_pair / p.K1, p.K2_floor / p.K1
    top = float(y[-1] + p.d * (4 + 2 * p.a_over_d) + 0.05 * p.N * p.d)
    half = 2 * p.d

    def pair2(pp, pf):  # per type pair 1-1, 1-2, 2-1, 2-2: spheres, then the floor
        return f"2 {pp!r} {pf!r} {pf!r} {pf!r}"

    lines = [
        "atom_style granular", "atom_modify map array", "boundary f f f", "newton off",
        "communicate single vel yes", "units si",
        f"region domain block {-half!r} {half!r} {-half!r} {half!r} {-p.d!r} {top!r} units box",
        "create_box 2 domain", f"neighbor {0.1 * p.d!r} bin", "neigh_modify delay 0 every 1 check " + ("no" if every_step else "yes"),
        "fix m1 all property/global youngsModulus peratomtype 1e7 1e7",
        "fix m2 all property/global poissonsRatio peratomtype 0.3 0.3",
        f"fix m3 all property/global coefficientRestitution peratomtypepair {pair2(1.0, 1.0)}",
        f"fix m4 all property/global coefficientFriction peratomtypepair {pair2(0.0, 0.0)}",
        f"fix m5 all property/global UnloadingStiffness peratomtypepair {pair2(ratio_p, ratio_f)}",
        f"fix m6 all property/global LoadingStiffness peratomtypepair {pair2(K1, K1)}",
        ("fix m7 all property/global coefficientAdhesionStiffness peratomtypepair "
         f"{pair2(0.0, 0.0)}"),
        "fix m8 all property/global overlapExponent scalar 1.0",
        "fix m9 all property/global adhesionExponent scalar 1.0",
        f"fix m10 all property/global pullOffForce peratomtypepair {pair2(0.0, 0.0)}",
        f"fix m11 all property/global surfaceEnergy peratomtypepair {pair2(0.0, 0.0)}",
        "pair_style gran model edinburgh/stiffness tangential no_history fixKc on",
        "pair_coeff * *",
        f"timestep {h1!r}",
        "fix floor all mesh/surface file floor.stl type 2",
        ("fix wall all wall/gran model edinburgh/stiffness tangential no_history "
         "mesh n_meshes 1 meshes floor fixKc on"),
    ]
    # the column stands inside one triangle of the floor mesh, away from its edges
    x0, y0 = 0.5 * half, -0.5 * half
    lines += [f"create_atoms 1 single {x0!r} {y0!r} {yi!r} units box" for yi in y]
    lines += [
        f"set atom * diameter {p.d!r} density {p.rho!r}",
        f"fix grav all gravity {p.g!r} vector 0 0 -1",
        "fix integr all nve/sphere",
        "variable zero equal 0",
        (f"variable vz equal ({p.a!r}*sin({p.omega!r}*step*{h1!r})"
         f"-{p.a!r}*sin({p.omega!r}*(step-1)*{h1!r}))/{h1!r}"),
        "fix move all move/mesh mesh floor linear/variable v_zero v_zero v_vz",
        "variable zc equal xcm(all,z)",
        "thermo 100000", "thermo_modify lost error",
        'print "S 0 ${zc}" append samples.txt screen no',
        f'fix s1 all print {steps[0]} "S 1 ${{zc}}" append samples.txt screen no',
        f"run {n1}",
        "unfix move", "unfix s1", "reset_timestep 0",
        f"timestep {h2!r}",
        f'fix s2 all print {steps[1]} "S 2 ${{zc}}" append samples.txt screen no',
        f"run {n2}",
    ]
    return "\n".join(lines) + "\n"


def run_liggghts(p: ColumnParams, segs, steps, workdir: str, every_step: bool) -> dict:
    os.makedirs(workdir, exist_ok=True)
    with open(os.path.join(workdir, "floor.stl"), "w") as fh:
        fh.write(_stl(2 * p.d))
    with open(os.path.join(workdir, "in.column"), "w") as fh:
        fh.write(deck(p, segs, steps, every_step))
    t0 = time.perf_counter()
    out = subprocess.run(["liggghts", "-in", "in.column", "-echo", "none", "-log", "log.lammps"],
                         cwd=workdir, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        raise SystemExit(f"liggghts failed ({out.returncode}):\n{out.stdout[-3000:]}\n"
                         f"{out.stderr[-2000:]}")
    loops = [float(x) for x in re.findall(r"Loop time of ([0-9.eE+-]+)", out.stdout)]
    ybar = {0: [], 1: [], 2: []}
    with open(os.path.join(workdir, "samples.txt")) as fh:
        for line in fh:
            if not line.startswith("S "):
                continue
            _, seg, z = line.split()
            ybar[int(seg)].append(float(z))
    return {"loop_s": sum(loops), "process_s": wall, "ybar": ybar}


def run_tapcolumn(p: ColumnParams, segs, steps, residual: str) -> dict:
    """tapcolumn on LIGGGHTS' steps and samples (``segs``, ``steps``)."""
    simulate_dem(p.copy(tau_r=0.001), 1, dt=DT, residual=residual)  # load the kernels
    record_dt = steps[0] * segs[0][1] * (1 + 1e-12)
    res = simulate_dem(p, 1, dt=DT, record=("ybar", "positions"), record_dt=record_dt,
                       residual=residual)
    n1 = segs[0][0]
    per1 = n1 // steps[0] + (1 if n1 % steps[0] else 0)
    ybar, pos, t = res.ybar, res.positions, res.t
    pulse = slice(1, 1 + n1 // steps[0])  # samples at j = k * stride (the pulse's end extra)
    rest = slice(1 + per1, 1 + per1 + segs[1][0] // steps[1])
    return {"wall_s": res.stats["wall_s"], "ybar": {0: [ybar[0]], 1: list(ybar[pulse]),
                                                    2: list(ybar[rest])},
            "t": {1: t[pulse], 2: t[rest]}, "positions": {2: pos[rest]}}


def phases(p: ColumnParams, tc: dict) -> dict:
    """Sample indices of the rest segment: flight (until sphere 1 touches the floor again),
    the 50 ms after that landing, and the rest of the tap."""
    y1 = tc["positions"][2][:, 0]
    t = tc["t"][2]
    touching = np.nonzero(y1 < p.r)[0]
    land = int(touching[0]) if len(touching) else len(t)
    after = int(np.searchsorted(t, t[min(land, len(t) - 1)] + 0.05))
    return {"flight": slice(0, land), "landing (50 ms)": slice(land, after),
            "rest of the tap": slice(after, len(t))}


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--tau-r", type=float, default=0.4)
    ap.add_argument("--every", type=int, default=1000, help="steps between samples")
    ap.add_argument("--json", help="also write the JSON here")
    ap.add_argument("--keep", action="store_true", help="keep LIGGGHTS' work directory")
    args = ap.parse_args(argv)
    p = ColumnParams(N=20, d=0.01, a_over_d=0.5, f=15.0, tau_r=args.tau_r)
    segs = segments(p, DT)
    steps = strides(segs, args.every)
    print(f"column N = {p.N}, d = {p.d} m, a/d = {p.a_over_d}, f = {p.f} Hz, tau_r = {p.tau_r} s;"
          f" pulse {segs[0][0]} steps of {segs[0][1]:.6e} s, rest {segs[1][0]} of "
          f"{segs[1][1]:.6e} s; samples every {steps} steps")
    tc = {rule: run_tapcolumn(p, segs, steps, rule) for rule in ("lower", "keep")}
    # the chaos floor: tapcolumn against itself with K1 one ulp larger (rounding-level change)
    ulp = run_tapcolumn(p.copy(K1=float(np.nextafter(p.K1, 2 * p.K1))), segs, steps, "lower")
    out = {"params": p.values(), "dt": DT, "segments": segs,
           "tapcolumn_wall_s": {k: v["wall_s"] for k, v in tc.items()}}
    if shutil.which("liggghts") is None:
        print("liggghts is not on PATH: install it with `apt-get install -y liggghts` (Debian, "
              "LIGGGHTS 3.8.0) and run this again. tapcolumn alone: "
              + ", ".join(f"{k} {v['wall_s']:.3f} s" for k, v in tc.items()))
        return out
    work = tempfile.mkdtemp(prefix="peer_liggghts_")
    fast = run_liggghts(p, segs, steps, os.path.join(work, "default"), every_step=False)
    lg = run_liggghts(p, segs, steps, os.path.join(work, "every_step"), every_step=True)
    ratio = fast["loop_s"] / tc["lower"]["wall_s"]
    print(f"LIGGGHTS loop {fast['loop_s']:.2f} s with its default neighbour lists "
          f"({lg['loop_s']:.2f} s rebuilding them every step); tapcolumn "
          f"{tc['lower']['wall_s']:.3f} s: {ratio:.0f}x faster")
    tc["lower, LIGGGHTS default lists"] = {"ybar": tc["lower"]["ybar"]}
    ph = phases(p, tc["lower"])
    rows = {}
    print(f"{'phase':<18} {'samples':>8} " + " ".join(f"{k:>24}" for k in tc)
          + f" {'1-ulp floor':>12}")
    for name, sl, seg in [("pulse", slice(None), 1)] + [(k, v, 2) for k, v in ph.items()]:
        ref = np.asarray(lg["ybar"][seg])
        row = {}
        for rule, r in tc.items():
            peer = fast if rule.endswith("default lists") else lg
            ref = np.asarray(peer["ybar"][seg])
            mine = np.asarray(r["ybar"][seg])
            n = min(len(ref), len(mine))
            row[rule] = float(np.max(np.abs(mine[:n][sl] - ref[:n][sl]), initial=0.0) / p.d)
        mine = np.asarray(tc["lower"]["ybar"][seg])
        row["ulp_floor"] = float(np.max(np.abs(np.asarray(ulp["ybar"][seg])[sl] - mine[sl]),
                                        initial=0.0) / p.d)
        count = len(range(*sl.indices(min(len(ref), len(mine)))))
        rows[name] = row
        print(f"{name:<18} {count:>8} " + " ".join(f"{row[k]:>24.2e}" for k in tc)
              + f" {row['ulp_floor']:>12.2e}")
    worst = max(r["lower"] for r in rows.values())
    floor = max(r["ulp_floor"] for r in rows.values())
    print(f"whole tap, residual='lower': {worst:.2e} d (target {TARGET:g} d: "
          f"{'met' if worst <= TARGET else 'MISSED'}); tapcolumn against itself with K1 one ulp "
          f"larger: {floor:.2e} d (below the floor, agreement is limited by rounding, not by "
          f"the model)")
    out.update({"liggghts_loop_s": fast["loop_s"], "liggghts_loop_every_step_s": lg["loop_s"],
                "liggghts_process_s": fast["process_s"],
                "speed_ratio": ratio, "max_dybar_over_d": rows, "workdir": work})
    if not args.keep:
        shutil.rmtree(work, ignore_errors=True)
    print(json.dumps(out, indent=1, default=float))
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=1, default=float)
    return out


if __name__ == "__main__":
    sys.exit(main() and 0)
