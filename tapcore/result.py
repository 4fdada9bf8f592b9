"""The one result type that every simulated model returns (DEM, reduced model, hard ball)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

#: Poincare samples at the tap starts ``t = kT`` (the map S of eq. 15): ``ybar`` and its velocity.
TAP_DTYPE = np.dtype([("k", np.int64), ("t", np.float64), ("ybar", np.float64), ("w", np.float64)])

#: Floor contacts of sphere 1 (or of the ball) that end: time, phase ``omega (t mod T)`` and
#: take-off velocity ``v`` in m/s (lab frame).
IMPACT_DTYPE = np.dtype([("t", np.float64), ("phase", np.float64), ("v", np.float64)])


@dataclass
class Result:
    """What a run of a simulated model returns.

    ``t``, ``ybar`` and ``positions`` (``n x N``) are ``None`` unless recorded.  ``tap_samples``,
    ``floor_impacts``, ``final_state`` and ``stats`` are always there.  ``ybar`` is the mass
    centre: the DEM's mean centre, the reduced model's ``z``, the hard ball's equivalent.
    """

    model: str
    params: dict
    tap_samples: np.ndarray
    floor_impacts: np.ndarray
    final_state: object
    stats: dict
    t: np.ndarray | None = None
    ybar: np.ndarray | None = None
    positions: np.ndarray | None = None
    extra: dict = field(default_factory=dict)

    @property
    def d(self) -> float:
        return self.params["d"]


def empty_taps() -> np.ndarray:
    return np.zeros(0, dtype=TAP_DTYPE)


def empty_impacts() -> np.ndarray:
    return np.zeros(0, dtype=IMPACT_DTYPE)
