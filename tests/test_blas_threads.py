"""magfin.cli.blas_threads: the command line runs OpenBLAS on one thread unless the user chose."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

_PROBE = """
import magfin.cli, numpy, ctypes
libs = sorted({l.split()[-1] for l in open('/proc/self/maps') if 'openblas' in l.lower()})
lib = ctypes.CDLL(libs[0])
get = getattr(lib, 'scipy_openblas_get_num_threads64_', None) or lib.openblas_get_num_threads
print(get())
"""


def _threads(env: dict[str, str]) -> int:
    clean = {k: v for k, v in os.environ.items()
             if k not in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}
    out = subprocess.run([sys.executable, "-c", _PROBE], env={**clean, **env}, check=True,
                         capture_output=True, text=True)
    return int(out.stdout.strip())


@pytest.mark.skipif(not os.path.exists("/proc/self/maps") or (os.cpu_count() or 1) < 2,
                    reason="reads the loaded OpenBLAS from /proc; needs 2 cores to tell")
def test_one_thread_unless_the_user_chose() -> None:
    # OpenBLAS's own answer, asked of the library numpy loaded: one thread under the CLI, and
    # whatever the user set otherwise (OMP_NUM_THREADS is read by OpenBLAS too)
    assert _threads({}) == 1
    assert _threads({"OPENBLAS_NUM_THREADS": "2"}) == 2
    assert _threads({"OMP_NUM_THREADS": "2"}) == 2
