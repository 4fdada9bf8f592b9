"""The impact map's orbits as the explorer draws them (eqs. 13-14, no Panel): a walk from any
start that keeps each impact's time in taps, the period-1 branch followed by continuation, and
the map's next impact from each floor impact of a simulated model.

The period-1 orbit ``v = omega T`` (``m = 1``, docs/physics.md, "Impact map") is stable for
``c_1 < gamma < gamma_PD = sqrt(c_1^2 + 4 (1 + e)^2)``, ``c_1 = omega T (1 - e)``.  From rest
the map never reaches it: it locks onto relaunch cycles.  So the branch starts next to the orbit
in the middle of that range, where such a start converges, and is followed in small steps of the
parameter, each from the last state of the one before.  It ends at the first value whose kept
iterates come to rest or ride the floor (a relaunch): from there on its state is one of the
relaunch cycles that the physical start shows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tapcore import analysis
from tapcore.analysis.common import map_table
from tapcore.impact_map import RELAUNCH_TAP_END, RELAUNCH_TAP_START, map_step

#: Iterates per value along the branch: dropped, then kept (the diagram's and the panel's).
TRANSIENT, KEEP = 1000, 200
#: The branch's step along its path, as a fraction of the parameter at its start; at most
#: ``MAX_PATH`` values between the start and the farthest value asked for.
STEP, MAX_PATH = 0.004, 3000
#: Values per continued block: the walk stops at the first block past the branch's end.
BLOCK = 100
#: Where a step loses the branch it is retried in ``SUBSTEPS`` steps, ``REFINE`` times deeper.
SUBSTEPS, REFINE = 8, 3
#: Two kept iterates closer than this (relative to the largest) are one point of the orbit.
DISTINCT = 1e-7
#: The walks stop after this many iterates, however short their taps.
MAX_WALK = 20000


def thresholds(e: float, omega_T: float) -> tuple[float, float]:
    """``(c_1, gamma_PD)``: where the period-1 orbit is born and where it doubles."""
    c1 = omega_T * (1.0 - e)
    return c1, math.sqrt(c1 * c1 + 4.0 * (1.0 + e) ** 2)


# -- walks ----------------------------------------------------------------------------------------
@dataclass
class Walk:
    """Iterates ``(theta, v)`` with their kind (0 ordinary, 1 and 2 the relaunches) and the time
    of each impact in taps since the start (``tap``: a float, its integer part the tap)."""

    theta: np.ndarray
    v: np.ndarray
    kind: np.ndarray
    tap: np.ndarray

    def tail(self, n: int) -> Walk:
        return Walk(self.theta[-n:], self.v[-n:], self.kind[-n:], self.tap[-n:])

    def cycle_taps(self, period: int) -> float | None:
        """The taps one period of ``period`` iterates spans, at the walk's end."""
        if period <= 0 or self.tap.size <= period:
            return None
        return float(self.tap[-1] - self.tap[-1 - period])


def walk(gamma, e, omega_T, *, n=MAX_WALK, taps=None, start=None) -> Walk:
    """The map from ``start`` (``None``: the relaunch from rest at a tap start, ``(0, gamma)``,
    which is the first point), ``n`` iterates or until ``taps`` taps have passed."""
    theta, v = (0.0, float(gamma)) if start is None else (float(start[0]), float(start[1]))
    total = 0.0  # the phase since the start of the current impact
    out = [(theta, v, RELAUNCH_TAP_START, 0.0)] if start is None else []
    end = math.inf if taps is None else taps * omega_T
    for _ in range(min(n, MAX_WALK)):
        nxt, v_next, kind = map_step(theta, v, gamma, e, omega_T)
        if kind == RELAUNCH_TAP_START:  # it rested within this tap
            total = (math.floor(total / omega_T) + 1.0) * omega_T
        elif kind == RELAUNCH_TAP_END:  # it rode the floor to the end of the impact's pulse
            total = math.floor((total + v) / omega_T) * omega_T + math.pi
        else:
            total += v
        if total >= end:
            break
        theta, v = nxt, v_next
        out.append((theta, v, kind, total / omega_T))
    a = np.array(out, dtype=float).reshape(-1, 4)
    return Walk(a[:, 0], a[:, 1], a[:, 2].astype(int), a[:, 3])


