"""The outbox: events reach the views in order, a burst shares one event-loop callback, a
superseded run's events are dropped, a dropped callback does not stall the page."""

from __future__ import annotations

import asyncio
import sys
import threading
import time

import numpy as np
import pytest
from bokeh.document import Document
from bokeh.server.session import ServerSession
from tornado.ioloop import IOLoop

from app import events
from app.events import Outbox, Problem
from app.page import Explorer, _on_loop
from app.runs import SAMPLES_PER_TAP
from app.session import Session
from app.testing import wait_for


def test_a_superseded_runs_events_are_dropped_and_others_kept():
    gen = [1]
    box, got = Outbox(generation=lambda: gen[0]), []
    box.listeners.append(got.append)
    box.dispatch = lambda fn: None  # nothing delivered until drained by hand
    box.send(Problem("old run"), 1)
    gen[0] = 2
    box.send(Problem("new run"), 2)
    box.send(Problem("no run"))
    box.drain()
    assert [e.text for e in got] == ["new run", "no run"]


def test_held_events_go_with_the_next_flushed_one():
    box, handed = Outbox(), []
    box.dispatch = handed.append
    box.send(Problem("a"), flush=False)
    assert handed == []
    box.send(Problem("b"))
    box.send(Problem("c"))  # the drain on its way takes it along
    assert len(handed) == 1


def test_a_held_event_queued_before_a_drain_runs_waits_for_the_next_flushed_one():
    """A run's start (held) queued while the drain of the "computing" line is on its way goes
    with the run's first result, not with that line."""
    box, handed, got = Outbox(), [], []
    box.dispatch = handed.append
    box.listeners.append(got.append)
    box.send(Problem("asked"))
    box.send(Problem("run started"), flush=False)
    handed.pop()()
    assert [e.text for e in got] == ["asked"]
    box.send(Problem("first tap"))
    handed.pop()()
    assert [e.text for e in got] == ["asked", "run started", "first tap"]


def test_chunks_stay_in_time_order_and_share_event_loop_callbacks():
    """A served page's drains run later, on the event loop (here: a slow loop thread that runs
    what is queued newest first). The plotted run stays in time order, and the run's events
    share a few callbacks instead of one each."""
    s = Session(scene="Fig. 1", taps=6, N=4)
    ex = Explorer(s)
    pending, stop, ran = [], threading.Event(), [0]

    def slow_loop():
        while not stop.is_set():
            time.sleep(0.05)
            batch = [pending.pop() for _ in range(len(pending))]  # newest first
            for fn in batch:
                fn()
                ran[0] += 1

    s.outbox.dispatch = pending.append
    loop = threading.Thread(target=slow_loop)
    loop.start()
    try:
        s.start()
        assert s.wait_idle(120)
        assert wait_for(lambda: not pending and not s.outbox._queue, 30.0)
    finally:
        stop.set()
        loop.join()
    lines = ex.views["column"].sources["lines"]
    t = np.array(lines.data["t"])
    assert lines.tags[0] == 6 and len(s.record.dem_series()["t"]) >= 6 * SAMPLES_PER_TAP
    assert np.all(np.diff(t) > 0)
    sent = 2 + 6 + 1  # asked, run start, 6 taps, run done (Fig. 1 shows the column only)
    assert 1 <= ran[0] < sent, ran[0]
    s.close()


def test_a_lost_event_loop_callback_does_not_stall_the_page(monkeypatch):
    """The event loop drops the first drain it is handed: the run's events still arrive (the
    drain is dispatched again once ``DRAIN_LOST_S`` has passed)."""
    monkeypatch.setattr(events, "DRAIN_LOST_S", 0.2)
    monkeypatch.setattr(events, "BACKPRESSURE_S", 0.3)
    s = Session(scene="Fig. 1", taps=3, N=4)
    ex = Explorer(s)
    handed = []

    def lossy(fn):
        handed.append(fn)
        if len(handed) > 1:
            fn()

    s.outbox.dispatch = lossy
    s.start()
    assert s.wait_idle(120)
    assert wait_for(lambda: ex.views["column"].sources["lines"].tags[0] >= 3, 30)
    assert len(handed) >= 2
    s.close()


@pytest.mark.slow
def test_drains_handed_over_by_a_worker_all_run_while_the_loop_holds_the_document():
    """``_on_loop`` called from a worker while the session's loop holds and releases the
    document (as every drain does): every drain runs.  Bokeh's ``add_next_tick_callback``
    called from the worker itself loses some: its notice to the session is a document event,
    appended to the held events while the loop's release is taking them."""
    box, ready, stop = {}, threading.Event(), threading.Event()

    def serve():
        asyncio.set_event_loop(asyncio.new_event_loop())
        box["loop"] = IOLoop.current()
        box["loop"].add_callback(ready.set)
        box["loop"].start()

    threading.Thread(target=serve, daemon=True).start()
    assert ready.wait(10)
    loop, doc = box["loop"], Document()
    session = ServerSession("drains", doc, io_loop=loop)

    def churn():  # the loop's own holds, released again and again
        for _ in range(20):
            doc.hold("combine")
            doc.unhold()
        if not stop.is_set():
            loop.add_callback(churn)

    ran, n = [], 20000
    loop.add_callback(churn)
    switch = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)  # the worker and the loop interleave within a few bytecodes
    try:
        for _ in range(n):
            _on_loop(loop, doc, lambda: ran.append(1))
    finally:
        sys.setswitchinterval(switch)
    try:
        assert wait_for(lambda: len(ran) == n, 60), f"{n - len(ran)} of {n} drains never ran"
    finally:
        stop.set()
        session.destroy()
        loop.add_callback(loop.stop)
