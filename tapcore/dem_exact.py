"""The step-free DEM: the column integrated exactly between contact events (law A).

``simulate_dem_exact(params, taps)`` runs ``tapcore.dem_exact_kernel``: closed forms between
located events, no time step.  It returns the Verlet DEM's ``Result`` (model ``"dem"``) with the
same conventions, and a ``DEMState`` that either integrator continues.  Records are on
``ceil(L/record_dt)`` equal intervals of each segment (pulse, rest), as the exact reduced model's.

What it does not do, with a ``ValueError`` before any work or a ``SimulationError`` naming the
contact and the time:

- law B (bilinear): its force jumps at every turning point and a contact can stick (Filippov
  sliding), a constrained motion this integrator does not model;
- the penalty region (``PENALTY_ONSET`` of the centre distance): no closed form; a start state
  already in it is refused, one that reaches it stops;
- a pulse resonant with a mode of a cluster on the floor (``|w^2 - omega^2| <= 1e-9 w^2``);
- more than ``MAX_EVENTS_PER_SEGMENT`` events in a pulse or a rest window (an event storm).

``ExactTrajectory`` stops a run at any instant of a tap and lets its state be changed there
(Benettin's renormalisation within a tap, ``tapcore.analysis.lyapunov``), and propagates
tangent vectors along it (see ``tapcore.dem_exact_kernel``).
"""

from __future__ import annotations

import itertools
import math
import time
from functools import partial

import numpy as np

from . import config
from . import dem_exact_kernel as K
from .dem_column import DEMState, dem_column, make_state
from .dem_kernel import static_accelerations
from .driver import check_state, energy_stats, floor_impacts, iterate, simulate, tap_samples
from .driver import result as driver_result
from .errors import SimulationError
from .floor import tap_segments
from .params import ColumnParams
from .result import Result

IMPACT_BUFFER = 1024

#: Memory for the decomposition cache (bytes): ~2000 patterns at N = 20, fewer for long columns.
CACHE_BYTES = 64e6

__all__ = ["ExactColumn", "ExactTrajectory", "check_exact", "iter_dem_exact", "simulate_dem_exact",
           "tap_start_states"]


def check_exact(params: ColumnParams, state=None) -> None:
    """``ValueError`` for what the exact integrator does not model (module docstring)."""
    if params.contact_law != "walton-braun":
        raise ValueError(
            "integrator = 'exact' models contact law A (walton-braun) only: law B's force jumps "
            "at each turning point and its contacts stick (Filippov sliding) near rest; use "
            "integrator = 'verlet' for contact_law = 'bilinear'")
    N, w = params.N, params.m * params.g
    floor_static = N * w / params.K1
    onset = config.PENALTY_ONSET if params.penalty else 1.0
    if floor_static >= onset * params.r:
        raise ValueError(
            f"integrator = 'exact': the resting floor overlap N m g/K1 = {floor_static:.3g} m "
            f"is beyond the penalty onset {onset} r = {onset * params.r:.3g} m, which has no "
            f"closed form; raise K1 (now {params.K1:g} N/m) or use integrator = 'verlet'")
    if state is not None:
        ov = np.concatenate(([params.r - state.y[0]], params.d - np.diff(state.y)))
        lim = np.concatenate(([onset * params.r], np.full(N - 1, onset * params.d)))
        bad = np.nonzero(ov >= lim)[0]
        if bad.size:
            c = int(bad[0])
            raise ValueError(f"integrator = 'exact': the start state's overlap at "
                             f"{_where(c)} is beyond the penalty onset; use integrator = "
                             f"'verlet'")


def _where(c: int) -> str:
    return "the floor contact of sphere 1" if c == 0 else f"the contact of spheres {c} and {c + 1}"


def _consts(p: ColumnParams) -> np.ndarray:
    cst = np.zeros(K.N_CONST)
    onset = config.PENALTY_ONSET if p.penalty else 1.0
    cst[[K.C_M, K.C_G, K.C_K1, K.C_K2F, K.C_K2P]] = p.m, p.g, p.K1, p.K2_floor, p.K2_pair
    cst[[K.C_A, K.C_OM, K.C_XLIMF, K.C_XLIMP]] = p.a, p.omega, onset * p.r, onset * p.d
    cst[[K.C_R, K.C_D, K.C_HALF]] = p.r, p.d, 0.5 * p.pulse_duration
    cst[K.C_VTOL] = 1e-10 * math.sqrt(p.g * p.d)  # velocities of positions known to 1e-17 m
    return cst


