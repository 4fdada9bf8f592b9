"""The explorer's state and logic (``param``, no Panel): controls, derived numbers, scenes, URL
state, and the runs that feed the panels.

Views subscribe with ``state.listeners.append(fn)``; ``fn(event, payload)`` is called through
``state.dispatch`` (the served app routes it onto the document's event loop; headless it is called
directly).  Every event carries the run generation so that a superseded run's late chunks are
dropped.
"""

from __future__ import annotations

import collections
import logging
import math
import os
import threading
import time
from typing import ClassVar

import numpy as np
import param

from tapcore import ColumnParams

from . import compute, server
from .scenes import DEFAULT_SCENE, SCENES, needs

log = logging.getLogger(__name__)

#: Parameters of ``ColumnParams`` the explorer exposes (``e`` sets both restitutions).
PHYSICAL = ("a_over_d", "f", "e", "N", "tau_r", "e_f", "contact_law", "d", "K1")
#: URL keys (``ColumnParams`` names, plus ``e``, ``taps`` and the view settings).
URL_KEYS = ("scene", "a_over_d", "f", "e", "e_p", "e_f", "N", "tau_r", "taps", "contact_law",
            "preset", "d", "K1", "gamma_mode", "bif_axis", "bif_model", "f2")

#: Server protection (issue 7): the largest ``N x taps`` one run may ask for.
MAX_SPHERE_TAPS = int(os.environ.get("TAPCOLUMN_MAX_SPHERE_TAPS", "40000"))
MAX_TAPS = 500

#: A streamed run's later chunks reach the page at most this often (held chunks go together).
CHUNK_INTERVAL_S = 0.15
#: A drain dispatched this long ago and not yet run is sent again (a second drain is harmless:
#: it finds the queue empty), so a callback the event loop lost cannot stall a page for good.
DRAIN_LOST_S = 5.0
#: Samples recorded per tap for the plots (the kernel's own step is much finer).
SAMPLES_PER_TAP = 400
#: Map orbit: iterates computed, and the last ones kept as the attractor.
MAP_ITERATES, MAP_KEEP = 1200, 400
#: Bifurcation diagram: parameter values, iterates, kept iterates.
BIF_VALUES, BIF_ITERATES, BIF_KEEP = 300, 700, 200
#: The simulated diagrams (``tapcore.analysis.iter_orbit_diagram``, continued from value to
#: value): model -> (values, transient taps, kept taps). They fill in column by column.
BIF_MODELS = {"map": None, "reduced": (80, 40, 30), "DEM": (30, 10, 10)}


