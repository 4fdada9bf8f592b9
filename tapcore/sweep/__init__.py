"""Parameter sweeps at scale: a grid of points run on Dask into a resumable Zarr store.

    from tapcore.sweep import GridSpec, run_sweep, open_atlas
    spec = GridSpec("dem", {"a_over_d": [0.25, 0.5, 1.0], "f": [10, 15, 20]}, taps=50,
                    transient=20, preset="default", base={"N": 20})
    run_sweep(spec, "atlas.zarr")          # local cluster; scheduler="tcp://..." for a cluster
    ds = open_atlas("atlas.zarr")          # xarray Dataset over (a_over_d, f, tap)

The modules: ``grid`` (the spec and its validation), ``points`` (one point's work), ``store``
(the Zarr layout, incremental writes, resume), ``run`` (Dask scheduling), ``atlas`` (reading).
"""

from .atlas import open_atlas, point_setup, regime_slice
from .grid import MODELS, PRESETS, GridSpec, parse_axis, parse_setting
from .points import REGIME_CODES, run_batch, run_point
from .run import SweepReport, run_sweep

__all__ = [
           "MODELS",
           "PRESETS",
           "REGIME_CODES",
           "GridSpec",
           "SweepReport",
           "open_atlas",
           "parse_axis",
           "parse_setting",
           "point_setup",
           "regime_slice",
           "run_batch",
           "run_point",
           "run_sweep",
]
