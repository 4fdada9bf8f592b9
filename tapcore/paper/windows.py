"""The impact map's periodic windows over ``f`` at ``a/d = 1``, near the paper's Fig. 5 (claim C5).

Where the map (eq. 13) is periodic, from rest or next to a period-1 orbit, and where a period-1
orbit is stable by its analytic range; the DEM is then run inside the windows nearest Fig. 5.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import measures as ms
from .plan import FIG5, params


@lru_cache(maxsize=4)
def map_windows(s) -> dict:
    """The impact map's periodic windows over f at a/d = 1.

    ``numeric``: eq. 13 with ``gamma`` (gravity g), iterated from rest and from next to every
    period-1 orbit ``v = m omega T`` that the range of gamma admits; a value is in a window when
    some start ends periodic (not at rest).  ``period1``: where a period-1 orbit is stable,
    ``c_m < gamma < sqrt(c_m^2 + 4 (1 + e)^2)`` with ``c_m = m omega T (1 - e)``
    (physics.md), for ``gamma`` and for the reduced model's ``gamma_N``.
    """
    from ..analysis import orbit_diagram
    from ..analysis.common import map_table
    f = np.linspace(*s.map_f[:2], int(s.map_f[2]))
    base = params({"a_over_d": 1.0})
    fig5 = [pt["f"] for pt in FIG5]
    out = {"f": [float(f[0]), float(f[-1]), int(f.size)], "period1": {}}
    g, e, wT = map_table(base, "f", f, "gamma").T
    m_max = int(np.ceil(np.max(g / (wT * (1 - e)))))
    od = orbit_diagram("map", "f", f, base=base, seeds=[None, *range(1, m_max + 1)],
                       gamma_kind="gamma")
    cls = [[_map_period(od, i, j) for j in range(len(od.seed_ids))] for i in range(f.size)]
    rest = [row[0] for row in cls]
    seeded = [next((c for c in row if c.kind == "periodic"), row[0]) for row in cls]
    out["numeric"] = {
        "from rest": _map_windows(f, rest, fig5),
        "from rest or a period-1 orbit": _map_windows(f, seeded, fig5),
        "seeds": f"rest and m = 1..{m_max}"}
    for kind in ("gamma", "gamma_N"):
        g, e, wT = map_table(base, "f", f, kind).T
        c1 = wT * (1 - e)
        m = np.floor(g / c1)
        stable = (m >= 1) & (g < np.sqrt((m * c1) ** 2 + 4 * (1 + e) ** 2))
        kinds = np.where(stable, "periodic", "none")
        out["period1"][kind] = {"windows": ms.windows(f, kinds, m.astype(int),
                                                      want=("periodic",)),
                                "gamma_range": [float(g.min()), float(g.max())]}
    return out


@dataclass(frozen=True)
class _Period:
    kind: str
    period: int


def _map_period(od, i, j) -> _Period:
    """``classify``'s period of the map's iterates ``(theta, v)`` at value ``i``, seed ``j``
    (same tolerance and longest period), without its 0-1 test: a window only needs
    "periodic or not"."""
    from ..analysis.periods import RTOL, _smallest_period
    x = np.stack([od.aux["theta"][i, :, j], od.aux["v"][i, :, j]], axis=1)
    p = _smallest_period(x, RTOL * float(np.max(np.abs(x))), 32)
    if not p:
        return _Period("not periodic", 0)
    return _Period("rest" if od.rest[i, -p:, j].any() else "periodic", p)


def _map_windows(f, classes, fig5):
    kinds = [c.kind for c in classes]
    return {"windows": ms.windows(f, kinds, [c.period for c in classes], want=("periodic",)),
            "at_fig5": {f"{x:g}": kinds[int(np.argmin(abs(f - x)))] for x in fig5}}
