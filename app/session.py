"""One explorer session without its page: controls, outbox, runs and diagrams, wired."""

from __future__ import annotations

from collections import Counter

from .diagrams import Diagrams
from .events import Outbox, Problem
from .limits import Limits
from .models import Models
from .runs import Runs
from .state import ExplorerState
from .workers import Runner


class Session:
    """What one page (or one headless test) works with.

    ``limits`` are the server's, ``models`` tapcore's (a test may hand in stand-ins), ``runner``
    the session's job runner; the other keywords are control values.
    """

    def __init__(self, limits: Limits | None = None, models: Models | None = None,
                 runner: Runner | None = None, **values):
        self.state = ExplorerState(limits=limits, models=models, **values)
        self.runner = Runner() if runner is None else runner
        self.calls: Counter = Counter()  # how often each model ran: what a scene computes
        self.outbox = Outbox(generation=lambda: self.runner.generation)
        self.outbox.listeners.append(self._on_problem)
        self.diagrams = Diagrams(self.state, self.outbox, self.calls, rerun=self.refresh)
        self.runs = Runs(self.state, self.outbox, self.diagrams, self.runner, self.calls)

    @property
    def record(self):
        return self.runs.record

    def refresh(self) -> None:
        self.runs.refresh()

    def start(self) -> None:
        self.runs.start()

    def wait_idle(self, timeout=60.0) -> bool:
        return self.runs.wait_idle(timeout)

    def _on_problem(self, event) -> None:
        if isinstance(event, Problem):
            self.state.message = event.text

    def close(self) -> None:
        """The session is gone: stop its runs and drop its views."""
        self.runs.close()
        self.outbox.close()
