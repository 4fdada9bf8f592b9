"""The map orbit and the orbit diagram: cached while only their axis parameter moves, zoomed at
full resolution, clicked to set a parameter, and a simulated model's diagram filling in."""

from __future__ import annotations

import numpy as np
import pytest

from app.diagrams import BIF_VALUES
from app.events import Diagram
from app.limits import Limits
from app.scenes import SCENES
from app.session import Session
from app.state import BIF_MODELS


def started(**values) -> Session:
    s = Session(**values)
    s.start()
    assert s.wait_idle(120)
    return s


def test_click_on_the_diagram_sets_the_parameter_and_the_marker_follows():
    s = started(scene="Period-doubling route")
    s.diagrams.set_from_click(3.0)  # gamma axis: a/d follows from gamma's definition (eq. 13)
    assert s.wait_idle(60)  # the diagram is updated by the run's worker
    assert s.state.column_params().gamma == pytest.approx(3.0, rel=1e-3)
    assert s.diagrams.bif_data.marker == pytest.approx(s.state.column_params().gamma)
    s.state.bif_axis = "f"
    s.diagrams.set_from_click(12.5)
    assert s.wait_idle(60)
    assert s.state.f == 12.5 and s.diagrams.bif_data.marker == 12.5
    s.close()


def test_bifurcation_recomputed_on_e_and_tau_r_not_on_its_own_axis():
    s = started(scene="Period-doubling route")
    n = s.calls["bifurcation"]
    s.state.a_over_d = 0.15  # only the marker moves
    assert s.wait_idle(60) and s.calls["bifurcation"] == n
    s.state.e = 0.9
    assert s.wait_idle(60) and s.calls["bifurcation"] == n + 1
    s.state.tau_r = 0.3
    assert s.wait_idle(60) and s.calls["bifurcation"] == n + 2
    s.close()


def test_zooming_recomputes_the_box_at_full_resolution():
    s = started(scene="Period-doubling route")
    n = s.calls["bifurcation"]
    s.diagrams.zoom(10.0, 12.0)
    assert s.calls["bifurcation"] == n + 1
    x = np.unique(s.diagrams.bif_data.x)
    assert len(x) == BIF_VALUES and x[0] == 10.0 and x[-1] == 12.0  # all inside the box
    s.diagrams.zoom(None)  # reset: the scene's range again
    assert s.diagrams.bif_data.range == SCENES["Period-doubling route"].diagram_range
    assert s.calls["bifurcation"] == n + 2
    s.close()


@pytest.mark.parametrize("e, a_over_d", [(0.95, 0.3), (0.97, 0.5)])
def test_a_locked_map_orbit_reads_periodic(e, a_over_d):
    """Relaunched from rest (lambda = -inf), the map's orbit repeats exactly from then on; at
    these parameters its period (133, 39) is beyond classify's usual 32."""
    s = started(scene="Period-doubling route", e=e, a_over_d=a_over_d)
    data = s.diagrams.map_data
    assert data.lyapunov == -np.inf and data.period.kind == "periodic"
    p = data.period.period
    assert p > 32
    np.testing.assert_allclose(data.v[-p:], data.v[-2 * p:-p], rtol=1e-9)  # it repeats
    s.close()


def test_the_reduced_models_diagram_fills_in_and_is_tapcores_orbit_diagram():
    """The diagram of the reduced model arrives column by column, and its points are those of
    ``tapcore.analysis.orbit_diagram`` (continued from value to value) at the same values."""
    from tapcore.analysis import orbit_diagram

    s = Session(scene="Period-doubling route", bif_model="reduced")
    seen = []
    s.outbox.listeners.append(lambda ev: seen.append(ev.filled) if isinstance(ev, Diagram)
                              else None)
    s.start()
    assert s.wait_idle(120)
    _, n, transient, keep = BIF_MODELS["reduced"]
    data = s.diagrams.bif_data
    assert data.model == "reduced" and data.filled == (n, n)
    assert 1 < len(seen) <= n and seen == sorted(seen)  # it filled in, in several messages
    x = np.unique(data.x)
    assert len(x) == n and len(data.v) == n * keep
    p = s.state.column_params()
    a = x / s.state.map_gamma(p.copy(a_over_d=1.0))  # the gamma axis is a/d scaled (eq. 13)
    ref = orbit_diagram("reduced", "a_over_d", a, base=p, transient=transient, keep=keep,
                        continuation=True)
    np.testing.assert_allclose(data.v, ref.samples[:, :, 0].ravel(), rtol=1e-12)
    assert s.calls["bifurcation_reduced"] == 1 and s.calls["dem"] == 0
    s.state.a_over_d = 0.2  # only the marker moves: not recomputed
    assert s.wait_idle(60) and s.calls["bifurcation_reduced"] == 1
    assert s.diagrams.bif_data.marker == pytest.approx(s.state.column_params().gamma)
    s.close()


def test_a_dem_diagram_over_the_step_budget_is_refused_with_a_message():
    s = started(limits=Limits(max_sphere_steps=1e6), scene="Period-doubling route",
                bif_model="DEM", N=5)
    assert "DEM diagram needs" in s.state.message and "budget of 1e+06" in s.state.message
    assert s.calls["bifurcation_dem"] == 0 and s.calls["map"] == 1  # the map still ran
    s.close()
