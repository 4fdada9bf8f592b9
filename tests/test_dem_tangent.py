"""The exact DEM's tangent dynamics (tapcore.dem_exact.ExactTrajectory's vectors) and the
Lyapunov exponents computed from them (lyapunov(..., method='tangent')): the derivative of the
flow against finite differences, a contact's analytic phase-area contraction, Benettin's finite
separations against the tangent, convergence and the exponent's sign at the paper's irregular
figures."""

import copy

import numpy as np
import pytest

from tapcore import ColumnParams
from tapcore.analysis import classify_taps
from tapcore.analysis.lyapunov import benettin, tangent
from tapcore.dem import dem_state, equilibrium, simulate_dem
from tapcore.dem_exact import ExactTrajectory, simulate_dem_exact


def _flat(state):
    return np.concatenate((state.y, state.v, state.a_max))


def _state(p, x, k):
    N = p.N
    return dem_state(p, x[:N], x[N:2 * N], k, x[2 * N:])


def _scales(p):
    N = p.N
    return np.concatenate((np.full(N, p.d), np.full(N, np.sqrt(p.g * p.d)), np.full(N, p.d)))


def _tap_map(p, state, vectors):
    """``(vectors a tap on, events)``: ``vectors`` (``3N x k`` in m, m/s, m) through one tap."""
    sc = _scales(p)[:, None]
    run = ExactTrajectory(p, state, vectors=vectors / sc)
    events = run.advance_tap()
    return run.vectors * sc, events


def test_the_tangent_is_the_derivative_of_the_tap_map():
    # Fig. 1, three spheres, one tap (pulse and rest, ~90 events): central differences of the
    # exact flow (error ~h^2) against the propagated tangent, each column of the 3N x 3N map
    p = ColumnParams(N=3)
    s = simulate_dem_exact(p, 3, record=()).final_state
    x0, sc = _flat(s), _scales(p)
    w, events = _tap_map(p, copy.deepcopy(s), np.diag(sc))
    assert events > 50
    h = 1e-5
    fd = np.empty_like(w)
    for j in range(x0.size):
        dx = np.zeros_like(x0)
        dx[j] = h * sc[j]
        ends = [_flat(simulate_dem_exact(p, 1, record=(), state=_state(p, x0 + s_ * dx, s.k))
                     .final_state) for s_ in (1, -1)]
        fd[:, j] = (ends[0] - ends[1]) / (2 * h)
    err = np.abs((fd - w) / sc[:, None]).max() / np.abs(w / sc[:, None]).max()
    assert err < 1e-6, err


@pytest.mark.parametrize("e", (0.5, 0.9, 1.0))
def test_a_floor_bounce_contracts_phase_area_by_e_squared(e):
    # A linear contact under no gravity on a still floor: the sphere leaves with -e v and a
    # position shift e times the incoming one, so the (y, v) Jacobian has determinant e^2; the
    # contact opens, so a_max's row is zero (it forgets).
    p = ColumnParams(N=1, e_f=e, g=1e-9, a_over_d=0.0, f=1000.0, tau_r=1e-3)
    s = dem_state(p, [p.r + 1e-5], [-0.1], 0, np.zeros(1))
    w, events = _tap_map(p, s, np.eye(3))
    assert events >= 3  # onset, turn, (force ends,) opening
    assert np.linalg.det(w[:2, :2]) == pytest.approx(e * e, rel=1e-9)
    np.testing.assert_array_equal(w[2], 0.0)


@pytest.mark.parametrize("e", (0.5, 0.95))
def test_a_pair_collision_contracts_phase_volume_by_e_squared(e):
    # Two free spheres colliding (far above the floor): the mass centre's motion is kept and
    # the relative motion contracts as a floor bounce does, so the 4 x 4 (y, v) Jacobian has
    # determinant e^2.
    p = ColumnParams(N=2, e_p=e, g=1e-9, a_over_d=0.0, f=1000.0, tau_r=1e-3)
    y = np.array([p.r + 0.1, p.r + 0.1 + p.d + 1e-5])
    s = dem_state(p, y, [0.1, -0.1], 0, np.zeros(2))
    w, _ = _tap_map(p, s, np.eye(6))
    J = w[:4, :4]
    assert abs(np.linalg.det(J)) == pytest.approx(e * e, rel=1e-9)
    assert abs(np.linalg.det(J)) < 1.0 or e == 1.0


