"""What a session's runs tell its views: typed events, and the outbox that delivers them.

Runs compute in worker threads; the views (Bokeh models) may only be touched on the session's
event loop.  ``Outbox.send`` queues an event and hands the outbox's ``drain`` to ``dispatch``
(served: the document's next-tick callback, with the page's changes held and sent as one
message; headless: called at once).  One drain delivers every event queued by then, in order,
so a burst of events costs the loop one callback, not one each.  A run's events carry its
generation: a drain drops those of a superseded run.
"""

from __future__ import annotations

import collections
import logging
import threading
import time
from dataclasses import dataclass, field
from typing import Any

from tapcore import ColumnParams
from tapcore.result import Result

log = logging.getLogger(__name__)

#: A streamed run's later chunks reach the page at most this often (held chunks go together).
CHUNK_INTERVAL_S = 0.15
#: A drain dispatched this long ago and not yet run is dispatched again (a second drain is
#: harmless: it finds the queue empty), so a page cannot stall on a callback the loop dropped.
DRAIN_LOST_S = 5.0
#: A streaming run waits at most this long for its page's last drain (backpressure).
BACKPRESSURE_S = 10.0


@dataclass(frozen=True)
class RunStarted:
    params: ColumnParams
    taps: int
    positions: bool  # whether the DEM records every sphere (the column plot)
    ybar0: float = float("nan")  # the mass centre at rest, where every run starts (m)
    fig5: bool = False  # the scene's Fig. 5 pair of runs (no other panel's)


@dataclass(frozen=True)
class DemTap:
    chunk: Result


@dataclass(frozen=True)
class RefTap:
    """A tap of the reference run (the scene's second column, beside the first)."""

    chunk: Result


@dataclass(frozen=True)
class Fig5Taps:
    chunks: dict  # "f" and "f2" -> one tap's Result each


@dataclass(frozen=True)
class Fig5Classes:
    """The period class of each Fig. 5 run's tap samples after its first ``transient`` taps:
    ``(strict, within atol)`` per run, ``atol`` in d (``tapcore.analysis.classify_taps``)."""

    classes: dict  # "f" and "f2" -> (Classification, Classification); {}: too few taps
    transient: int
    atol: float
    needs: int = 0  # with no classes: the taps a class needs


@dataclass(frozen=True)
class ModelRun:
    kind: str  # a name of runs.LIGHT
    result: Result


@dataclass(frozen=True)
class BranchOrbit:
    """The map's period-1 branch at the current parameter (``app.branches``): where along the
    diagram's axis it was started and ended, and (``None`` if it does not reach here) its
    iterates, period and largest exponent."""

    axis: str
    start: float | None
    ends: dict
    theta: Any = None
    v: Any = None
    period: Any = None  # tapcore.analysis.Classification
    lyapunov: float | None = None


@dataclass(frozen=True)
class MapOrbit:
    """The map at the current parameters: from rest at a tap start (the physical start), its
    last iterates ``theta``, ``v`` with their period and exponent and the taps one period spans;
    ``run`` the same start over the run's taps (an ``app.branches.Walk``); ``branch`` the
    period-1 branch; ``column_ball`` the column closure's ball (``tapcore.closures.Ball``: its
    gravity, restitutions and map parameter) where the scene runs that closure."""

    theta: Any
    v: Any
    gamma: float
    omega_T: float
    e: float
    period: Any  # tapcore.analysis.Classification
    lyapunov: float
    cycle_taps: float | None = None
    run: Any = None
    branch: BranchOrbit | None = None
    column_ball: Any = None


@dataclass(frozen=True)
class Diagram:
    """Orbit-diagram points ``(x, v)`` over ``range`` on ``axis``; ``filled`` = (done, of) for a
    simulated model's diagram that fills in, ``None`` for the map's."""

    x: Any
    v: Any
    range: tuple
    axis: str
    mode: str
    marker: float
    model: str
    filled: tuple | None = None
    branch: Any = None  # the map's period-1 branch over the range (``app.branches.Branch``)


@dataclass(frozen=True)
class RunDone:
    calls: dict


@dataclass(frozen=True)
class Problem:
    text: str


@dataclass(frozen=True)
class Asked:
    """A control changed: the plots shown are stale until the new run's first result."""


@dataclass(frozen=True)
class Progress:
    """What the run computes now ("reduced model"), for the status line."""

    text: str


