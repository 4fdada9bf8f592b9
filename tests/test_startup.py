"""The first DEM result in a fresh process imports no scipy, and numba's BLAS support is what
numba itself would have found (tapcore._numba_startup)."""

import importlib.util
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _run(code: str) -> str:
    env = dict(os.environ, PYTHONPATH=ROOT)
    return subprocess.run([sys.executable, "-c", code], env=env, check=True,
                          capture_output=True, text=True).stdout.strip()


@pytest.mark.skipif(importlib.util.find_spec("scipy") is None, reason="scipy is not installed")
def test_first_dem_result_imports_no_scipy_and_blas_still_works():
    own = _run("import numba.np.arraymath as am; print(am._HAVE_BLAS)")
    out = _run(
        "import sys\n"
        "from tapcore import ColumnParams\n"
        "from tapcore.dem import simulate_dem\n"
        "simulate_dem(ColumnParams(N=3, tau_r=0.01), 1)\n"
        "import numba.np.arraymath as am\n"
        "print('scipy.linalg' in sys.modules, am._HAVE_BLAS)\n"
        "import numpy as np\n"
        "from numba import njit\n"
        "dot = njit(lambda a: np.dot(a, a))\n"
        "print(dot(np.arange(3.0)), 'scipy.linalg' in sys.modules)\n")
    first, second = out.splitlines()
    assert first == f"False {own}"
    assert second == "5.0 True"  # a BLAS kernel compiles, through numba's own check
