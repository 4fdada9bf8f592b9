"""The explorer served with a reduced model that fails at once (a stand-in, as the headless
tests hand in): ``panel serve tests/apps/failing_reduced.py``."""

from app.explorer import serve_session
from app.models import Models
from tapcore.errors import SimulationError


class FailingReduced(Models):
    def simulate(self, kind, p, taps, **kw):
        if kind == "reduced":
            raise SimulationError("reduced: the ball passed through the floor at t = 0.0123 s")
        return super().simulate(kind, p, taps, **kw)


serve_session(models=FailingReduced()).servable()