class ExactColumn:
    """The kernel's arrays for one column of ``N`` spheres and ``ncol - 1`` tangent vectors."""

    #: Events allowed in one segment (pulse or rest) before the run stops as an event storm.
    max_events = K.MAX_EVENTS_PER_SEGMENT

    def __init__(self, params: ColumnParams, ncol: int = 1):
        N = params.N
        self.params, self.N, self.ncol = params, N, ncol
        self.cst = _consts(params)
        S = int(min(4096, max(16, 2 ** int(math.log2(CACHE_BYTES / (8.0 * (N * N + 3 * N)))))))
        f8, i8 = np.float64, np.int64
        self.ST = (np.zeros(N, i8), np.zeros(N), np.zeros(N), np.zeros((N, ncol)))
        self.CL = (np.zeros(N, i8), np.zeros(N, i8), np.zeros(N, i8), np.zeros(N),
                   np.zeros(N, i8), np.zeros((N, N)), np.zeros((N, N, ncol)),
                   np.zeros((N, N, ncol)), np.zeros((N, N)), np.zeros((N, ncol)),
                   np.zeros((N, ncol)), np.zeros((N, N)), np.zeros((N, ncol)), np.zeros(N))
        self.CA = (np.full((S, N + 2), -1, i8), np.zeros((S, N)), np.zeros((S, N, N)),
                   np.zeros((S, N)), np.zeros((S, N)), np.zeros(S, i8))
        self.EV = (np.full(N, np.inf), np.full(N, K.IDLE, i8), np.zeros(N, i8),
                   np.zeros((4, 3), i8), np.zeros(N))
        T = 2 * N + 2
        self.LS = (np.zeros((N, 3)), np.zeros((N, T)), np.zeros((N, T)), np.zeros((N, T)),
                   np.zeros((N, 3)), np.zeros((N, T)), np.zeros((N, T)), np.zeros((N, 2), i8),
                   np.zeros((N, 6)), np.zeros((N, T)), np.zeros((N, T)))
        L = 2 * N + 2
        self.WK = (np.zeros(3), np.zeros(L), np.zeros(L), np.zeros(L), np.zeros(3), np.zeros(L),
                   np.zeros(N), np.zeros(N), np.zeros((N, N)), np.zeros(N), np.zeros(N),
                   np.zeros(N), np.zeros(N), np.zeros(4), np.zeros(L), np.zeros((N, ncol), f8),
                   np.zeros((N, ncol), f8), np.zeros(K.roots.MAX_ORDER + 1), np.zeros(2))
        self.acc = np.zeros(K.N_ACC)
        self.err = np.zeros(4)
        self.imp = np.empty((IMPACT_BUFFER, 3))
        self.lattice = params.r + params.d * np.arange(N)

    def segments(self):
        """``(pulse, u0, u1)`` of one tap: the pulse, then the rest (if ``tau_r > 0``)."""
        return [(pulse, u0, u1) for pulse, u0, u1, _ in tap_segments(self.params)]

    def run_segment(self, pulse, u0, u1, t_base, xi, vel, rec_u, rec_y, rec_pos, impacts,
                    cancel=None):
        """Integrate one segment in place (``xi``, ``vel``: ``N x ncol``)."""
        ST, CL, CA, EV, cst, WK, acc, err = (self.ST, self.CL, self.CA, self.EV, self.cst,
                                             self.WK, self.acc, self.err)
        EV[2][:] = 0
        if not (np.isfinite(xi).all() and np.isfinite(vel).all()):
            raise SimulationError(f"dem (exact): NaN or inf in the state at t = "
                                  f"{t_base + u0:.9g} s; check the parameters and the start "
                                  f"state")
        st = K.start_segment(pulse, u0, u1, xi, vel, ST, CL, CA, EV, self.LS, cst, WK, acc, err)
        if st != K.ST_DONE:
            raise SimulationError(self.message(int(err[0]), int(err[1]), t_base + err[2], err[3]))
        jr, nimp, seg_events = 0, 0, 0
        while True:
            st, jr, nimp, seg_events = K.run_events(
                pulse, u1, t_base, ST, CL, CA, EV, self.LS, cst, WK, acc, rec_u, rec_y, rec_pos,
                jr, self.imp, nimp, err, seg_events, K.CHUNK_EVENTS, self.max_events)
            if nimp and st in (K.ST_DONE, K.ST_CHUNK, K.ST_FULL):
                impacts.append(self.imp[:nimp].copy())
                nimp = 0
            if st == K.ST_DONE:
                break
            if st not in (K.ST_CHUNK, K.ST_FULL):
                raise SimulationError(self.message(st, int(err[1]), t_base + err[2], err[3]))
            if cancel is not None:
                cancel()
        K.finish_segment(pulse, u1, xi, vel, ST, CL, cst, WK, acc, rec_u, rec_y, rec_pos, jr)
        if rec_u.shape[0] and rec_u[-1] == u1:
            # the sample at the segment's end is the state there, as the tap sample reads it
            rec_y[-1] = np.mean(self.lattice + xi[:, 0])
            if rec_pos.shape[0]:
                rec_pos[-1] = self.lattice + xi[:, 0]
        if not (np.isfinite(xi).all() and np.isfinite(vel).all()):
            raise SimulationError(f"dem (exact): NaN or inf in the state by t = "
                                  f"{t_base + u1:.9g} s; check the parameters and the start "
                                  f"state")
        return seg_events

    def message(self, status, contact, t, detail) -> str:
        where = _where(contact)
        if status == K.ST_LIMIT:
            if self.params.penalty:
                return (f"dem (exact): at t = {t:.9g} s the overlap at {where} reached the "
                        f"penalty onset {config.PENALTY_ONSET} of the centre distance, which the "
                        f"exact integrator does not model; use integrator = 'verlet'")
            return (f"dem (exact): at t = {t:.9g} s a sphere passed through {where} (overlap "
                    f"reached the centre distance) with the penalty off")
        if status == K.ST_STORM:
            return (f"dem (exact): event storm: more than {self.max_events} events in one "
                    f"segment by t = {t:.9g} s, {int(detail)} of them at {where}")
        if status == K.ST_STALLED:
            return (f"dem (exact): the event search at {where} gave up at t = {t:.9g} s "
                    f"(more than {K.roots.MAX_EVALS} evaluations)")
        if status == K.ST_RESONANT:
            return (f"dem (exact): at t = {t:.9g} s a mode of the spheres on the floor "
                    f"resonates with the pulse (omega = {self.params.omega:.6g} rad/s): the "
                    f"closed form is singular; change f or K1 slightly, or use 'verlet'")
        return f"dem (exact): the modes of a cluster did not converge at t = {t:.9g} s"

    def energy(self, xi, vel, t=0.0, pulse=False):
        return float(K.energy(xi, vel, self.ST[1], pulse, t, self.cst))


