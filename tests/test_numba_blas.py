"""magfin.integrate.numba_blas: numba's BLAS check without all of scipy.linalg, and scipy.linalg
whole afterwards."""

from __future__ import annotations

import subprocess
import sys

import scipy.linalg  # noqa: F401  (loaded here already, as in most processes that use it)

from magfin.integrate.numba_blas import preload_cython_blas

# A fresh interpreter: the batch integrator's first run, then numba's BLAS (np.dot of two
# matrices is a BLAS gemm call), then scipy.linalg in full. The expected numbers are by hand:
# [[1, 2], [3, 4]] @ [[5, 6], [7, 8]] = [[19, 22], [43, 50]]; [[2, 1], [1, 3]] x = [3, 5] has
# x = (4/5, 7/5) (Cramer: det 5, x1 = (9 - 5)/5, x2 = (10 - 3)/5).
_SCRIPT = """
import sys
import numpy as np
from magfin.design.files import paper_design
from magfin.integrate import aot
from magfin.integrate.batch import integrate_batch

with aot.jit_only():  # the JIT kernel's first run (one block would take the AOT module)
    r = integrate_batch(paper_design().model(), [1e-3], 0.0, 0.05, step_tolerance=1e-9)
assert r.status[0] == 0, r.status
assert "scipy.linalg" not in sys.modules, "scipy.linalg imported by the first kernel run"
assert "scipy.linalg.cython_blas" in sys.modules
import numba

@numba.njit
def mat(a, b):
    return np.dot(a, b)

got = mat(np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([[5.0, 6.0], [7.0, 8.0]]))
assert np.array_equal(got, [[19.0, 22.0], [43.0, 50.0]]), got
import scipy.linalg
assert scipy.linalg.cython_blas is sys.modules["scipy.linalg.cython_blas"]
from scipy.linalg import cython_lapack  # noqa: F401
x = scipy.linalg.solve(np.array([[2.0, 1.0], [1.0, 3.0]]), np.array([3.0, 5.0]))
assert np.allclose(x, [0.8, 1.4], rtol=0, atol=1e-15), x
print("ok")
"""


def test_first_kernel_run_skips_scipy_linalg_and_blas_still_works() -> None:
    proc = subprocess.run([sys.executable, "-c", _SCRIPT], capture_output=True, text=True,
                          timeout=600, check=False)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "ok"


def test_nothing_to_do_once_scipy_linalg_is_loaded() -> None:
    # this process has scipy.linalg (imported above): the preload leaves everything as it is
    before = dict(sys.modules)
    assert preload_cython_blas() is False
    assert sys.modules.keys() == before.keys()