def one_step(theta, v, gamma, e, omega_T):
    """The map's next impact ``(theta', v')`` from each impact ``(theta[k], v[k])``."""
    out = [map_step(float(t), float(w), gamma, e, omega_T)[:2] for t, w in zip(theta, v)]
    a = np.array(out, dtype=float).reshape(-1, 2)
    return a[:, 0], a[:, 1]


def distinct(v) -> np.ndarray:
    """The distinct values among ``v`` (to ``DISTINCT`` of the largest): the points drawn."""
    v = np.asarray(v, dtype=float)
    if v.size == 0:
        return v
    tol = DISTINCT * max(float(np.max(np.abs(v))), 1e-300)
    s = np.sort(v)
    return s[np.concatenate([[True], np.diff(s) > tol])]


# -- the branch -----------------------------------------------------------------------------------
def rest_ends(ends: dict, name: str) -> str:
    """Where a branch's orbit comes to rest (``Branch.ends``), in words: "below NAME = x and
    above NAME = y", the sides it held on left out ("" if both)."""
    return " and ".join(f"{side} {name} = {ends[side]:.4g}" for side in ("below", "above")
                        if ends.get(side) is not None)


@dataclass
class Branch:
    """The period-1 branch along ``param``: its kept iterates at the values it reached.

    ``start`` is where it was started (``None``: no period-1 orbit along this axis); ``ends``
    the first values, above and below the start, where it had come to rest (``None``: it held to
    the farthest value asked for on that side); ``last`` its final state ``(theta, v)`` at the
    last value reached.
    """

    param: str
    start: float | None
    x: list = field(default_factory=list)
    theta: list = field(default_factory=list)
    v: list = field(default_factory=list)
    ends: dict = field(default_factory=lambda: {"above": None, "below": None})
    last: tuple | None = None

    def periods(self) -> list[int]:
        """Distinct points per value (the period of a periodic orbit, > 64 for none)."""
        return [int(distinct(v).size) for v in self.v]

    def doublings(self) -> list[tuple[int, float]]:
        """``(period, first value)`` of the periods 1, 2, 4, ... in turn along the values reached
        upwards (a coexisting orbit of another period met on the way is not a doubling)."""
        out, want = [], 1
        for x, p in sorted(zip(self.x, self.periods())):
            if p == want:
                out.append((p, x))
                want *= 2
        return out


def branch_start(base, param: str, gamma_kind: str) -> float | None:
    """The value of ``param`` at the middle of the period-1 orbit's stable range (``None``: the
    range is not crossed along ``param``)."""
    def excess(x):
        gamma, e, omega_T = map_table(base, param, [x], gamma_kind)[0]
        c1, pd = thresholds(e, omega_T)
        return gamma - 0.5 * (c1 + pd)

    if param == "gamma":
        return -excess(0.0)
    if param == "a_over_d":  # gamma is linear in a (eq. 13), omega T does not depend on it
        per_unit = map_table(base, param, [1.0], gamma_kind)[0, 0]
        return -excess(0.0) / per_unit if per_unit > 0 else None
    lo, hi = 0.05, 500.0  # f: gamma grows as f^2, the range's middle about as f
    if not (excess(lo) < 0 < excess(hi)):
        return None
    for _ in range(60):
        mid = math.sqrt(lo * hi)
        lo, hi = (mid, hi) if excess(mid) < 0 else (lo, mid)
    return hi


def follow(base, param: str, gamma_kind: str, targets, keep=KEEP) -> Branch:
    """The branch at the values ``targets`` of ``param``, followed from ``branch_start`` up
    through the targets above it and down through those below (see the module docstring)."""
    x0 = branch_start(base, param, gamma_kind)
    out = Branch(param, x0)
    targets = np.unique(np.asarray(targets, dtype=float))
    if x0 is None or targets.size == 0:
        return out
    for name, side in (("above", targets[targets >= x0]), ("below", targets[targets < x0][::-1])):
        if side.size:
            out.ends[name] = _follow_side(out, base, gamma_kind, x0, side, keep)
    return out