def test_the_spectrum_of_a_column_on_fixed_branches_sums_to_zero():
    # Three spheres at rest on unloading lines (a_max 1% above the static overlaps), stirred
    # by 1e-7 m/s, floor still: no event in five taps, so the tap map is the flow of a linear
    # Hamiltonian system with a_max as constants, volume-preserving (Liouville): the whole QR
    # spectrum (9 exponents) sums to zero
    p = ColumnParams(N=3, a_over_d=0.0, tau_r=0.05)
    y, v = equilibrium(p)
    overlaps = np.concatenate(([p.r - y[0]], p.d - np.diff(y)))
    s = dem_state(p, y, v + 1e-7 * np.array([1.0, -2.0, 0.5]), 0, 1.01 * overlaps)
    assert simulate_dem_exact(p, 5, record=(), state=s).stats["events"] == 0
    lam = tangent("dem", p, n=5, transient=0, state=s, k=9, align=0, integrator="exact")
    assert len(lam.exponents) == 9 and max(lam.exponents) > 0.1
    assert abs(sum(lam.exponents)) < 1e-10


def test_directions_the_tap_map_forgets_have_exponent_minus_inf_and_the_rest_stay_finite():
    # A contact that opens forgets its a_max: that perturbation is mapped to zero, so the tap
    # map's Jacobian has rank below 3N, and a full spectrum ends in -inf, at most one per
    # contact (N of them).  The positions' and velocities' 2N exponents stay finite, and the
    # orbit is not "locked" (that is a tap map that forgets every direction)
    p = ColumnParams(N=3)
    lam = tangent("dem", p, n=3, transient=1, k=3 * p.N, integrator="exact")
    exps = np.array(lam.exponents)
    assert not lam.locked and len(exps) == 9
    assert np.isfinite(exps[:2 * p.N]).all() and 1 <= np.isneginf(exps).sum() <= p.N
    assert np.all(np.diff(exps[np.isfinite(exps)]) <= 0)


def test_benettin_on_the_exact_flow_agrees_with_the_tangent_at_every_separation():
    # Fig. 1 with three spheres (chaotic, ~150 events per tap): the exact integrator has no
    # step, so no ripple; Benettin's estimate stays on the tangent's from 1e-9 to 1e-4 d
    # (both from the same state after 20 taps)
    p = ColumnParams(N=3)
    lam = tangent("dem", p, n=40, transient=20, integrator="exact").largest
    assert lam > 0.5
    for delta0 in (1e-9, 1e-7, 1e-5, 1e-4):
        b = benettin("dem", p, n=40, transient=20, delta0=delta0, integrator="exact").largest
        assert b == pytest.approx(lam, rel=0.01), delta0


def test_a_run_in_pieces_is_the_run_and_its_state_round_trips():
    # Fig. 1 with three spheres (~90 events in this tap): pieces end at segment ends, so the
    # tap in 40 pieces ends where the unsplit run does, to round-off; tangent vectors leave the
    # orbit as it is.  (Where the contacts switch by the thousand, as at a/d = 0.1 with ~1800
    # events a tap, the chaos amplifies the round-off of a split within the tap.)
    p = ColumnParams(N=3)
    s = simulate_dem_exact(p, 3, record=()).final_state
    whole = simulate_dem_exact(p, 1, record=(), state=copy.deepcopy(s)).final_state
    split = ExactTrajectory(p, s, pieces=40)
    carrying = ExactTrajectory(p, s, pieces=40, vectors=np.eye(9)[:, :2])
    assert len(split.pieces) >= 40 and split.pieces[0][0] and not split.pieces[-1][0]
    for j in range(len(split.pieces)):
        split.advance(j)
        carrying.advance(j)
    assert split.k == s.k + 1
    x = split.state * ExactTrajectory.scales(p)
    np.testing.assert_allclose(x[:3] + p.r + p.d * np.arange(3), whole.y, rtol=0, atol=1e-14)
    np.testing.assert_allclose(x[3:6], whole.v, rtol=0, atol=1e-12)
    np.testing.assert_allclose(x[6:], whole.a_max, rtol=0, atol=1e-14)
    np.testing.assert_array_equal(carrying.state, split.state)
    split.state = x / ExactTrajectory.scales(p)
    np.testing.assert_array_equal(split.state * ExactTrajectory.scales(p), x)


def test_a_run_in_one_piece_a_segment_is_the_simulation_bit_for_bit():
    # Fig. 1 with three spheres, chaotic (~1.5 per tap): an ulp's difference would part the
    # orbits within taps, so the tangent once a tap follows the orbit that Benettin's
    # simulations do only if the two runs are one; vectors carried along leave it as it is
    p = ColumnParams(N=3)
    s = simulate_dem_exact(p, 3, record=()).final_state
    whole = simulate_dem_exact(p, 5, record=(), state=copy.deepcopy(s))
    run = ExactTrajectory(p, copy.deepcopy(s), vectors=np.eye(9)[:, :3])
    events = [run.advance_tap() for _ in range(5)]
    assert events == whole.stats["events_per_tap"] and run.k == s.k + 5
    end = whole.final_state
    np.testing.assert_array_equal(run.col.lattice + run.xi[:, 0], end.y)
    np.testing.assert_array_equal(run.vel[:, 0], end.v)
    np.testing.assert_array_equal(run.col.ST[1], end.a_max)