class ExplorerState(param.Parameterized):
    """Everything one session of the explorer knows."""

    # The five sliders, with the taps
    a_over_d = param.Number(0.5, softbounds=(0.0, 3.0), step=0.01, label="a/d")
    f = param.Number(15.0, softbounds=(1.0, 60.0), step=0.5, label="f (Hz)")
    e = param.Number(0.95, softbounds=(0.05, 1.0), step=0.01, label="e",
                     doc="restitution, sets e_p and (unless given separately) e_f")
    N = param.Integer(20, softbounds=(1, 100), label="N")
    tau_r = param.Number(0.4, softbounds=(0.0, 1.0), step=0.01, label="τ_r (s)")
    taps = param.Integer(10, softbounds=(1, 100), label="taps")
    # Advanced
    e_f = param.Number(None, allow_None=True, softbounds=(0.05, 1.0), step=0.01,
                       label="e_f (floor)", doc="None: the floor restitution follows e")
    contact_law = param.Selector(default="walton-braun", objects=["walton-braun", "bilinear"])
    preset = param.Selector(default="interactive", objects=["interactive", "paper"],
                            label="accuracy")
    d = param.Number(0.01, softbounds=(0.001, 0.05), label="d (m)")
    K1 = param.Number(2.8e5, softbounds=(1e3, 1e7), label="K1 (N/m)")
    # View settings
    scene = param.Selector(default=DEFAULT_SCENE, objects=list(SCENES))
    gamma_mode = param.Selector(default="gamma", objects=["gamma", "gamma_N"])
    bif_axis = param.Selector(default="gamma", objects=["gamma", "a_over_d", "f"])
    bif_model = param.Selector(default="map", objects=list(BIF_MODELS), label="diagram of",
                               doc="the impact map, or the reduced model or DEM filling in")
    f2 = param.Number(20.0, softbounds=(1.0, 60.0), label="second f (Hz)",
                      doc="Fig. 5 scene: the dotted run's frequency")
    # Output
    message = param.String("", doc="a problem to show in the page (bad input, failed run)")
    status = param.String("")

    def __init__(self, **kw):
        super().__init__(**kw)
        self.calls = compute.ModelCalls()
        self.runner = compute.Runner()
        self.listeners = [self._own_events]
        self._events = collections.deque()
        self._drain_lock = threading.RLock()
        self._pending_lock = threading.Lock()
        self._drain_pending = False
        self._flushed = 0.0  # when the last drain was dispatched
        self.dispatch = lambda fn: fn()
        self._idle = threading.Event()
        self._idle.set()
        self._bif_key = None
        self._bif_zoom = None  # (axis, mode, lo, hi) of a zoomed diagram
        self.map_data = None
        self.bif_data = None
        self.run = {"params": None, "dem": [], "fig5": {"f": [], "f2": []}}
        self._started = False
        self.sticky = ""  # the URL's complaints stay shown until the user changes something
        #: Seconds from a refresh to its run's first DEM tap handed to the views, server side
        #: (the load script reports them beside the page's own timing).
        self.first_tap_s = collections.deque(maxlen=100)
        self._requested = None  # (generation, monotonic time) of the latest refresh
        self.first_tap_sent_s = collections.deque(maxlen=100)
        self._sending = None  # the refresh time of a first tap drained but not yet sent
        self._t_refresh = 0.0

    # -- parameters ---------------------------------------------------------------------------
    def column_params(self, **override) -> ColumnParams:
        """The ``ColumnParams`` of the current controls (``ValueError`` if they are invalid)."""
        v = {k: getattr(self, k) for k in PHYSICAL}
        v.update(override)
        e_f = v.pop("e_f")
        e = v.pop("e")
        return ColumnParams(e_p=e, e_f=e if e_f is None else e_f, **v)

    def dt(self, p: ColumnParams) -> float:
        """The DEM step of the accuracy preset (``tapcore.accuracy.preset_dt``, chosen from the
        work-precision report; the paper's ``1e-3 sqrt(m/K1)`` or ``dt_default`` without it)."""
        preset_dt = compute.model("preset_dt")
        if preset_dt is not None:
            return preset_dt(p, self.preset)
        if self.preset == "paper":
            return 1e-3 * math.sqrt(p.m / p.K1)
        return p.dt_default

    def derived(self, **override) -> dict:
        """Live derived numbers for the sidebar (``ValueError`` if the controls are invalid)."""
        p = self.column_params(**override)
        return {"gamma": p.gamma, "gamma_N": p.gamma_N, "omega T": p.omega_T,
                "contact time (s)": p.contact_time, "step (s)": self.dt(p),
                "steps per tap": p.T / self.dt(p)}

    def map_gamma(self, p: ColumnParams) -> float:
        return p.gamma if self.gamma_mode == "gamma" else p.gamma_N

    def g_eff(self, p: ColumnParams) -> float:
        """The gravity the map's ``v = 2 omega V / g`` uses: ``g`` or ``g/N``."""
        return p.g if self.gamma_mode == "gamma" else p.g / p.N

    # -- URL ------------------------------------------------------------------------------------
    def query(self) -> dict:
        """The state as URL parameters; values the scene itself sets are left out (short links)."""
        implied = {k: self.param[k].default for k in URL_KEYS if k != "e_p"}
        implied.update(self.scene_values(self.scene))
        out = {"scene": self.scene}
        for key, ref in implied.items():
            value = getattr(self, key)
            if value != ref:
                out[key] = "none" if value is None else value
        return out

    def apply_query(self, query: dict) -> list[str]:
        """Apply URL parameters; bad ones are skipped and described in the returned messages."""
        errors, values = [], {}
        for key, raw in query.items():
            if key not in URL_KEYS:
                errors.append(f"unknown URL parameter {key!r}; known: {', '.join(URL_KEYS)}")
                continue
            try:
                name = "e" if key == "e_p" else key  # e_p is the pair restitution, i.e. e
                values[name] = self._parse(name, raw)
            except ValueError as exc:
                errors.append(f"URL {key}={raw!r}: {exc}")
        scene = values.pop("scene", None)
        base = self.scene_values(scene) if scene is not None else {}
        errors += self.set_values(values, source="URL", base=base)
        self.sticky = " · ".join(errors)
        self.message = self.sticky
        return errors

    def _parse(self, key, raw):
        raw = raw.decode() if isinstance(raw, bytes) else str(raw)
        p = self.param[key]
        if isinstance(p, param.Selector):
            if raw not in p.objects:
                raise ValueError(f"{raw!r} is not one of {list(p.objects)}")
            return raw
        if key == "e_f" and raw.lower() in ("", "none"):
            return None
        try:
            value = float(raw)
        except ValueError:
            raise ValueError(f"{raw!r} is not a number") from None
        if isinstance(p, param.Integer):
            if not math.isfinite(value) or value != int(value):
                raise ValueError(f"{key} = {raw} is not an integer")
            value = int(value)
        return value

    def set_values(self, values: dict, source="input", base=None) -> list[str]:
        """Set control values (over ``base``, unchecked) in one batch, after checking each
        against ``ColumnParams`` and the budget; the bad ones are left out and described."""
        errors = []
        if source != "URL":
            self.sticky = ""
        for key, value in list(values.items()):
            problem = self.check(key, value)
            if problem:
                errors.append(f"{source} {key}={value!r}: {problem}")
                values.pop(key)
        values = {**(base or {}), **values}
        if values:
            self.param.update(**values)
        return errors

    def check(self, key, value) -> str | None:
        """What is wrong with setting ``key`` to ``value``, or ``None``."""
        if key == "taps":
            if not 1 <= value <= MAX_TAPS:
                return f"taps = {value} is outside the allowed range [1, {MAX_TAPS}]"
            return self._check_budget(self.N, value)
        if key in PHYSICAL:
            try:
                p = self.column_params(**{key: value})
            except ValueError as exc:
                return str(exc)
            if key == "N":
                return self._check_budget(p.N, self.taps)
        if key == "f2" and not (isinstance(value, (int, float)) and 0 < value < 1e3):
            return f"f2 = {value} is outside the allowed range (0, 1000)"
        return None

    @staticmethod
    def _check_budget(n, taps):
        if n * taps > MAX_SPHERE_TAPS:
            return (f"N x taps = {n} x {taps} = {n * taps} exceeds this server's budget of "
                    f"{MAX_SPHERE_TAPS} sphere-taps (TAPCOLUMN_MAX_SPHERE_TAPS)")
        return None

    # -- scenes ---------------------------------------------------------------------------------
    @property
    def scene_obj(self):
        return SCENES[self.scene]

    def needs(self) -> set[str]:
        return needs(self.scene_obj)

    @staticmethod
    def scene_values(name: str) -> dict:
        scene = SCENES[name]
        return {"scene": name, "gamma_mode": scene.gamma_mode, **scene.values}

    def apply_scene(self, name: str) -> None:
        self.param.update(**self.scene_values(name))

    # -- events ----------------------------------------------------------------------------------
    def emit(self, event: str, payload=None, gen: int | None = None, flush: bool = True) -> None:
        """Send ``event`` to the views; a run's events (``gen`` given) only while it is current.

        Events queue up in order and each dispatched callback drains the queue: the document's
        next-tick callbacks may run out of order, the queue keeps the chunks in time order.
        ``flush=False`` only queues the event: the next flushed one takes it along, and all
        reach the page in one message (``explorer._held``), drawn once.
        """
        with self._pending_lock:
            self._events.append((event, payload, gen))
            lost = self._drain_pending and time.monotonic() - self._flushed > DRAIN_LOST_S
            if (self._drain_pending and not lost) or not flush:
                return  # the drain on its way (or the next flush) takes this event too
            self._drain_pending = True
            self._flushed = time.monotonic()
        self.dispatch(self._drain)

    def emit_chunk(self, event: str, payload, gen: int, first: bool) -> None:
        """A streamed run's chunk: the first at once; later ones at most every
        ``CHUNK_INTERVAL_S`` (the chunks between are held and sent together, so thirty pages
        redraw a few times per run, not once per tap). Then, backpressure: while the event loop
        has not yet delivered this page's last drain, the run waits (without a compute slot)
        instead of piling up chunks the loop cannot send."""
        due = first or time.monotonic() - self._flushed >= CHUNK_INTERVAL_S
        self.emit(event, payload, gen, flush=due)
        deadline = time.monotonic() + 10.0
        while self._drain_pending and gen == self.runner.generation and \
                time.monotonic() < deadline:
            time.sleep(0.005)

    def _drain(self) -> None:
        """Deliver every queued event: one event-loop callback per burst of events, not one per
        event (thirty sessions' chunks would otherwise queue hundreds of callbacks)."""
        with self._drain_lock:  # headless, the worker and the caller may both drain
            with self._pending_lock:
                self._drain_pending = False  # an event queued from now on schedules a drain
            self._drain_events()

    def _drain_events(self) -> None:
        while True:
            try:
                event, payload, gen = self._events.popleft()
            except IndexError:
                return
            if gen is not None and gen != self.runner.generation:
                continue  # a newer run superseded this one
            if event == "dem_chunk" and self._requested and self._requested[0] == gen:
                self.first_tap_s.append(time.monotonic() - self._requested[1])
                self._sending, self._requested = self._requested[1], None
            for fn in list(self.listeners):
                try:
                    fn(event, payload)
                except Exception as exc:  # one broken view must not silence the others
                    log.exception("view failed on %s", event)
                    self.message = f"display error on {event}: {type(exc).__name__}: {exc}"

    def sent(self) -> None:
        """A drain's changes were written to the page's socket (``explorer._held``): times a
        run's first tap from its refresh to the wire (``first_tap_sent_s``)."""
        if self._sending is not None:
            self.first_tap_sent_s.append(time.monotonic() - self._sending)
            self._sending = None

    def _own_events(self, event, payload) -> None:
        if event == "message":
            self.message = payload

    def fail(self, text: str) -> None:
        self.message = text

    # -- computation -----------------------------------------------------------------------------
    @param.depends(*PHYSICAL, "taps", "preset", "scene", "gamma_mode", "bif_axis", "bif_model",
                   "f2", watch=True)
    def refresh(self) -> None:
        """Recompute what the scene's panels show: the map at once, the simulations in a worker."""
        if not self._started or self.runner.closed:
            return
        self._t_refresh = time.monotonic()
        try:
            self._refresh()
        except Exception as exc:  # noqa: BLE001 -- shown in the page; the server lives on
            self.fail(f"{type(exc).__name__}: {exc}")

    def _refresh(self) -> None:
        try:
            p = self.column_params()
        except ValueError as exc:
            self.fail(str(exc))
            return
        problem = self._check_budget(p.N, self.taps) or server.check_cost(self, p)
        if problem:
            self.fail(problem)
            return
        self.message = self.sticky
        self.start_run(p, self.needs())

    def start(self) -> None:
        """The first computation of a new session (changes before it only set values)."""
        self._started = True
        self.refresh()

    def compute_maps(self, alive, gen, p: ColumnParams) -> None:
        """The impact-map orbit and, if shown, the diagram: in the run's worker (they take tens
        of ms, which the event loop that serves every session must not spend)."""
        server.call_gated(alive, self.compute_map, p, gen)
        if "bifurcation" in self.scene_obj.panels and self.bif_model == "map":
            server.call_gated(alive, self.compute_bifurcation, p, gen)

    def stream_bifurcation(self, alive, gen, p: ColumnParams) -> None:
        """The reduced model's or the DEM's orbit diagram (``ybar/d`` at the tap starts, the map
        S of eq. 15) over the diagram's axis, one value per compute slot, sent as it fills in."""
        from tapcore.analysis import iter_orbit_diagram

        model = "dem" if self.bif_model == "DEM" else "reduced"
        n, transient, keep = BIF_MODELS[self.bif_model]
        key = self._diagram_key(p)
        if key == self._bif_key:  # the same diagram: only the marker moves
            self.bif_data = {**self.bif_data, "marker": self.bifurcation_x(p)}
            self.emit("bifurcation", self.bif_data, gen)
            return
        lo, hi = self.bifurcation_range(p)
        x = np.linspace(lo, hi, n + 1)[1:] if lo == 0.0 else np.linspace(lo, hi, n)
        param_name, values = self._sim_axis(p, x)
        dt = self.dt(p) if model == "dem" else None
        problem = server.check_diagram_cost(p, n * (transient + keep), dt) if dt else None
        if problem:
            self.emit("message", problem, gen)
            return
        self.calls[f"bifurcation_{model}"] += 1
        columns = iter_orbit_diagram(model, param_name, values, base=p, transient=transient,
                                     keep=keep, continuation=True, workers=1, dt=dt)
        xs, ys = [], []
        try:
            for k, (i, _value, samples) in enumerate(server.gated(columns, alive)):
                xs.append(np.full(samples.shape[0], x[i]))
                ys.append(samples[:, 0])
                self.bif_data = {"x": np.concatenate(xs), "v": np.concatenate(ys),
                                 "range": (lo, hi), "axis": self.bif_axis,
                                 "mode": self.gamma_mode, "marker": self.bifurcation_x(p),
                                 "model": self.bif_model, "filled": (k + 1, n)}
                self.emit_chunk("bifurcation", self.bif_data, gen, first=k == 0)
        finally:
            columns.close()
        if alive():
            self._bif_key = key

    def _diagram_key(self, p: ColumnParams) -> tuple:
        """What the diagram depends on: everything but its own axis parameter."""
        base = p.copy(**self._AXIS_REFERENCE[self.bif_axis])
        return (self.bif_model, self.bif_axis, self.gamma_mode,
                tuple(sorted(base.values().items())), self._bif_zoom)

    def _sim_axis(self, p: ColumnParams, x: np.ndarray):
        """The ``ColumnParams`` name and values behind the diagram's axis values ``x``."""
        if self.bif_axis == "gamma":  # gamma is linear in a (eq. 13)
            return "a_over_d", x / self.map_gamma(p.copy(a_over_d=1.0))
        return self.bif_axis, x

    def compute_map(self, p: ColumnParams, gen: int | None = None) -> None:
        orbit, lyap, classify = compute.model("map"), compute.model("lyapunov"), \
            compute.model("classify")
        if orbit is None:
            self.map_data = None
        else:
            self.calls["map"] += 1
            gamma = self.map_gamma(p)
            with server.PARALLEL:  # held only while a kernel runs: the event loop may wait
                theta, v = orbit(gamma, p.e_f, p.omega_T, MAP_ITERATES)
                lam = None if lyap is None else lyap(gamma, p.e_f, p.omega_T, MAP_ITERATES)[0]
            data = {"theta": theta[-MAP_KEEP:], "v": v[-MAP_KEEP:], "gamma": gamma,
                    "omega_T": p.omega_T, "e": p.e_f, "period": None,
                    "lyapunov": None if lam is None else float(lam)}
            if classify is not None:  # a locked orbit (relaunched from rest, lambda = -inf) is
                # periodic from its relaunch on, often beyond the usual 32: look up to the window
                locked = data["lyapunov"] == -math.inf
                data["period"] = classify(v[-MAP_KEEP:],
                                          max_period=MAP_KEEP // 2 if locked else 32)
            self.map_data = data
        self.emit("map", self.map_data, gen)

    # The bifurcation diagram depends on everything but its own axis parameter.
    _AXIS_REFERENCE: ClassVar[dict] = {"gamma": {"a_over_d": 1.0}, "a_over_d": {"a_over_d": 1.0},
                                       "f": {"f": 1.0}}

    def bifurcation_range(self, p: ColumnParams) -> tuple[float, float]:
        if self._bif_zoom is not None and self._bif_zoom[:2] == (self.bif_axis, self.gamma_mode):
            return self._bif_zoom[2:]
        if self.bif_axis == "a_over_d":
            return 0.0, 2.0
        if self.bif_axis == "f":
            return 1.0, 40.0
        return 0.0, 2.0 * self.map_gamma(p.copy(a_over_d=1.0))

    def bifurcation_x(self, p: ColumnParams) -> float:
        """The current parameter on the diagram's axis: where the marker goes."""
        if self.bif_axis == "gamma":
            return self.map_gamma(p)
        return getattr(p, self.bif_axis)

    def set_from_bifurcation(self, x: float) -> None:
        """A click on the diagram at ``x`` sets the axis parameter."""
        p = self.column_params()
        if self.bif_axis == "gamma":
            per_unit = self.map_gamma(p.copy(a_over_d=1.0))
            errors = self.set_values({"a_over_d": round(max(x, 0.0) / per_unit, 4)}, "click")
        else:
            errors = self.set_values({self.bif_axis: round(float(x), 4)}, "click")
        if errors:
            self.fail("; ".join(errors))

    def zoom_bifurcation(self, lo: float | None = None, hi: float | None = None) -> None:
        """Recompute the diagram over ``[lo, hi]`` at full resolution (``None``: the default
        range), as DynamicalSystems' interactive orbit diagram does for a zoomed box."""
        if lo is None or hi is None or not hi > lo:
            self._bif_zoom = None
        else:
            floor = 1e-6 if self.bif_axis == "f" else 0.0  # f > 0; a and gamma >= 0
            self._bif_zoom = (self.bif_axis, self.gamma_mode, max(lo, floor), max(hi, floor * 2))
        self._bif_key = None
        if self.bif_model != "map":  # a simulated diagram is computed by a run
            self.refresh()
            return
        try:
            self.compute_bifurcation(self.column_params())
        except ValueError as exc:
            self.fail(str(exc))

    def compute_bifurcation(self, p: ColumnParams, gen: int | None = None) -> None:
        orbit = compute.model("map")
        if orbit is None:
            self.bif_data = None
            self.emit("bifurcation", None, gen)
            return
        key = self._diagram_key(p)
        if key != self._bif_key:
            self._bif_key = key
            self.calls["bifurcation"] += 1
            self.bif_data = self._orbit_diagram(orbit, p)
        self.bif_data = {**self.bif_data, "marker": self.bifurcation_x(p)}  # a new dict: the
        self.emit("bifurcation", self.bif_data, gen)  # views may hold the last one meanwhile

    def _orbit_diagram(self, orbit, p: ColumnParams) -> dict:
        lo, hi = self.bifurcation_range(p)
        x = np.linspace(lo, hi, BIF_VALUES)
        gamma, omega_T = self._map_parameters(p, x)
        with server.PARALLEL:
            _, v = orbit(gamma, p.e_f, omega_T, BIF_ITERATES)
        v = v[:, -BIF_KEEP:]
        xs = np.repeat(x, BIF_KEEP)
        return {"x": xs, "v": v.ravel(), "range": (lo, hi), "axis": self.bif_axis,
                "mode": self.gamma_mode, "marker": None, "model": "map", "filled": None}

    def _map_parameters(self, p: ColumnParams, x: np.ndarray):
        """Map parameters (gamma, omega T) along the diagram's axis, from ``ColumnParams``."""
        if self.bif_axis == "gamma":
            return x, np.full_like(x, p.omega_T)
        if self.bif_axis == "a_over_d":
            per_unit = self.map_gamma(p.copy(a_over_d=1.0))  # gamma is linear in a (eq. 13)
            return x * per_unit, np.full_like(x, p.omega_T)
        ps = [p.copy(f=float(fi)) for fi in x]
        return (np.array([self.map_gamma(q) for q in ps]), np.array([q.omega_T for q in ps]))

    # -- simulations -----------------------------------------------------------------------------
    def start_run(self, p: ColumnParams, wanted: set[str]) -> None:
        if not wanted & {"dem", "reduced", "hard_ball", "map"}:
            self.runner.cancel()
            self._idle.set()
            return
        self._idle.clear()
        gen = self.runner.submit(lambda alive, gen: self._run(alive, gen, p, wanted),
                           on_error=self._on_run_error)
        self._requested = (gen, self._t_refresh)

    def _on_run_error(self, exc) -> None:
        self.emit("message", f"{type(exc).__name__}: {exc}")

    def wait_idle(self, timeout=60.0) -> bool:
        """Block until the current run has finished (headless tests)."""
        return self._idle.wait(timeout)

    def _run(self, alive, gen, p, wanted) -> None:
        try:
            self._run_models(alive, gen, p, wanted)
        finally:
            if gen == self.runner.generation or self.runner.closed:
                self._idle.set()

    def _run_models(self, alive, gen, p, wanted) -> None:
        record_dt = p.T / SAMPLES_PER_TAP
        self.run = {"params": p, "dem": [], "fig5": {"f": [], "f2": []}}
        lacking = compute.missing(sorted(wanted & set(compute.MODEL_PATHS)))
        self.emit("run_start", {"params": p, "taps": self.taps, "missing": lacking,
                                "positions": "dem_positions" in wanted}, gen, flush=False)
        if "fig5" in self.scene_obj.panels:
            self._run_fig5(alive, gen, p, record_dt)
            return
        light = [k for k in ("reduced", "hard_ball") if k in wanted]

        def after_first():  # the map and the cheap models, once the first tap is shown
            if "map" in wanted:
                self.compute_maps(alive, gen, p)
            self._run_light(alive, gen, p, record_dt, light)

        if "dem" in wanted and compute.model("dem") is not None:
            self._stream_dem(alive, gen, p, record_dt, "dem_positions" in wanted, after_first)
        else:
            after_first()
        if "bifurcation" in self.scene_obj.panels and self.bif_model != "map" and alive():
            self.stream_bifurcation(alive, gen, p)  # last: it may take long, and fills in
        if alive():
            self.emit("run_done", {"calls": dict(self.calls)}, gen)

    def _stream_dem(self, alive, gen, p, record_dt, positions, after_first) -> None:
        iter_dem = compute.model("dem")
        record = ("ybar", "positions") if positions else ("ybar",)
        self.calls["dem"] += 1
        self.calls["dem_positions"] += positions
        chunks = iter_dem(p, self.taps, dt=self.dt(p), record=record, record_dt=record_dt)
        try:
            for k, chunk in enumerate(server.gated(chunks, alive, self.runner)):  # slot/tap
                if not alive():
                    return
                self.calls["dem_taps"] += 1
                self.run["dem"].append(chunk)
                self.emit_chunk("dem_chunk", chunk, gen, first=k == 0)
                if k == 0:  # the rest after the first tap, so that tap shows at once
                    after_first()
        finally:
            chunks.close()

    def _run_light(self, alive, gen, p, record_dt, kinds) -> None:
        for kind in kinds:
            fn = compute.model(kind)
            if fn is None or not alive():
                continue
            self.calls[kind] += 1
            kw = {"gravity": "g/N"} if kind == "hard_ball" else {}
            result = server.call_gated(alive, fn, p, self.taps, record=("ybar",),
                                       record_dt=record_dt, **kw)
            if alive():
                self.run[kind] = result
                self.emit(kind, result, gen)

    def _run_fig5(self, alive, gen, p, record_dt) -> None:
        """Fig. 5: two DEM runs, at ``f`` and ``f2``, advanced tap by tap together."""
        iter_dem = compute.model("dem")
        if iter_dem is None:
            return
        runs = {}
        for label, q in (("f", p), ("f2", p.copy(f=self.f2))):
            self.calls["dem"] += 1
            runs[label] = iter_dem(q, self.taps, dt=self.dt(q), record=("ybar",),
                                   record_dt=q.T / SAMPLES_PER_TAP)
        try:
            for k, pair in enumerate(server.gated(zip(*runs.values()), alive, self.runner)):
                if not alive():
                    return
                self.calls["dem_taps"] += 2
                for label, chunk in zip(runs, pair):
                    self.run["fig5"][label].append(chunk)
                self.emit_chunk("fig5_chunk", dict(zip(runs, pair)), gen, first=k == 0)
        finally:
            for it in runs.values():
                it.close()
        if alive():
            self.emit("run_done", {"calls": dict(self.calls)}, gen)

    # -- what the panels and downloads read -----------------------------------------------------
    def dem_series(self) -> dict | None:
        """The DEM run so far, joined: ``t``, ``ybar`` and (if recorded) ``positions``, in SI."""
        return join_chunks(self.run["dem"])

    def impacts_map_coords(self, kind: str):
        """Floor impacts of ``kind`` ("dem": sphere 1; "reduced": its ball) as map coordinates
        ``(theta mod omega T, v = 2 omega V / g_eff)``, with ``g_eff`` the toggle's gravity."""
        p = self.run["params"]
        if kind == "dem":
            chunks = self.run["dem"]
            impacts = np.concatenate([c.floor_impacts for c in chunks]) if chunks else None
        else:
            result = self.run.get(kind)
            impacts = None if result is None else result.floor_impacts
        if p is None or impacts is None or len(impacts) == 0:
            return np.zeros(0), np.zeros(0)
        return impacts["phase"], 2.0 * p.omega * impacts["v"] / self.g_eff(p)

    def discrepancy(self) -> dict:
        """Largest gaps (over ``d``) between the mass-centre curves on the DEM's time grid."""
        dem, p = self.dem_series(), self.run["params"]
        out = {}
        if dem is None or p is None:
            return out
        t, ybar = dem["t"], dem["ybar"]
        for kind in ("reduced", "hard_ball"):
            other = self.run.get(kind)
            if other is not None and other.t is not None and len(t):
                inside = t <= other.t[-1]
                z = np.interp(t[inside], other.t, other.ybar)
                out[kind] = float(np.max(np.abs(ybar[inside] - z)) / p.d) if inside.any() else None
        if dem.get("positions") is not None and len(t):
            out["N y_1"] = float(np.max(np.abs(p.N * dem["positions"][:, 0] - ybar)) / p.d)
        return out

    def csv(self) -> str:
        """The current DEM run as CSV (``t`` in s, heights over ``d``), or the map orbit."""
        dem, p = self.dem_series(), self.run["params"]
        lines = [f"# tapcolumn {self.scene}: " + ", ".join(
            f"{k}={v}" for k, v in (p.values() if p else {}).items())]
        if dem is not None:
            cols = {"t_s": dem["t"], "ybar_over_d": dem["ybar"] / p.d}
            if dem.get("positions") is not None:
                for i in range(dem["positions"].shape[1]):
                    cols[f"y{i + 1}_over_d"] = dem["positions"][:, i] / p.d
        elif self.map_data is not None:
            cols = {"theta": self.map_data["theta"], "v": self.map_data["v"]}
        else:
            cols = {}
        lines.append(",".join(cols))
        rows = np.column_stack(list(cols.values())) if cols else np.zeros((0, 0))
        lines += [",".join(f"{x:.9g}" for x in row) for row in rows]
        return "\n".join(lines) + "\n"

    def close(self) -> None:
        """The session is gone: stop the worker and drop the listeners."""
        self.runner.close()
        self.listeners.clear()
        self._idle.set()


def join_chunks(chunks) -> dict | None:
    """Concatenate the recorded arrays of a list of ``Result`` chunks."""
    if not chunks or chunks[0].t is None:
        return None
    out = {"t": np.concatenate([c.t for c in chunks]),
           "ybar": np.concatenate([c.ybar for c in chunks])}
    if chunks[0].positions is not None:
        out["positions"] = np.concatenate([c.positions for c in chunks])
    return out
