"""The stand-in models that ``tests/apps/failing_reduced.py`` serves: a reduced model that fails
at once.  They live here, not in the served script, whose globals Bokeh clears when a session
ends (``tests/test_app_rooms.py``)."""

from app.models import Models
from tapcore.errors import SimulationError


class FailingReduced(Models):
    def simulate(self, kind, p, taps, **kw):
        if kind == "reduced":
            raise SimulationError("reduced: the ball passed through the floor at t = 0.0123 s")
        return super().simulate(kind, p, taps, **kw)
