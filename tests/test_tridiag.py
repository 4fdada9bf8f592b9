"""The numba tridiagonal eigensolver (tapcore.tridiag) against numpy's dense one."""

import numpy as np
import pytest

from tapcore.tridiag import eigh_tridiagonal


@pytest.mark.parametrize("n", (1, 2, 3, 7, 20, 40, 200))
def test_eigenpairs_match_numpy(n):
    rng = np.random.default_rng(n)
    d = rng.uniform(1.0, 3.0, n)
    e = -rng.uniform(0.5, 1.5, n - 1)
    w, V = eigh_tridiagonal(d, e)
    A = np.diag(d) + np.diag(e, 1) + np.diag(e, -1)
    np.testing.assert_allclose(w, np.linalg.eigvalsh(A), rtol=0, atol=1e-13 * abs(w).max())
    assert np.all(np.diff(w) >= 0)
    np.testing.assert_allclose(A @ V, V * w, rtol=0, atol=1e-13 * abs(w).max())
    np.testing.assert_allclose(V.T @ V, np.eye(n), rtol=0, atol=1e-13)


def test_a_free_spring_chain_has_its_rigid_mode_and_the_analytic_spectrum():
    # n equal masses, n - 1 equal springs k/m = 1: w_j^2 = 4 sin^2(j pi / (2 n)), j = 0..n-1
    n = 20
    d = np.full(n, 2.0)
    d[0] = d[-1] = 1.0
    w, V = eigh_tridiagonal(d, -np.ones(n - 1))
    want = 4 * np.sin(np.arange(n) * np.pi / (2 * n)) ** 2
    np.testing.assert_allclose(w, want, atol=1e-13)
    np.testing.assert_allclose(abs(V[:, 0]), 1 / np.sqrt(n), atol=1e-13)


def test_a_diagonal_matrix_needs_no_sweep():
    w, V = eigh_tridiagonal([3.0, 1.0, 2.0], [0.0, 0.0])
    np.testing.assert_array_equal(w, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(abs(V), np.eye(3)[:, [1, 2, 0]])