def _grid(u0, u1, record_dt):
    return np.linspace(u0, u1, max(1, math.ceil((u1 - u0) / record_dt)) + 1)[1:]


def _start(params: ColumnParams, state) -> DEMState:
    """The state a run advances: the rest state, or a checked copy of ``state`` (a ``"dem"``
    state of either integrator)."""
    column = dem_column(params)
    if state is None:
        state = make_state(column, *column.start)
    else:
        state = check_state(state, DEMState, "dem", "a 'dem' result")
        if state.y.shape != (params.N,):
            raise ValueError(f"state has {state.y.shape[0]} spheres, the model {params.N}")
        if state.params != params.values():
            state.params, state.t = params.values(), state.k * params.T
    check_exact(params, state)
    return state


def _run(params: ColumnParams, taps: int, record: tuple, record_dt: float, state: DEMState,
         fresh: bool) -> Result:
    """Integrate ``taps`` whole taps, advancing ``state`` in place (the driver's ``run``)."""
    wall0 = time.perf_counter()
    col = ExactColumn(params)
    N, p = params.N, params
    xi = (state.y - col.lattice).reshape(N, 1).copy()
    vel = state.v.reshape(N, 1).copy()
    col.ST[1][:] = state.a_max
    E0 = col.energy(xi, vel)
    acc = col.acc
    acc[K.A_DISS], acc[K.A_WORK] = state.dissipated, state.floor_work
    D0, W0 = state.dissipated, state.floor_work
    segs = col.segments()
    grids = [_grid(u0, u1, record_dt) if record else np.empty(0) for _, u0, u1 in segs]
    want_pos = "positions" in record
    rows = [(state.k, state.t, float(np.mean(state.y)), float(np.mean(state.v)))] if fresh \
        else []
    rec_t, rec_y, rec_p = [], [], []
    if fresh and record:
        rec_t.append(np.array([state.t]))
        rec_y.append(np.array([np.mean(state.y)]))
        rec_p.append(state.y[None, :].copy())
    impacts, per_tap = [], []
    empty = np.empty(0)
    for n in range(taps):
        t_base = (state.k + n) * p.T
        events = 0
        for (pulse, u0, u1), grid in zip(segs, grids):
            g = grid if record else empty
            ry = np.empty(g.shape[0])
            rp = np.empty((g.shape[0] if want_pos else 0, N))
            events += col.run_segment(pulse, u0, u1, t_base, xi, vel, g, ry, rp, impacts)
            if record:
                rec_t.append(t_base + grid)
                rec_y.append(ry)
                rec_p.append(rp)
        per_tap.append(events)
        # the state handed over at a tap start is y = lattice + xi: a run that goes on takes
        # the same round trip, so that it equals its continuation bit for bit
        xi[:, 0] = (col.lattice + xi[:, 0]) - col.lattice
        k = state.k + n + 1
        rows.append((k, k * p.T, float(np.mean(col.lattice + xi[:, 0])),
                     float(np.mean(vel[:, 0]))))
    _finish_state(col, state, xi, vel, taps)
    D, W = float(acc[K.A_DISS] - D0), float(acc[K.A_WORK] - W0)
    residual = col.energy(xi, vel) - E0 + D - W
    k, t, ybar, w = zip(*rows) if rows else ((), (), (), ())
    events = int(acc[K.A_EVENTS])
    stats = {
        "steps": events, "events": events, "events_per_tap": per_tap,
        "checks": int(acc[K.A_CHECKS]), "searches": int(col.WK[18][0]),
        "search_evaluations": int(col.WK[18][1]), "cache_hits": int(acc[K.A_HITS]),
        "cache_misses": int(acc[K.A_MISSES]), "event_kinds": _kinds(col.EV[3]),
        "wall_s": time.perf_counter() - wall0, "dt": None, "integrator": "exact",
        "max_overlap": float(acc[K.A_MAXA]) / p.d,
        **energy_stats(residual, D, W, float(acc[K.A_WORK_ABS]), N * p.m * p.g * p.d),
    }
    cat = np.concatenate
    return driver_result("dem", p, tap_samples(k, t, np.array(ybar), np.array(w)),
                         floor_impacts(impacts), state, stats, record,
                         t=cat(rec_t) if rec_t else None, ybar=cat(rec_y) if rec_y else None,
                         positions=cat(rec_p) if rec_p else None,
                         extra={"integrator": "exact"})


