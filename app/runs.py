"""A session's runs: what the scene's panels need, computed in the shared pool when a control
changes, streamed to the views tap by tap, and superseded by the next change."""

from __future__ import annotations

import logging
import threading
import time
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from tapcore import ColumnParams
from tapcore.analysis.periods import MIN_SAMPLES

from .events import (
    Asked,
    DemTap,
    Fig5Classes,
    Fig5Taps,
    ModelFailed,
    ModelRun,
    Problem,
    Progress,
    RefTap,
    RunDone,
    RunStarted,
)

log = logging.getLogger(__name__)

#: Samples recorded per tap for the plots (the kernel's own step is much finer).
SAMPLES_PER_TAP = 400
#: Fig. 5's runs are classified after this many taps (they start from rest).
FIG5_TRANSIENT = 10
#: The cheap models, each run whole after the DEM's first tap.
LIGHT = ("reduced", "reduced_column", "hard_ball")
#: The controls a run depends on (any change starts a new one).
RUN_INPUTS = ("a_over_d", "f", "e", "N", "tau_r", "e_f", "contact_law", "d", "K1", "taps",
              "preset", "scene", "gamma_mode", "bif_axis", "bif_model", "f2")
#: The models' names in the page's words.
NAMES = {"dem": "the DEM", "reduced": "the reduced model",
         "reduced_column": "the reduced model (column closure)", "hard_ball": "the hard ball",
         "map": "the impact map", "bifurcation": "the orbit diagram"}

#: What the column closure's calibration runs, once per column (``tapcore.calibration``).
CALIBRATING = "two DEM runs, once per column"


def failure_text(kind: str, exc: BaseException) -> str:
    """A model's failure in plain words: which model, what happened, what to try."""
    what = str(exc) or type(exc).__name__
    return (f"{NAMES.get(kind, kind).capitalize()} could not finish this run: {what}. The other "
            "panels are not affected; a gentler tap (lower a/d or f) or stiffer springs (K1) "
            "may run.")


@dataclass
class RunRecord:
    """What the current run has produced so far, and the panels' numbers read from it."""

    params: ColumnParams | None = None
    dem: list = field(default_factory=list)  # one Result per tap
    fig5: dict = field(default_factory=lambda: {"f": [], "f2": []})
    reference: list = field(default_factory=list)  # the reference run's taps
    light: dict = field(default_factory=dict)  # LIGHT's names -> Result

    def dem_series(self) -> dict | None:
        """The DEM run so far, joined: ``t``, ``ybar`` and (if recorded) ``positions``, in SI."""
        return join_chunks(self.dem)

    def impacts_map_coords(self, kind: str, g_eff: float, chunks=None):
        """Floor impacts of ``kind`` ("dem": sphere 1, in the run's taps or those ``chunks``;
        "reduced": its ball) as map coordinates ``(theta mod omega T, v = 2 omega V / g_eff)``."""
        p = self.params
        if kind == "dem":
            chunks = self.dem if chunks is None else chunks
            impacts = np.concatenate([c.floor_impacts for c in chunks]) if chunks else None
        else:
            result = self.light.get(kind)
            impacts = None if result is None else result.floor_impacts
        if p is None or impacts is None or len(impacts) == 0:
            return np.zeros(0), np.zeros(0)
        return impacts["phase"], 2.0 * p.omega * impacts["v"] / g_eff

    def discrepancy(self) -> dict:
        """Largest gaps (over ``d``) between the mass-centre curves on the DEM's time grid."""
        dem, p = self.dem_series(), self.params
        out = {}
        if dem is None or p is None:
            return out
        t, ybar = dem["t"], dem["ybar"]
        for kind in LIGHT:
            other = self.light.get(kind)
            if other is not None and other.t is not None and len(t):
                inside = t <= other.t[-1]
                z = np.interp(t[inside], other.t, other.ybar)
                out[kind] = float(np.max(np.abs(ybar[inside] - z)) / p.d) if inside.any() else None
        if dem.get("positions") is not None and len(t):
            out["N y_1"] = float(np.max(np.abs(p.N * dem["positions"][:, 0] - ybar)) / p.d)
        return out


def tap_samples(chunks) -> np.ndarray:
    """The tap samples of a list of per-tap ``Result`` chunks, each tap once."""
    taps = np.concatenate([c.tap_samples for c in chunks])
    _, first = np.unique(taps["k"], return_index=True)
    return taps[first]


def join_chunks(chunks) -> dict | None:
    """Concatenate the recorded arrays of a list of ``Result`` chunks."""
    if not chunks or chunks[0].t is None:
        return None
    out = {"t": np.concatenate([c.t for c in chunks]),
           "ybar": np.concatenate([c.ybar for c in chunks])}
    if chunks[0].positions is not None:
        out["positions"] = np.concatenate([c.positions for c in chunks])
    return out


