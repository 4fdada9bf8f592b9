"""The sweep's Zarr store: an xarray Dataset over a flat ``point`` axis, one chunk per batch.

Layout (``zarr_format=2``, consolidated metadata)::

    coords   <axis>(point) for each parameter axis, with units;  tap(tap): tap numbers k
    data     two sample variables (point, tap): ybar [d], w [m/s]  (theta [rad], v for the map)
             regime, period, K01, lyapunov, wall_s, cpu_s, stat_<key> (point);  error, integrator
             (point, text)
             completed (point): the batch's data is stored
    attrs    tapcore_version, model, preset, grid (the GridSpec as JSON), params (the base
             ColumnParams values), axes (their order), created, regime flag meanings

Chunks along ``point`` are exactly the batches, so each batch writes its own chunks and a batch
is recorded by writing its data first and its ``completed`` flags last: a sweep killed at any
moment leaves every batch either complete or recomputed on resume.  Only the client writes.
"""

from __future__ import annotations

import datetime
import json
import os

import dask.array as da
import numpy as np
import xarray as xr

from .. import __version__
from ..models import MODELS
from .grid import UNITS, GridSpec, column_params
from .points import ERROR_LEN, INTEGRATOR_LEN, REGIME_CODES, STAT_KEYS, sample_vars

ZARR_FORMAT = 2

_POINT_VARS = {  # name: (dtype, fill, units, description)
    "regime": (np.int8, 0, "1", "period class (flag_meanings)"),
    "period": (np.int16, 0, "1", "period p in taps (0 unless periodic or at rest)"),
    "K01": (np.float64, np.nan, "1", "0-1 test statistic (NaN when periodic)"),
    "lyapunov": (np.float64, np.nan, "1/tap",
                 "largest Lyapunov exponent per tap (NaN: not computed; -inf: locked orbit)"),
    "wall_s": (np.float64, np.nan, "s", "wall time of the point"),
    "cpu_s": (np.float64, np.nan, "s", "CPU time of the point's thread"),
    "error": (f"<U{ERROR_LEN}", "", "", "SimulationError message of a failed point"),
    "integrator": (f"<U{INTEGRATOR_LEN}", "", "",
                   "integrator that ran the point (empty for the map and the hard ball)"),
    "completed": (bool, False, "", "the point's results are stored"),
}


def create_store(path, spec: GridSpec) -> None:
    """Write the store's layout (coords, attrs, empty variables); no data chunks are written."""
    ds = template(spec)
    encoding = {k: {"chunks": (spec.batch_size,) + ds[k].shape[1:]} for k in ds.data_vars}
    ds.to_zarr(path, mode="w-", compute=False, zarr_format=ZARR_FORMAT, consolidated=True,
               encoding=encoding)


def template(spec: GridSpec) -> xr.Dataset:
    """The store's Dataset with lazy (never computed) variables.  One dask chunk each keeps the
    graph small for big grids; the Zarr chunks come from the encoding."""
    n, taps = spec.n_points, spec.taps
    data = {}
    for name, units in sample_vars(spec.model):
        data[name] = (("point", "tap"), da.full((n, taps), np.nan, chunks=-1),
                      {"units": units})
    for name, (dtype, fill, units, doc) in _POINT_VARS.items():
        data[name] = ("point", da.full(n, fill, dtype=dtype, chunks=-1),
                      {"units": units, "long_name": doc})
    for key in STAT_KEYS[spec.model]:
        data[f"stat_{key}"] = ("point", da.full(n, np.nan, chunks=-1),
                               {"long_name": f"model stats[{key!r}]"})
    data["regime"][2].update(flag_values=list(REGIME_CODES),
                             flag_meanings=" ".join(m.replace(" ", "_")
                                                    for m in REGIME_CODES.values()))
    coords = {k: ("point", v, {"units": UNITS[k]}) for k, v in spec.flat_coords().items()}
    coords["tap"] = ("tap", spec.transient + 1 + np.arange(taps), {"long_name": "tap number k"})
    return xr.Dataset(data, coords=coords, attrs=provenance(spec))


