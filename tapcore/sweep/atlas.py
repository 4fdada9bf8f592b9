"""Reading a sweep store back: the grid as an N-d Dataset, regime-map slices, one point's setup.

This is what the app's Atlas scene calls: ``open_atlas(store)`` for the Dataset,
``regime_slice(ds, x, y, **fixed)`` for the arrays of one regime map, and ``point_setup(ds,
**coords)`` to load a clicked cell into the explorer.
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from .grid import GridSpec, column_params
from .points import REGIME_CODES


def open_atlas(store) -> xr.Dataset:
    """The store as a Dataset with one dimension per parameter axis (and ``tap``).

    Points not yet computed read as NaN / ``regime = 0`` ("not computed") and have
    ``completed = False``.  The arrays are numpy, not dask: reading never goes through a Dask
    scheduler (with a ``distributed.Client`` open, dask would send the reads to its workers,
    which need not see this store).
    """
    ds = xr.open_zarr(store, consolidated=True, chunks=None)
    axes = json.loads(ds.attrs["axes"])
    if len(axes) == 1:  # one axis: a plain index, nothing to unstack
        grid = ds.swap_dims(point=axes[0]).drop_vars("point", errors="ignore")
    else:
        grid = ds.set_index(point=axes).unstack("point")
    return grid.transpose(*axes, "tap")


def regime_slice(ds: xr.Dataset, x: str, y: str, **fixed) -> dict:
    """Arrays for a regime map over axes ``x`` and ``y``, the other axes fixed at ``fixed``.

    Each other axis is taken at its grid value nearest the given one (slider values need not
    be exact), or at its first value if not given.  Returns
    ``x``, ``y`` (the axis values), and ``regime``, ``period``, ``lyapunov``, ``completed`` of
    shape ``(len(y), len(x))``, plus ``regime_codes`` (code -> meaning) and ``fixed`` (what was
    used for the other axes).
    """
    axes = json.loads(ds.attrs["axes"])
    for name in (x, y, *fixed):
        if name not in axes:
            raise ValueError(f"{name!r} is not an axis of this atlas; axes: {axes}")
    if x == y:
        raise ValueError(f"x and y are both {x!r}; choose two different axes")
    wanted = {a: fixed.get(a, ds[a].values[0]) for a in axes if a not in (x, y)}
    sub = ds.sel(wanted, method="nearest").transpose(y, x, ...)
    others = {a: sub[a].item() for a in wanted}  # the grid values actually used
    out = {"x": ds[x].values, "y": ds[y].values, "fixed": others, "regime_codes": REGIME_CODES}
    for name in ("regime", "period", "lyapunov", "completed"):
        out[name] = np.asarray(sub[name].values)
    return out


def point_setup(ds: xr.Dataset, **coords) -> dict:
    """What the explorer needs to rerun one cell: model, ``ColumnParams``, options, preset.

    ``coords`` gives a value for every axis (the nearest grid value is used).  ``gamma`` (a map
    axis) is returned apart, since it is not a ``ColumnParams`` value.
    """
    spec = GridSpec.from_json(ds.attrs["grid"])
    missing = set(spec.axes) - set(coords)
    if missing:
        raise ValueError(f"point_setup needs a value for every axis; missing {sorted(missing)}")
    picked = {a: ds[a].sel({a: coords[a]}, method="nearest").item() for a in spec.axes}
    return {"model": spec.model, "params": column_params(spec.base, picked),
            "gamma": picked.get("gamma"), "options": dict(spec.options),
            "preset": spec.preset, "taps": spec.taps, "transient": spec.transient}