class Runs:
    """Starts a run when a control changes (once ``start`` has been called) and runs it."""

    def __init__(self, state, outbox, diagrams, runner, calls: Counter):
        self.state, self.outbox, self.diagrams = state, outbox, diagrams
        self.runner, self.calls = runner, calls
        self.record = RunRecord()
        self._started = False
        self._shown = False  # whether the current run has shown a result
        self._idle = threading.Event()
        self._idle.set()
        state.param.watch(lambda *_: self.refresh(), list(RUN_INPUTS))

    def start(self) -> None:
        """The first computation of a new session (changes before it only set values)."""
        self._started = True
        self.refresh()

    def refresh(self) -> None:
        """Recompute what the scene's panels show, in a worker; a refused control says why."""
        s = self.state
        if not self._started or self.runner.closed:
            return
        asked = time.monotonic()
        try:
            problem = s.problem()
            if problem:
                s.fail(problem)
                return
            s.message, s.sticky = s.sticky, ""  # the URL's complaints, until the next change
            self.outbox.send(Asked())
            self._submit(s.column_params(), s.needs(), asked)
        except Exception as exc:  # noqa: BLE001 -- shown in the page; the server lives on
            s.fail(f"{type(exc).__name__}: {exc}")

    def _submit(self, p: ColumnParams, wanted: set[str], asked: float) -> None:
        if not wanted & {"dem", "reduced", "hard_ball", "map"}:
            self.runner.cancel()
            self._idle.set()
            self.outbox.send(Progress("nothing: this scene reads shipped results"))
            self.outbox.send(RunDone(dict(self.calls)))
            return
        self._idle.clear()
        gen = self.runner.submit(lambda alive, gen: self._run(alive, gen, p, wanted),
                                 on_error=self._on_error)
        self.outbox.clock.asked(gen, asked)

    def _on_error(self, exc) -> None:
        log.error("a run failed", exc_info=exc)
        self.outbox.send(Problem(f"{type(exc).__name__}: {exc}"))

    def wait_idle(self, timeout=60.0) -> bool:
        """Block until the current run has finished (headless tests)."""
        return self._idle.wait(timeout)

    def close(self) -> None:
        self.runner.close()
        self._idle.set()

    # -- in the worker ---------------------------------------------------------------------------
    def _run(self, alive, gen, p, wanted) -> None:
        try:
            self._run_models(alive, gen, p, wanted)
        finally:
            if gen == self.runner.generation or self.runner.closed:
                self._idle.set()

    def _run_models(self, alive, gen, p, wanted) -> None:
        s = self.state
        record_dt = p.T / SAMPLES_PER_TAP
        self.record = RunRecord(params=p)
        self._shown = False
        positions, fig5 = "dem_positions" in wanted, "fig5" in s.scene_obj.panels
        self.outbox.send(RunStarted(p, s.taps, positions, s.models.rest_height(p), fig5), gen,
                         flush=False)
        if fig5:
            self._run_fig5(alive, gen, p)
            return

        pending = [True]

        def after_first():  # the map and the cheap models, once the first tap is shown
            pending.clear()
            light = [k for k in LIGHT if k in wanted]
            if "reduced_column" in wanted and not s.models.calibrated(p):
                self._progress(f"the column closure's calibration ({CALIBRATING})", gen)
                if not self._guarded("reduced_column", gen, self.runner.call, alive,
                                     s.models.ball, p, "column"):
                    light.remove("reduced_column")  # failed: told once, not tried again
            if "map" in wanted:
                self._maps(alive, gen, p)
            self._run_light(alive, gen, p, record_dt, light)

        if "dem" in wanted:
            self._guarded("dem", gen, self._stream_dem, alive, gen, p, record_dt, positions,
                          after_first)
        if pending:  # no DEM, or it failed before its first tap
            after_first()
        if "bifurcation" in s.scene_obj.panels and s.bif_model != "map" and alive():
            self._progress(f"{s.bif_model} orbit diagram", gen)
            self._guarded("bifurcation", gen, self.diagrams.stream_bifurcation, self.runner,
                          alive, gen, p)  # last: it fills in
        if alive():
            self.outbox.send(RunDone(dict(self.calls)), gen)

    def _progress(self, text: str, gen) -> None:
        """The status line's "computing <text> …", shown at once if the run has shown a result
        (before that it goes with the first result, which clears the plots)."""
        self.outbox.send(Progress(text), gen, flush=self._shown)

    def _guarded(self, kind: str, gen, fn, *args) -> bool:
        """``fn(*args)``; a failure of that model is told to its panels (``ModelFailed``)
        and the run goes on with the others.  ``False`` if it failed."""
        try:
            fn(*args)
        except Exception as exc:  # logged, and shown in the model's panels
            log.warning("%s failed", kind, exc_info=exc)
            self.outbox.send(ModelFailed(kind, failure_text(kind, exc)), gen)
            return False
        return True

    def _maps(self, alive, gen, p) -> None:
        self._progress("the impact map", gen)
        self._guarded("map", gen, self.runner.call, alive, self.diagrams.compute_map, p, gen)
        if "bifurcation" in self.state.scene_obj.panels and self.state.bif_model == "map":
            self._guarded("bifurcation", gen, self.runner.call, alive,
                          self.diagrams.compute_bifurcation, p, gen)

    def _dem_taps(self, p, record, record_dt):
        self.calls["dem"] += 1
        self.calls["dem_positions"] += "positions" in record
        return self.state.models.dem_taps(p, self.state.taps, dt=self.state.dt(p),
                                          record=record, record_dt=record_dt)

    def _stream_dem(self, alive, gen, p, record_dt, positions, after_first) -> None:
        """The DEM tap by tap, with the scene's reference run beside it if it has one (both
        advance together: one compute slot does a tap of each)."""
        s = self.state
        record = ("ybar", "positions") if positions else ("ybar",)
        runs = [self._dem_taps(p, record, record_dt)]
        if "reference" in s.scene_obj.panels:
            q = s.column_params(**s.scene_obj.reference)
            runs.append(self._dem_taps(q, record, q.T / SAMPLES_PER_TAP))
        try:
            for k, (chunk, *ref) in enumerate(self.runner.gated(zip(*runs), alive,
                                                                settle=True)):
                if not alive():
                    return
                self.calls["dem_taps"] += 1 + len(ref)
                self.record.dem.append(chunk)
                for other in ref:
                    self.record.reference.append(other)
                    self.outbox.send(RefTap(other), gen, flush=False)
                self.outbox.send_chunk(DemTap(chunk), gen, first=k == 0)
                self._shown = True
                if k == 0:  # the rest after the first tap, so that tap shows at once
                    after_first()
        finally:
            for it in runs:
                it.close()

    def _run_light(self, alive, gen, p, record_dt, kinds) -> None:
        for kind in kinds:
            if not alive():
                return
            self.calls[kind] += 1
            self._progress(NAMES.get(kind, kind), gen)
            self._guarded(kind, gen, self._run_one, alive, gen, p, record_dt, kind)

    def _run_one(self, alive, gen, p, record_dt, kind) -> None:
        result = self.runner.call(alive, self.state.models.simulate, kind, p, self.state.taps,
                                  record=("ybar",), record_dt=record_dt)
        if alive():
            self.record.light[kind] = result
            self.outbox.send(ModelRun(kind, result), gen)
            self._shown = True

    def _run_fig5(self, alive, gen, p) -> None:
        self._guarded("dem", gen, self._stream_fig5, alive, gen, p)
        if alive():
            self.outbox.send(RunDone(dict(self.calls)), gen)

    def _stream_fig5(self, alive, gen, p) -> None:
        """Fig. 5: two DEM runs, at ``f`` and ``f2``, advanced tap by tap together."""
        s = self.state
        runs = {}
        for label, q in (("f", p), ("f2", p.copy(f=s.f2))):
            self.calls["dem"] += 1
            runs[label] = s.models.dem_taps(q, s.taps, dt=s.dt(q), record=("ybar",),
                                            record_dt=q.T / SAMPLES_PER_TAP)
        try:
            for k, pair in enumerate(self.runner.gated(zip(*runs.values()), alive,
                                                       settle=True)):
                if not alive():
                    return
                self.calls["dem_taps"] += 2
                for label, chunk in zip(runs, pair):
                    self.record.fig5[label].append(chunk)
                self.outbox.send_chunk(Fig5Taps(dict(zip(runs, pair))), gen, first=k == 0)
        finally:
            for it in runs.values():
                it.close()
        if alive():
            self.outbox.send(self._fig5_classes(p), gen)

    def _fig5_classes(self, p) -> Fig5Classes:
        """Each Fig. 5 run's class, strict and to within a perceptible 0.1 d (the paper
        report's tolerance for claim C5)."""
        from tapcore.paper.measures import PERCEPTIBLE  # the report's package: only here
        samples = {label: tap_samples(self.record.fig5[label])[FIG5_TRANSIENT:]
                   for label in ("f", "f2")}
        missing = MIN_SAMPLES - min(len(taps) for taps in samples.values())
        if missing > 0:  # too short to classify
            return Fig5Classes({}, FIG5_TRANSIENT, PERCEPTIBLE, needs=self.state.taps + missing)
        classes = {}
        for label, q in (("f", p), ("f2", p.copy(f=self.state.f2))):
            taps = samples[label]
            classes[label] = tuple(self.state.models.classify_taps("dem", q, taps, atol=atol)
                                   for atol in (0.0, PERCEPTIBLE))
        return Fig5Classes(classes, FIG5_TRANSIENT, PERCEPTIBLE)
