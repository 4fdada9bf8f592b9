"""tapcore.floor (eq. 1): every variant is the one pulse formula, with the jumps on the side
each integrator needs."""

import math

import numpy as np
import pytest

from tapcore import ColumnParams
from tapcore.floor import (
    floor_position,
    floor_state,
    pulse_at,
    pulse_end,
    segment_floor,
    step_floor,
    tap_floor,
    tap_floor_left,
    tap_segments,
)

P = ColumnParams(f=12.0, a_over_d=0.8, tau_r=0.05)
A, OMEGA, T = P.a, P.omega, P.T


def test_pulse_is_a_half_sine_and_its_derivatives():
    for u in np.linspace(0.0, P.pulse_duration, 7):
        y0, v0, acc0 = pulse_at(OMEGA * u, A, OMEGA)
        h = 1e-7
        assert y0 == pytest.approx(A * math.sin(OMEGA * u), abs=1e-15)
        num_v = (A * math.sin(OMEGA * (u + h)) - A * math.sin(OMEGA * (u - h))) / (2 * h)
        assert v0 == pytest.approx(num_v, rel=1e-6, abs=1e-9)
        assert acc0 == pytest.approx(-OMEGA**2 * y0, abs=1e-12)


def test_floor_state_repeats_every_T_and_rests_between_pulses():
    for t in (0.3 * P.pulse_duration, P.pulse_duration + 0.5 * P.tau_r):
        assert floor_state(t + 3 * T, A, OMEGA, T) == pytest.approx(floor_state(t, A, OMEGA, T))
    assert floor_state(P.pulse_duration + 1e-6, A, OMEGA, T) == (0.0, 0.0, 0.0)
    ts = np.linspace(0, 3 * T, 301)
    np.testing.assert_allclose(floor_position(ts, A, OMEGA, T),
                               [floor_state(t, A, OMEGA, T)[0] for t in ts], atol=1e-15)


def test_velocity_jumps_at_tap_start_and_end():
    # right-continuous at the start (0 -> a omega), left limit -a omega at the end
    assert floor_state(2 * T, A, OMEGA, T)[1] == pytest.approx(A * OMEGA)
    assert tap_floor(2 * T, 2, A, OMEGA, T)[1] == pytest.approx(A * OMEGA)
    assert tap_floor_left(2 * T, 2, A, OMEGA, T) == (0.0, 0.0, 0.0)
    t_end = pulse_end(2, OMEGA, T)
    assert tap_floor(t_end, 2, A, OMEGA, T) == (0.0, 0.0, 0.0)
    y0, v0, _ = tap_floor_left(t_end, 2, A, OMEGA, T)
    assert v0 == -A * OMEGA and abs(y0) < 1e-15 * A * 1e3


def test_step_floor_ends_the_pulse_on_its_left_limit_exactly():
    n = 37
    h = P.pulse_duration / n
    assert step_floor(True, n, n, h, A, OMEGA) == (0.0, -A * OMEGA)
    assert step_floor(True, 5, n, h, A, OMEGA) == pytest.approx(
        segment_floor(True, 5 * h, A, OMEGA)[:2])
    assert step_floor(False, 5, n, h, A, OMEGA) == (0.0, 0.0)
    assert segment_floor(False, 0.01, A, OMEGA) == (0.0, 0.0, 0.0)


def test_tap_segments_cover_one_period():
    (p1, a1, b1, l1), (p2, a2, b2, l2) = tap_segments(P)
    assert (p1, a1, b1, l1) == (True, 0.0, P.pulse_duration, P.pulse_duration)
    assert (p2, a2, b2, l2) == (False, P.pulse_duration, T, P.tau_r)
    assert len(tap_segments(P.copy(tau_r=0.0))) == 1