def _path(x0: float, side: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Values from ``x0`` to the farthest of ``side`` in steps of at most ``STEP x0`` (or the
    span over ``MAX_PATH``), with ``side`` merged in; and which of them are targets."""
    far = float(side[-1])
    span = abs(far - x0)
    n = int(min(MAX_PATH, math.ceil(span / (STEP * abs(x0))) if x0 else MAX_PATH)) + 1
    grid = np.linspace(x0, far, max(n, 2))
    path = np.concatenate([grid, side])
    order = np.argsort(path, kind="stable")
    path, target = path[order], np.r_[np.zeros(grid.size, bool), np.ones(side.size, bool)][order]
    if far < x0:
        path, target = path[::-1], target[::-1]
    return path, target


def _follow_side(out: Branch, base, gamma_kind, x0, side, keep) -> float | None:
    """Follow the branch from ``x0`` through ``side`` into ``out``; where it ended, or ``None``."""
    path, target = _path(x0, side)
    state, x_prev, i = 1, None, 0  # state 1: next to the period-1 point v = omega T
    while i < path.size:
        xs = path[i:i + BLOCK]
        theta, v, rest = _run(out.param, base, gamma_kind, xs, state, keep)
        lost = int(np.argmax(rest.any(axis=1))) if rest.any() else xs.size
        for j in range(lost):
            if target[i + j]:
                out.x.append(float(xs[j]))
                out.theta.append(theta[j])
                out.v.append(v[j])
        if lost:
            state, x_prev = (float(theta[lost - 1, -1]), float(v[lost - 1, -1])), xs[lost - 1]
            out.last = state
        i += lost
        if lost == xs.size:
            continue
        found = None if x_prev is None else _refine(out.param, base, gamma_kind, state,
                                                    x_prev, path[i], keep, REFINE)
        if found is None:  # lost at the finest step too: the branch ends here
            return float(path[i])
        theta1, v1 = found
        if target[i]:
            out.x.append(float(path[i]))
            out.theta.append(theta1)
            out.v.append(v1)
        state, x_prev = (float(theta1[-1]), float(v1[-1])), path[i]
        out.last = state
        i += 1
    return None


def _run(param, base, gamma_kind, xs, state, keep):
    """The map continued over ``xs`` from ``state``: kept ``theta``, ``v``, rest flags."""
    if not isinstance(state, int):  # along f the phase's period omega T changes
        state = (state[0] % map_table(base, param, xs[:1], gamma_kind)[0, 2], state[1])
    od = analysis.orbit_diagram("map", param, xs, base=base, seeds=[state],
                                transient=TRANSIENT, keep=keep, continuation=True,
                                gamma_kind=gamma_kind)
    return od.aux["theta"][:, :, 0], od.aux["v"][:, :, 0], od.rest[:, :, 0]


def _refine(param, base, gamma_kind, state, x_from, x_to, keep, depth):
    """The kept iterates at ``x_to`` reached from ``state`` at ``x_from`` in ``SUBSTEPS``
    smaller steps, each refined again where it is lost, ``depth`` times (``None``: lost).
    Near the branch's end its basin narrows: a step that lands outside it is not its end."""
    xs = np.linspace(x_from, x_to, SUBSTEPS + 1)[1:]
    theta, v, rest = _run(param, base, gamma_kind, xs, state, keep)
    if not rest.any():
        return theta[-1], v[-1]
    if depth == 0:
        return None
    j = int(np.argmax(rest.any(axis=1)))
    if j:
        state, x_from = (float(theta[j - 1, -1]), float(v[j - 1, -1])), xs[j - 1]
    mid = _refine(param, base, gamma_kind, state, x_from, xs[j], keep, depth - 1)
    if mid is None:
        return None
    if j == xs.size - 1:
        return mid
    state = (float(mid[0][-1]), float(mid[1][-1]))
    return _refine(param, base, gamma_kind, state, xs[j], x_to, keep, depth)