def _per_tap(running):
    n = np.arange(1, running.size + 1)
    return np.diff(np.concatenate(([0.0], running * n)))


def test_benettin_in_pieces_agrees_with_the_tangent_at_every_small_separation():
    # Fig. 1 with three spheres, 20 pull-backs a tap, along the same orbit as the tangent
    # (pieces), tap by tap: a ripple would shift every tap's growth (Verlet's is +5.4 a tap).
    # The median tap's growth agrees to 0.005 from 1e-9 to 1e-5 d (about the floor contact's
    # static overlap, N m g/K1 = 6.6e-6 d at N = 3).  A tap that stretches by e^10 takes a
    # separation out of its linear range within a piece, so the 40 taps' averages agree to 2%
    # at 1e-9 and 1e-7, 5% at 1e-5.  Pulled back once a tap, the previous test's Benettin
    # agrees with its own orbit's tangent to 1%
    p = ColumnParams(N=3)
    lam = tangent("dem", p, n=40, transient=20, integrator="exact", pieces=20)
    assert lam.largest > 0.5
    for delta0, rel in ((1e-9, 0.02), (1e-7, 0.02), (1e-5, 0.05)):
        b = benettin("dem", p, n=40, transient=20, delta0=delta0, integrator="exact",
                     pieces=20)
        assert np.median(np.abs(_per_tap(b.running) - _per_tap(lam.running))) < 0.005, delta0
        assert b.largest == pytest.approx(lam.largest, rel=rel), delta0


def test_a_column_whose_exponent_exceeds_the_pull_back_range_needs_pieces():
    # Fig. 2 at N = 20: the tangent exponent is ~40 per tap, more than a separation of 1e-9
    # can grow in a tap before it saturates (ln(1/1e-9) ~ 21): pulled back once a tap,
    # Benettin reads about half of it, and about ln(10) less for each decade of delta0; pulled
    # back 100 times a tap, it reads the tangent's
    p = ColumnParams(N=20, a_over_d=1.5, f=15.0)
    lam = tangent("dem", p, n=10, transient=10, integrator="exact", pieces=100).largest
    assert lam > 25
    once = [benettin("dem", p, n=10, transient=10, delta0=d, integrator="exact").largest
            for d in (1e-9, 1e-6)]
    assert once[0] < 0.7 * lam and once[0] - once[1] > 0.6 * np.log(1e3), (lam, once)
    many = benettin("dem", p, n=10, transient=10, delta0=1e-9, integrator="exact",
                    pieces=100).largest
    assert many == pytest.approx(lam, rel=0.05), (lam, many)


@pytest.mark.slow
@pytest.mark.parametrize("fig", [{"a_over_d": 1.5, "f": 15.0}, {"a_over_d": 1.0, "f": 30.0}])
def test_tangent_exponent_converges_and_is_positive_where_classify_says_chaotic(fig):
    # Figs. 2 and 4 at N = 20: classify_taps reads the tap samples as chaotic; the tangent
    # exponent over 200 and over 400 taps (the same run continued) differ by less than 5%
    # (over 40 and 80 taps they differ by 6-9%: a finite-time exponent fluctuates as 1/sqrt(n))
    p = ColumnParams(N=20, **fig)
    s = simulate_dem(p, 20, record=(), integrator="exact")
    samples = simulate_dem(p, 100, record=(), integrator="exact", state=s.final_state).tap_samples
    assert classify_taps("dem", p, samples).kind == "chaotic"
    run = tangent("dem", p, n=400, transient=0, state=s.final_state, integrator="exact").running
    assert run[-1] > 0
    assert abs(run[199] - run[399]) < 0.05 * abs(run[399]), (run[199], run[399])


def test_the_tangent_needs_the_exact_integrator():
    with pytest.raises(ValueError, match="exact integrator"):
        tangent("dem", ColumnParams(N=2), n=1, integrator="verlet")
    with pytest.raises(ValueError, match="pieces > 1 needs the exact integrator"):
        benettin("dem", ColumnParams(N=2), n=1, integrator="verlet", pieces=10)
    with pytest.raises(ValueError, match="pieces > 1 is for model 'dem'"):
        benettin("reduced", ColumnParams(N=2), n=1, pieces=10)
    with pytest.raises(ValueError, match="pieces"):
        benettin("dem", ColumnParams(N=2), n=1, pieces=0)
    with pytest.raises(ValueError, match="law A"):
        ExactTrajectory(ColumnParams(N=2, contact_law="bilinear"), pieces=10)
    with pytest.raises(ValueError, match="3N x k"):
        ExactTrajectory(ColumnParams(N=2), pieces=10, vectors=np.eye(5))
    with pytest.raises(ValueError, match="'dem'"):
        tangent("reduced", ColumnParams(N=2), n=1)
    with pytest.raises(ValueError, match="k = 7"):
        tangent("dem", ColumnParams(N=2), n=1, k=7)