def _finish_state(col, state, xi, vel, taps) -> None:
    """``state`` advanced by ``taps`` taps to the kernel's column ``xi``, ``vel``."""
    p = col.params
    state.k += taps
    state.t = state.k * p.T
    state.y = col.lattice + xi[:, 0]
    state.v = vel[:, 0].copy()
    state.a_max = col.ST[1].copy()
    state.acc = np.empty(p.N)
    state.f_floor = float(static_accelerations(state.y, state.a_max, 0.0,
                                               dem_column(p).kernel, state.acc))
    state.dissipated, state.floor_work = float(col.acc[K.A_DISS]), float(col.acc[K.A_WORK])


#: The event of each branch, by its index in ``dem_exact_kernel._event_spec``.
EVENT_NAMES = {(K.OPEN, 0): "onset", (K.LOAD, 0): "turn", (K.LOAD, 1): "penalty onset",
               (K.LOAD, 2): "turn within round-off", (K.UNLOAD, 0): "reload",
               (K.UNLOAD, 1): "force ends", (K.FREE_H, 0): "force resumes",
               (K.FREE_H, 1): "opening"}


def _kinds(counts) -> dict:
    return {name: int(counts[b, e]) for (b, e), name in EVENT_NAMES.items()}


def simulate_dem_exact(params: ColumnParams, taps: int, *, record=("ybar",), record_dt=None,
                       state=None) -> Result:
    """Run the exact DEM for ``taps`` whole taps (see ``tapcore.dem.simulate_dem``).

    ``stats``: ``steps`` and ``events`` (contact events), ``events_per_tap``, ``event_kinds``,
    ``checks`` (resumed searches), ``searches`` and ``search_evaluations``, ``cache_hits`` /
    ``cache_misses`` (decompositions), ``dt = None``, ``integrator = "exact"`` and the Verlet
    DEM's energy and overlap figures.
    """
    return simulate(partial(_run, params), partial(_start, params), params, taps, record,
                    record_dt, state)


def iter_dem_exact(params: ColumnParams, taps=None, *, record=("ybar",), record_dt=None,
                   state=None):
    """One ``Result`` per tap (forever if ``taps`` is None); see ``simulate_dem_exact``."""
    return iterate(partial(_run, params), partial(_start, params), params, taps, record,
                   record_dt, state)


