"""tapcore sweep STORE [GRID.toml] [options]: run, or resume, a sweep into a Zarr store.

The grid comes from GRID.toml (see tapcore.sweep.grid.parse_toml) and/or the options; an
option overrides the file.  With STORE alone an existing store's own grid is resumed.  The grid
is validated in full before a cluster starts.  Rerunning the same command after an interrupt
computes only what is missing.
"""

from __future__ import annotations

import argparse
import sys

from ..cli import positive_int
from ..models import MODELS
from ..presets import NAMES as PRESET_NAMES


def parser(prog="tapcore sweep") -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=prog, description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("store", help="Zarr store path (created, or resumed if it exists)")
    p.add_argument("grid", nargs="?", help="grid file (TOML)")
    p.add_argument("--model", choices=tuple(MODELS))
    p.add_argument("--axis", action="append", default=[], metavar="NAME=VALUES",
                   help="a parameter axis: name=v1,v2,... or name=start:stop:num (repeatable)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="a fixed ColumnParams value, e.g. N=20 (repeatable)")
    p.add_argument("--option", action="append", default=[], metavar="NAME=VALUE",
                   help="a model option, e.g. gravity=g for the hard ball or integrator=verlet "
                        "for the reduced model (repeatable)")
    p.add_argument("--taps", type=int, help="tap samples kept per point (default 100)")
    p.add_argument("--transient", type=int, help="taps dropped before sampling (default 0)")
    p.add_argument("--preset", help=f"step preset of the stepped models: "
                                    f"{', '.join(PRESET_NAMES)} (default: default)")
    p.add_argument("--batch-size", type=int, help="points per Dask task (default 8)")
    p.add_argument("--no-lyapunov", action="store_true", help="skip the Lyapunov exponent")
    p.add_argument("--lyapunov-method", choices=("benettin", "tangent"),
                   help="the simulated models' exponent: benettin (default), or tangent (the "
                        "DEM's tangent dynamics, with --option integrator=exact)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on an existing Dask cluster (default: a local one)")
    p.add_argument("--workers", type=positive_int,
                   help="local cluster: worker processes (default: cores)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def spec_from_args(args):
    """The ``GridSpec`` the arguments describe, or None to resume the store's own grid."""
    from .grid import GridSpec, parse_axis, parse_setting, parse_toml

    keys = {}
    if args.grid:
        import tomllib
        with open(args.grid, "rb") as fh:
            keys = parse_toml(tomllib.load(fh))
    if args.axis:
        keys["axes"] = dict(parse_axis(a) for a in args.axis)
    if args.set:
        keys["base"] = {**keys.get("base", {}), **dict(parse_setting(s) for s in args.set)}
    if args.option:
        keys["options"] = {**keys.get("options", {}),
                           **dict(parse_setting(s) for s in args.option)}
    for name in ("model", "taps", "transient", "preset", "batch_size", "lyapunov_method"):
        if getattr(args, name) is not None:
            keys[name] = getattr(args, name)
    if args.no_lyapunov:
        keys["lyapunov"] = False
    if not keys:
        return None
    if "model" not in keys or "axes" not in keys:
        raise ValueError("a new grid needs --model and at least one --axis (or a grid file)")
    return GridSpec(**keys)


def main(argv=None, prog="tapcore sweep") -> int:
    args = parser(prog).parse_args(argv)
    try:
        spec = spec_from_args(args)
        from .store import open_or_create
        spec = open_or_create(args.store, spec)  # refuses a mismatched store before any work
    except (ValueError, OSError) as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return 2
    from .run import run_sweep
    try:
        run_sweep(spec, args.store, scheduler=args.scheduler, n_workers=args.workers,
                  progress=not args.no_progress, echo=print)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted; what is stored stays stored: rerun to resume",
              file=sys.stderr)
        return 130
    except OSError as err:  # includes timeouts: an unreachable scheduler
        print(f"{prog}: error: {err}; what is stored stays stored: rerun to resume",
              file=sys.stderr)
        return 1
    return 0
