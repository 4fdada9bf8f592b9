"""The explorer under a classroom's load (issue 7): one compute pool, limits, a stats route, and
the launcher that serves on localhost unless told otherwise.

No Panel here (the stats route is a plain Tornado handler), so ``compute`` can import it.

Compute.  Every session's run is a job in one process-wide thread pool, but a job only computes
while it holds one of ``WORKERS`` compute slots (default ``os.cpu_count()``: the numba kernels
release the GIL, so more would only slow every session down).  Slots are taken per tap chunk and
handed on first-come first-served, so thirty sessions interleave tap by tap instead of queueing
behind each other's whole runs; a job superseded while it waits passes its slot on unused.

Limits (server-start settings; ``panel serve app/explorer.py --args ...`` wins over the
environment, which wins over the default):

- ``--max-sphere-taps`` / ``TAPCOLUMN_MAX_SPHERE_TAPS`` (40000): the largest ``N x taps`` of a run.
- ``--max-taps`` / ``TAPCOLUMN_MAX_TAPS`` (500): the most taps of a run.
- ``--max-sphere-steps`` / ``TAPCOLUMN_MAX_SPHERE_STEPS`` (1e10): the largest ``N x taps x T/dt``
  of a DEM run, about 100 s of one core (a tiny ``d`` or soft ``K1`` makes the step tiny).
- ``TAPCOLUMN_WORKERS`` (``os.cpu_count()``; launcher ``--workers``): compute slots, read when
  the server starts.  ``TAPCOLUMN_JOB_THREADS`` (64): job threads, mostly waiting for a slot.

Launcher: ``python -m app.server`` runs ``panel serve app/explorer.py`` bound to 127.0.0.1;
``python -m app.server --lan 192.168.1.20`` opens it to a classroom network (see ``main``).
"""

from __future__ import annotations

import argparse
import gc
import ipaddress
import json
import os
import sys
import threading
import time
import weakref
from collections import Counter, deque
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _env_int(name: str, default: int, low: int = 1) -> int:
    raw = os.environ.get(name, str(default))
    try:
        value = int(raw)
    except ValueError:
        raise ValueError(f"{name}={raw!r} is not an integer") from None
    if value < low:
        raise ValueError(f"{name}={value} is outside the allowed range [{low}, inf)")
    return value


#: Compute slots: kernels running at once, process-wide.
WORKERS = _env_int("TAPCOLUMN_WORKERS", os.cpu_count() or 1)
#: Job threads: they mostly wait for a slot; the pool never grows past this.
JOB_THREADS = _env_int("TAPCOLUMN_JOB_THREADS", 64)
POOL = ThreadPoolExecutor(max_workers=JOB_THREADS, thread_name_prefix="tapcolumn")


class FairGate:
    """``permits`` compute slots handed out in arrival order (no barging: a releasing thread
    gives its slot straight to the longest waiter, so one session cannot starve the others).

    A run's first chunk (``first=True``) goes before every later chunk: a student who just
    released a slider waits for the slot behind other first taps only, not behind the rest of
    thirty runs already streaming.
    """

    def __init__(self, permits: int):
        self.permits = permits
        self._free = permits
        self._first: deque[threading.Event] = deque()
        self._queue: deque[threading.Event] = deque()
        self._lock = threading.Lock()

    @property
    def busy(self) -> int:
        return self.permits - self._free

    @property
    def waiting(self) -> int:
        return len(self._first) + len(self._queue)

    @contextmanager
    def slot(self, first: bool = False):
        with self._lock:
            turn = None
            ahead = self._first if first else self._first or self._queue
            if self._free and not ahead:
                self._free -= 1
            else:
                turn = threading.Event()
                (self._first if first else self._queue).append(turn)
        if turn is not None:
            turn.wait()
        try:
            yield
        finally:
            with self._lock:
                if self._first:
                    self._first.popleft().set()
                elif self._queue:
                    self._queue.popleft().set()
                else:
                    self._free += 1


GATE = FairGate(WORKERS)
#: numba-parallel kernels (the impact map's) run one at a time: the workqueue threading layer
#: does not take concurrent launches from several threads. Held only around a kernel call
#: (never while waiting for a compute slot), as the event loop takes it for a zoom.
PARALLEL = threading.Lock()


#: A job started within this many seconds of its session's previous one waits this long before
#: its first chunk: a slider stepped quickly (keyboard, autorepeat) computes only the last value.
SETTLE_S = 0.25  # 0.1 s let a 50-release burst through in pieces on a loaded machine
_LAST_START: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def settle(session, alive) -> bool:
    """Wait out a burst of ``session``'s submissions; ``False`` if this job was superseded."""
    now = time.monotonic()
    previous = _LAST_START.get(session)
    _LAST_START[session] = now
    if previous is not None and now - previous < SETTLE_S:
        time.sleep(SETTLE_S)
    return alive()