class ExactTrajectory:
    """One exact run that stops at any instant of a tap: ``pieces`` splits each tap's pulse and
    rest into pieces (about ``pieces`` per tap, in proportion to their lengths, at least one
    each); ``advance(j)`` runs piece ``j``.

    It starts from ``state`` (a ``"dem"`` state of either integrator; ``None``: at rest), checked
    as ``simulate_dem_exact`` checks it.  ``state`` is then the column at that instant as one
    vector, scaled as the tangent's: the displacements from the touching lattice over ``d``, the
    velocities over ``sqrt(g d)``, each contact's ``a_max`` over ``d``.  Setting it leaves every
    contact's branch to be read again from the state, as at a segment start.

    ``vectors`` (``3 N x k``, in the same scaled coordinates) are tangent vectors carried along:
    the flow's derivative between events, the identity as the saltation of law A's events, and
    ``a_max`` set at a turn taking the overlap's perturbation there (``tapcore.dem_exact_kernel``).
    A piece's end is a segment end: the run is the same as an unsplit one up to round-off, and
    with ``pieces=1`` it is ``simulate_dem_exact``'s bit for bit.
    """

    def __init__(self, params: ColumnParams, state: DEMState | None = None, pieces: int = 1,
                 vectors=None):
        p, N = params, params.N
        state = _start(params, state)
        if vectors is not None and (np.ndim(vectors) != 2 or np.shape(vectors)[0] != 3 * N):
            raise ValueError(f"vectors must be 3N x k = {3 * N} x k, got {np.shape(vectors)}")
        k = 0 if vectors is None else np.shape(vectors)[1]
        self.params, self.col, self.k = p, ExactColumn(p, 1 + k), state.k
        self.xi, self.vel = np.zeros((N, 1 + k)), np.zeros((N, 1 + k))
        self.scale = self.scales(p)
        self.xi[:, 0], self.vel[:, 0] = state.y - self.col.lattice, state.v
        self.col.ST[1][:] = state.a_max
        if k:
            self.vectors = vectors
        self.pieces = []
        for pulse, u0, u1 in self.col.segments():
            m = max(1, round(pieces * (u1 - u0) / p.T))
            edges = np.linspace(u0, u1, m + 1)
            self.pieces += [(pulse, a, b) for a, b in itertools.pairwise(edges)]

    @staticmethod
    def scales(p: ColumnParams) -> np.ndarray:
        """The scales of ``state``'s ``3 N`` coordinates: ``d``, ``sqrt(g d)``, ``d``."""
        return np.concatenate((np.full(p.N, p.d), np.full(p.N, math.sqrt(p.g * p.d)),
                               np.full(p.N, p.d)))

    @property
    def state(self) -> np.ndarray:
        return np.concatenate((self.xi[:, 0], self.vel[:, 0], self.col.ST[1])) / self.scale

    @state.setter
    def state(self, x) -> None:
        N, y = self.params.N, np.asarray(x, dtype=float) * self.scale
        self.xi[:, 0], self.vel[:, 0] = y[:N], y[N:2 * N]
        self.col.ST[1][:] = np.maximum(y[2 * N:], 0.0)

    @property
    def vectors(self) -> np.ndarray:
        return np.concatenate((self.xi[:, 1:], self.vel[:, 1:], self.col.ST[3][:, 1:])) \
            / self.scale[:, None]

    @vectors.setter
    def vectors(self, w) -> None:
        N, w = self.params.N, np.asarray(w, dtype=float) * self.scale[:, None]
        self.xi[:, 1:], self.vel[:, 1:], self.col.ST[3][:, 1:] = w[:N], w[N:2 * N], w[2 * N:]

    def advance(self, j: int) -> int:
        """Run piece ``j`` of the current tap (after its last piece the next tap begins);
        returns its events."""
        pulse, u0, u1 = self.pieces[j]
        col = self.col
        events = col.run_segment(pulse, u0, u1, self.k * self.params.T, self.xi, self.vel,
                                 np.empty(0), np.empty(0), np.empty((0, self.params.N)), [])
        if j == len(self.pieces) - 1:
            self.k += 1
            # the tap start's state takes simulate_dem_exact's round trip through y
            self.xi[:, 0] = (col.lattice + self.xi[:, 0]) - col.lattice
        return events

    def advance_tap(self) -> int:
        """Run one whole tap, piece by piece (from a tap start); returns its events."""
        return sum(self.advance(j) for j in range(len(self.pieces)))


def tap_start_states(params: ColumnParams, state: DEMState | None, taps: int) -> np.ndarray:
    """The column at ``taps + 1`` consecutive tap starts from ``state`` (``ExactTrajectory``'s
    scaled ``3 N`` vectors, one per row): the tap map's orbit, without a step."""
    run = ExactTrajectory(params, state)
    rows = [run.state]
    for _ in range(taps):
        run.advance_tap()
        rows.append(run.state)
    return np.array(rows)