@dataclass(frozen=True)
class ModelFailed:
    """One model (``kind``: "dem", "reduced", "hard_ball", "map", "bifurcation") could not
    finish; ``text`` says why in plain words.  Its panels say so; the others go on."""

    kind: str
    text: str


@dataclass
class FirstTapClock:
    """Seconds from a refresh to its run's first DEM tap handed to the views (``drained``) and
    written to the page's socket (``sent``): the load script prints them beside the page's."""

    drained: collections.deque = field(default_factory=lambda: collections.deque(maxlen=100))
    sent: collections.deque = field(default_factory=lambda: collections.deque(maxlen=100))
    _asked: tuple | None = None  # (generation, monotonic time of its refresh)
    _sending: float | None = None

    def asked(self, gen: int, at: float) -> None:
        self._asked = (gen, at)

    def delivered(self, gen: int) -> None:
        if self._asked and self._asked[0] == gen:
            self.drained.append(time.monotonic() - self._asked[1])
            self._sending, self._asked = self._asked[1], None

    def written(self) -> None:
        if self._sending is not None:
            self.sent.append(time.monotonic() - self._sending)
            self._sending = None


class Outbox:
    """A session's events, from its runs (any thread) to its views (the event loop)."""

    def __init__(self, generation=lambda: None):
        self.listeners: list = []
        self.generation = generation  # the current run's; older runs' events are dropped
        self.dispatch = self._serial  # served: replaced by the document's next-tick callback
        self.clock = FirstTapClock()
        self._queue: collections.deque = collections.deque()
        self._lock = threading.Lock()
        self._serial_lock = threading.RLock()
        self._scheduled_at = None  # when the drain on its way was dispatched
        self._flushed = 0.0  # when the last drain was dispatched
        self._delivered = threading.Event()
        self._delivered.set()

    def send(self, event, gen: int | None = None, flush: bool = True) -> None:
        """Queue ``event`` (of run ``gen``, or of none); with ``flush`` see that a drain comes.

        ``flush=False`` only queues: the next flushed event takes it along, and both reach the
        page in one message (a drain already on its way leaves it for the next: a run's start,
        which clears the plots, is drawn with its first result, not with the "computing" line).
        """
        with self._lock:
            self._queue.append((event, gen, flush))
            on_its_way = self._scheduled_at is not None and \
                time.monotonic() - self._scheduled_at < DRAIN_LOST_S
            if on_its_way or not flush:
                return
            self._scheduled_at = self._flushed = time.monotonic()
            self._delivered.clear()
        self.dispatch(self.drain)

    def send_chunk(self, event, gen: int, first: bool) -> None:
        """A streamed run's chunk: the first at once, later ones at most every
        ``CHUNK_INTERVAL_S`` (the chunks between go together, so thirty pages redraw a few
        times per run, not once per tap).  Then, backpressure: the run waits (holding no compute
        slot) until the event loop runs the page's last drain, instead of piling up chunks the
        loop cannot send."""
        due = first or time.monotonic() - self._flushed >= CHUNK_INTERVAL_S
        self.send(event, gen, flush=due)
        self._delivered.wait(BACKPRESSURE_S)

    def drain(self) -> None:
        """Deliver the queued events of a current run to every listener, in order, up to the
        last flushed one (those after it wait for the next)."""
        with self._lock:
            self._scheduled_at = None  # an event queued from now on dispatches a drain
            upto = max((i + 1 for i, entry in enumerate(self._queue) if entry[2]), default=0)
            events = [self._queue.popleft()[:2] for _ in range(upto)]
        self._delivered.set()  # the run may compute its next chunk while these are delivered
        for event, gen in events:
            if gen is not None and gen != self.generation():
                continue  # a newer run superseded this one
            if isinstance(event, DemTap):
                self.clock.delivered(gen)
            for fn in list(self.listeners):
                try:
                    fn(event)
                except Exception as exc:  # one broken view must not silence the others
                    log.exception("view failed on %s", type(event).__name__)
                    self.send(Problem(f"display error on {type(event).__name__}: "
                                      f"{type(exc).__name__}: {exc}"))

    def _serial(self, fn) -> None:
        """Headless delivery: at once, one drain at a time (the worker and the caller may both
        send); a served page's drains are serial on its event loop."""
        with self._serial_lock:
            fn()

    def close(self) -> None:
        self.listeners.clear()
        self._delivered.set()