def gated(chunks, alive, session=None):
    """Iterate ``chunks`` (a model's per-tap generator) one compute slot per chunk; stop as soon
    as the job is superseded, without computing another chunk.  With ``session`` (any object
    with a weak reference, e.g. the session's runner) a burst of submissions is settled first."""
    if session is not None and not settle(session, alive):
        return
    it = iter(chunks)
    first = True
    while True:
        with GATE.slot(first):
            first = False
            if not alive():
                return
            try:
                chunk = next(it)
            except StopIteration:
                return
        yield chunk


def call_gated(alive, fn, *args, **kw):
    """``fn(*args, **kw)`` in a compute slot, or ``None`` if the job was superseded meanwhile."""
    with GATE.slot():
        return fn(*args, **kw) if alive() else None


# -- limits -------------------------------------------------------------------------------------
def limits(argv=None) -> dict:
    """The run limits from the environment, overridden by ``argv`` (``panel serve --args``)."""
    ap = argparse.ArgumentParser(prog="app/explorer.py", add_help=False)
    ap.add_argument("--max-sphere-taps", type=int,
                    default=_env_int("TAPCOLUMN_MAX_SPHERE_TAPS", 40000))
    ap.add_argument("--max-taps", type=int, default=_env_int("TAPCOLUMN_MAX_TAPS", 500))
    ap.add_argument("--max-sphere-steps", type=float,
                    default=float(os.environ.get("TAPCOLUMN_MAX_SPHERE_STEPS", "1e10")))
    args, unknown = ap.parse_known_args(argv)
    if unknown:
        raise ValueError(f"unknown explorer arguments {unknown}; known: --max-sphere-taps, "
                         "--max-taps, --max-sphere-steps")
    for name, value in vars(args).items():
        if not value >= 1:  # also refuses nan
            raise ValueError(f"--{name.replace('_', '-')} = {value} is outside the allowed "
                             "range [1, inf)")
    return vars(args)


#: The limits in force (``open_session`` re-reads them from ``panel serve --args``).
LIMITS = limits([])
_SESSIONS: weakref.WeakSet = weakref.WeakSet()


def run_cost(p, taps: int, dt: float) -> float:
    """A DEM run's work in sphere-steps, ``N x taps x T/dt``: what its time is proportional to
    (about 10 ns each on one core here); ``N x taps`` alone misses a small ``d`` or a soft ``K1``,
    whose step is tiny."""
    return p.N * taps * p.T / dt


def check_cost(state, p) -> str | None:
    """What is wrong with the DEM run ``state`` is about to start, or ``None``."""
    if "dem" not in state.needs():
        return None
    runs = 2 if "fig5" in state.scene_obj.panels else 1  # Fig. 5 runs two columns
    return _over_budget(runs * run_cost(p, state.taps, state.dt(p)),
                        "this run needs N x taps x steps per tap", "lower N or taps, or raise "
                        "d, K1 or f")


def check_diagram_cost(p, taps: int, dt: float) -> str | None:
    """What is wrong with a DEM orbit diagram of ``taps`` taps in all, or ``None``."""
    return _over_budget(run_cost(p, taps, dt), f"the DEM diagram needs {taps} taps of N = {p.N}",
                        "lower N, or use the reduced model's diagram")


def _over_budget(cost: float, what: str, advice: str) -> str | None:
    budget = LIMITS["max_sphere_steps"]
    if cost > budget:
        return (f"{what} = {cost:.3g} sphere-steps, over this server's budget of {budget:.3g} "
                f"(TAPCOLUMN_MAX_SPHERE_STEPS): {advice}")
    return None


def open_session(state) -> None:
    """A new session: apply the server's limits to the state module and count the session."""
    from . import state as state_module  # state imports compute, which imports this module

    lim = limits(sys.argv[1:])  # bokeh sets sys.argv to the --args while the script runs
    LIMITS.update(lim)
    state_module.MAX_SPHERE_TAPS = lim["max_sphere_taps"]
    state_module.MAX_TAPS = lim["max_taps"]
    _SESSIONS.add(state)