def provenance(spec: GridSpec) -> dict:
    return {
        "title": f"tapcore sweep: {spec.model} over {' x '.join(spec.axes)}",
        "tapcore_version": __version__,
        "model": spec.model,
        "preset": spec.preset,
        "grid": spec.to_json(),
        "params": json.dumps(column_params(spec.base, {}).values(), sort_keys=True),
        "axes": json.dumps(list(spec.axes)),
        "created": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "lyapunov_method": _lyapunov_method(spec),
        "integrator": _integrator(spec),
    }


def _integrator(spec: GridSpec) -> str:
    """What integrates the grid's model (its ``integrator`` option, or the step preset)."""
    name = spec.options.get("integrator")
    if spec.model == "dem":
        if name in (None, "auto"):
            return (f"auto (tapcore.dem_choice: the faster of Verlet at preset {spec.preset!r} "
                    "and the exact integrator, per point: the variable `integrator`)")
        return name if name == "exact" else f"verlet at preset {spec.preset!r}"
    if spec.model == "reduced":
        return name or "the reduced model's default"
    return "event-driven" if MODELS[spec.model].simulated else "the map's iteration"


def _lyapunov_method(spec: GridSpec) -> str:
    if not spec.lyapunov:
        return "not computed (lyapunov = false)"
    if not MODELS[spec.model].simulated:
        return "both exponents by QR of Jacobian products; stored: the largest, per iterate"
    if spec.lyapunov_method == "tangent":
        return ("largest, per tap: tangent dynamics of the exact integrator "
                "(tapcore.analysis.lyapunov.tangent, no separation) over `taps` taps continuing "
                "the sampled run")
    return ("largest, per tap: Benettin (tapcore.analysis.lyapunov.benettin) of the grid's model "
            "(its options and preset) over `taps` taps continuing the sampled run")


def open_or_create(path, spec: GridSpec | None) -> GridSpec:
    """Open ``path`` to resume, or create it for ``spec``; the grid the sweep will run.

    Resuming needs the same grid (``spec=None`` takes the stored one) and the same tapcore
    version; anything else raises ``ValueError`` before any work is scheduled.
    """
    if not os.path.exists(path):
        if spec is None:
            raise ValueError(f"store {path} does not exist; give a grid to start a sweep")
        create_store(path, spec)
        return spec
    attrs = xr.open_zarr(path, consolidated=True, chunks=None).attrs
    if "grid" not in attrs:
        raise ValueError(f"{path} exists but is not a tapcore sweep store")
    stored = GridSpec.from_json(attrs["grid"])
    if spec is not None and spec != stored:
        diff = [k for k in spec.to_dict() if spec.to_dict()[k] != stored.to_dict()[k]]
        raise ValueError(f"store {path} holds a different grid (differs in {diff}); "
                         f"resume with the same grid, or use a new store")
    if attrs["tapcore_version"] != __version__:
        raise ValueError(f"store {path} was written by tapcore {attrs['tapcore_version']}, "
                         f"this is {__version__}: start a new store")
    return stored


def completed_mask(path) -> np.ndarray:
    return xr.open_zarr(path, consolidated=True, chunks=None)["completed"].values


def pending_batches(path, spec: GridSpec) -> list[int]:
    """Batches with any point not yet stored."""
    done = completed_mask(path)
    return [b for b in range(spec.n_batches) if not done[spec.batch_slice(b)].all()]


def write_batch(path, spec: GridSpec, b: int, arrays: dict) -> None:
    """Store batch ``b``'s arrays, then mark its points completed (in that order)."""
    region = {"point": spec.batch_slice(b)}
    data = {k: (("point", "tap") if v.ndim == 2 else ("point",), v) for k, v in arrays.items()}
    xr.Dataset(data).to_zarr(path, region=region, mode="r+")
    n = region["point"].stop - region["point"].start
    xr.Dataset({"completed": ("point", np.ones(n, bool))}).to_zarr(path, region=region,
                                                                   mode="r+")
