"""The stats route (``panel serve app/explorer.py --plugins app.stats``): what a leak or load
check needs to know about the server's sessions, jobs, slots, threads and memory, as JSON at
``/tapcolumn-stats``.  It shows no parameters and no files."""

from __future__ import annotations

import ctypes
import ctypes.util
import gc
import json
import threading
import weakref
from collections import Counter

import psutil

from .workers import GATE, WORKERS

_SESSIONS: weakref.WeakSet = weakref.WeakSet()


def register(session) -> None:
    """Count ``session`` in the stats while it is alive."""
    _SESSIONS.add(session)


def stats(tornado_app=None) -> dict:
    """Sessions, their states still in memory, jobs, slots, threads and the server's RSS."""
    gc.collect()
    sessions = list(_SESSIONS)
    threads = threading.enumerate()
    out = {
        "states_alive": len(sessions),
        "sessions_open": sum(not s.runner.closed for s in sessions),
        "jobs_active": sum(s.runner.active for s in sessions),
        "slots_busy": GATE.busy, "slots_waiting": GATE.waiting, "workers": WORKERS,
        "threads": len(threads),
        "job_threads": sum(t.name.startswith("tapcolumn") for t in threads),
        "rss_kb": psutil.Process().memory_info().rss // 1024,
        # per session: only what identifies it in a test (N) and what it ran, no parameters
        "sessions": [{"N": s.state.N, "closed": s.runner.closed, "calls": dict(s.calls),
                      "first_tap_s": list(s.outbox.clock.drained),
                      "first_tap_sent_s": list(s.outbox.clock.sent),
                      "held_by": _holders(s, sessions) if s.runner.closed else []}
                     for s in sessions],
    }
    if tornado_app is not None:
        contexts = getattr(tornado_app, "_applications", {}).values()
        docs = [s for ctx in contexts for s in ctx.sessions]
        out["bokeh_sessions"] = len(docs)
        out["session_callbacks"] = sum(len(s.document.session_callbacks) for s in docs)
    return out


def _holders(obj, ignore) -> list[str]:
    """The types of what still refers to a closed session (to find a leak)."""
    return sorted({type(r).__qualname__ for r in gc.get_referrers(obj) if r is not ignore})


def malloc_trim() -> None:
    """glibc's ``malloc_trim(0)``: freed heap pages go back to the OS (elsewhere: nothing)."""
    gc.collect()
    name = ctypes.util.find_library("c")
    if name:
        libc = ctypes.CDLL(name)
        if hasattr(libc, "malloc_trim"):
            libc.malloc_trim(0)


def _routes():
    from tornado.web import RequestHandler

    class StatsHandler(RequestHandler):
        def get(self):
            self.set_header("Content-Type", "application/json")
            if self.get_argument("trim", None):  # ?trim=1: hand freed heap back to the OS
                malloc_trim()  # first, so that RSS counts live memory, not the allocator's
            out = stats(self.application)
            if self.get_argument("types", None):  # ?types=1: live objects by type (leak hunts)
                counts = Counter(type(o).__qualname__ for o in gc.get_objects())
                out["top_types"] = counts.most_common(40)
            self.write(json.dumps(out))

    return [("/tapcolumn-stats", StatsHandler)]


#: Bokeh's plugin hook: ``--plugins app.stats`` serves these routes.
ROUTES = _routes()
