"""Defer numba's BLAS probe to the first compilation that needs BLAS.

When numba loads its first cached (or compiles its first) function it imports
``numba.np.arraymath``, whose import calls ``numba.np.linalg.ensure_blas()`` once to set
``_HAVE_BLAS``.  That imports ``scipy.linalg`` (0.2-0.5 s on a 2-core machine, more than the
rest of the first DEM result) although no tapcore kernel uses BLAS.  ``defer_blas_probe``
imports ``numba.np.arraymath`` with that one probe answered by whether scipy is installed
(``importlib.util.find_spec``, which imports nothing), then puts numba's ``ensure_blas`` back:
every compilation that does use BLAS (``np.dot`` in a jitted function) still runs numba's own
check, the scipy import and its ABI test, as before.  It does nothing when ``arraymath`` or
``scipy.linalg`` is already imported or numba's internals are not the expected ones.
"""

from __future__ import annotations

import importlib.util
import sys


def defer_blas_probe() -> bool:
    """Import ``numba.np.arraymath`` without importing scipy; True if it did."""
    if "numba.np.arraymath" in sys.modules or "scipy.linalg" in sys.modules:
        return False
    try:
        from numba.np import linalg
        real = linalg.ensure_blas
    except (ImportError, AttributeError):
        return False

    def installed():
        if importlib.util.find_spec("scipy") is None:
            raise ImportError("scipy is not installed")

    linalg.ensure_blas = installed
    try:
        from numba.np import arraymath
    finally:
        linalg.ensure_blas = real
    if getattr(arraymath, "ensure_blas", None) is installed:
        arraymath.ensure_blas = real
    return True
