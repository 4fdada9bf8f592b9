"""Eigenvalues and eigenvectors of a symmetric tridiagonal matrix, in numba.

The exact DEM needs the modes of the column's tridiagonal stiffness matrix.  numba's
``np.linalg.eigh`` would pull in SciPy's LAPACK bindings, which tapcore does not depend on, so
this is the implicit QL algorithm with Wilkinson shifts (EISPACK's ``tql2``, as in JAMA), on the
tridiagonal directly: ``O(n^2)`` for the values, ``O(n^3)`` for the vectors.  Each eigenvalue
takes at most ``MAX_ITER`` QL sweeps (two or three in practice); more is reported as a failure.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: QL iterations allowed per eigenvalue.
MAX_ITER = 60

__all__ = ["MAX_ITER", "eigh_tridiagonal", "tql2"]


@njit(cache=True, nogil=True)
def tql2(n, d, e, V):
    """Diagonalise the ``n x n`` tridiagonal with diagonal ``d[:n]`` and off-diagonal
    ``e[:n-1]`` (``e[i]`` joins ``i`` and ``i+1``), in place.

    On return ``d[:n]`` holds the eigenvalues in ascending order and the columns of
    ``V[:n, :n]`` the orthonormal eigenvectors; ``e`` is destroyed.  Returns False if an
    eigenvalue did not converge within ``MAX_ITER`` sweeps.
    """
    for i in range(n):
        for j in range(n):
            V[i, j] = 0.0
        V[i, i] = 1.0
    if n == 0:
        return True
    e[n - 1] = 0.0
    f = 0.0
    tst1 = 0.0
    eps = 2.0 ** -52
    for l in range(n):
        tst1 = max(tst1, abs(d[l]) + abs(e[l]))
        m = l
        while m < n - 1:
            if abs(e[m]) <= eps * tst1:
                break
            m += 1
        if m > l:
            it = 0
            while True:
                it += 1
                if it > MAX_ITER:
                    return False
                g = d[l]
                p = (d[l + 1] - g) / (2.0 * e[l])
                r = math.hypot(p, 1.0)
                if p < 0.0:
                    r = -r
                d[l] = e[l] / (p + r)
                d[l + 1] = e[l] * (p + r)
                dl1 = d[l + 1]
                h = g - d[l]
                for i in range(l + 2, n):
                    d[i] -= h
                f += h
                p = d[m]
                c = 1.0
                c2 = c
                c3 = c
                el1 = e[l + 1]
                s = 0.0
                s2 = 0.0
                for i in range(m - 1, l - 1, -1):
                    c3 = c2
                    c2 = c
                    s2 = s
                    g = c * e[i]
                    h = c * p
                    r = math.hypot(p, e[i])
                    e[i + 1] = s * r
                    s = e[i] / r
                    c = p / r
                    p = c * d[i] - s * g
                    d[i + 1] = h + s * (c * g + s * d[i])
                    for k in range(n):
                        h = V[k, i + 1]
                        V[k, i + 1] = s * V[k, i] + c * h
                        V[k, i] = c * V[k, i] - s * h
                p = -s * s2 * c3 * el1 * e[l] / dl1
                e[l] = s * p
                d[l] = c * p
                if abs(e[l]) <= eps * tst1:
                    break
        d[l] = d[l] + f
        e[l] = 0.0
    # selection sort, ascending (n is small; keeps V's columns with their values)
    for i in range(n - 1):
        k = i
        p = d[i]
        for j in range(i + 1, n):
            if d[j] < p:
                k = j
                p = d[j]
        if k != i:
            d[k] = d[i]
            d[i] = p
            for j in range(n):
                p = V[j, i]
                V[j, i] = V[j, k]
                V[j, k] = p
    return True


def eigh_tridiagonal(diag, off):
    """``(values, vectors)`` of the symmetric tridiagonal with diagonal ``diag`` and
    off-diagonal ``off`` (numpy in, numpy out; for tests and small uses)."""
    d = np.array(diag, dtype=float)
    n = d.shape[0]
    e = np.zeros(max(n, 1))
    e[: n - 1] = off
    V = np.empty((n, n))
    if not tql2(n, d, e, V):
        raise ArithmeticError("tql2: an eigenvalue did not converge")
    return d, V