# -- stats route (``panel serve --plugins app.server``) ------------------------------------------
def stats(tornado_app=None) -> dict:
    """What a leak check needs: sessions, their states still in memory, jobs, slots, threads."""
    gc.collect()
    states = list(_SESSIONS)
    threads = threading.enumerate()
    out = {
        "states_alive": len(states),
        "sessions_open": sum(not s.runner.closed for s in states),
        "jobs_active": sum(s.runner.active for s in states),
        "slots_busy": GATE.busy, "slots_waiting": GATE.waiting, "workers": WORKERS,
        "threads": len(threads),
        "job_threads": sum(t.name.startswith("tapcolumn") for t in threads),
        "rss_kb": _rss_kb(),
        # per session: only what identifies it in a test (N) and what it ran, no parameters
        "sessions": [{"N": s.N, "closed": s.runner.closed, "calls": dict(s.calls),
                      "first_tap_s": list(s.first_tap_s),
                      "first_tap_sent_s": list(s.first_tap_sent_s),
                      "held_by": _holders(s, states) if s.runner.closed else []}
                     for s in states],
    }
    if tornado_app is not None:
        contexts = getattr(tornado_app, "_applications", {}).values()
        sessions = [s for ctx in contexts for s in ctx.sessions]
        out["bokeh_sessions"] = len(sessions)
        out["session_callbacks"] = sum(len(s.document.session_callbacks) for s in sessions)
    return out


def _holders(obj, ignore) -> list[str]:
    """The types of what still refers to a closed session's state (to find a leak)."""
    return sorted({type(r).__qualname__ for r in gc.get_referrers(obj) if r is not ignore})


def _malloc_trim() -> None:
    """glibc's ``malloc_trim(0)``: freed heap pages go back to the OS (elsewhere: nothing)."""
    import ctypes
    import ctypes.util

    gc.collect()
    name = ctypes.util.find_library("c")
    if name:
        libc = ctypes.CDLL(name)
        if hasattr(libc, "malloc_trim"):
            libc.malloc_trim(0)


def _rss_kb() -> int:
    with open("/proc/self/status") as fh:
        return next(int(line.split()[1]) for line in fh if line.startswith("VmRSS:"))


def _routes():
    from tornado.web import RequestHandler

    class StatsHandler(RequestHandler):
        def get(self):
            self.set_header("Content-Type", "application/json")
            if self.get_argument("trim", None):  # ?trim=1: hand freed heap back to the OS
                _malloc_trim()  # first, so that RSS counts live memory, not the allocator's
            out = stats(self.application)
            if self.get_argument("types", None):  # ?types=1: live objects by type (leak hunts)
                counts = Counter(type(o).__qualname__ for o in gc.get_objects())
                out["top_types"] = counts.most_common(40)
            self.write(json.dumps(out))

    return [("/tapcolumn-stats", StatsHandler)]


ROUTES = _routes()


# -- launcher -----------------------------------------------------------------------------------
def serve_command(argv=None) -> list[str]:
    """The ``panel serve`` command line for the launcher's arguments."""
    ap = argparse.ArgumentParser(prog="python -m app.server", description=main.__doc__)
    ap.add_argument("--port", type=int, default=5006)
    ap.add_argument("--lan", metavar="HOST",
                    help="serve a classroom network: listen on every interface and accept "
                         "pages loaded from http://HOST:PORT (HOST: this machine's LAN address "
                         "or name)")
    ap.add_argument("--max-sphere-taps", type=int)
    ap.add_argument("--max-taps", type=int)
    ap.add_argument("--max-sphere-steps", type=float)
    ap.add_argument("--workers", type=int, help="compute slots (default: the machine's cores)")
    ap.add_argument("--stats", action="store_true", help="serve /tapcolumn-stats (leak checks)")
    args = ap.parse_args(argv)
    origins = [f"127.0.0.1:{args.port}", f"localhost:{args.port}"]
    address = "127.0.0.1"
    if args.lan:
        ip = _as_ip(args.lan)
        if ip is not None and ip.is_loopback:
            raise SystemExit("--lan wants this machine's network address, not 127.0.0.1")
        address, origins = "0.0.0.0", [*origins, f"{args.lan}:{args.port}"]
    cmd = [sys.executable, "-m", "panel", "serve", "app/explorer.py", "--address", address,
           "--port", str(args.port), "--num-procs", "1"]
    for origin in origins:
        cmd += ["--allow-websocket-origin", origin]
    if args.stats:
        cmd += ["--plugins", "app.server"]
    ap_limits = ("max_sphere_taps", "max_taps", "max_sphere_steps")
    extra = [f"--{k.replace('_', '-')}={v}" for k in ap_limits
             if (v := getattr(args, k)) is not None]
    if extra:
        limits(extra)  # refuse bad limits before the server starts
        cmd += ["--args", *extra]
    if args.workers is not None:
        os.environ["TAPCOLUMN_WORKERS"] = str(args.workers)
        _env_int("TAPCOLUMN_WORKERS", 1)
    return cmd


def _as_ip(host: str):
    try:
        return ipaddress.ip_address(host)
    except ValueError:
        return None  # a host name


def main(argv=None) -> None:
    """Serve the explorer: on 127.0.0.1 by default, on a classroom network with ``--lan``."""
    cmd = serve_command(argv)
    print(" ".join(cmd), flush=True)
    os.chdir(ROOT)
    os.execv(cmd[0], cmd)


if __name__ == "__main__":
    main()
