"""The batch kernel's array layout, without numba: the columns of a trajectory's summary row, the
entries of the shared parameter vector, the lock-step block and the chunk boundaries.

Every module reads them here: the compiled ones (:mod:`magfin.integrate.trajectory_record`,
:mod:`magfin.integrate.batch_kernel`, :mod:`magfin.integrate.numpy_steps`) and
:mod:`magfin.integrate.batch`, so that a run on the ahead-of-time compiled kernel
(:mod:`magfin.integrate.aot`) never imports numba.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

# Columns of the per-trajectory summary row.
S_T, S_X, S_V, S_STATUS = 0, 1, 2, 3
S_CONTACT_T, S_CONTACT_X, S_ESCAPE_T = 4, 5, 6
S_XMIN, S_XMAX, S_ENERGY_DRIFT = 7, 8, 9
S_CROSS_FIRST, S_CROSS_LAST, S_CROSS_N = 10, 11, 12
S_STEPS, S_REJECTED, S_NFEV, S_GRID_INDEX = 13, 14, 15, 16
N_SUMMARY = 17

STATUS_FINISHED, STATUS_CONTACT, STATUS_FAILED = 0, 1, 2

# Entries of the scalar parameter vector shared by both backends.
P_K, P_GAMMA, P_ALPHA, P_LO, P_HI, P_ESC_LO, P_ESC_HI, P_XREF = 0, 1, 2, 3, 4, 5, 6, 7
P_TEND, P_ATOL_X, P_ATOL_V, P_RTOL, P_MAX_STEPS, P_MAX_STEP = 8, 9, 10, 11, 12, 13
P_ORBIT = 14  # 1: locate turning points and center crossings (extremes, period); 0: not
P_DRAG = 15  # quadratic drag per unit mass (1/m), magfin.physics.model.Model.drag
#: n > 0: the run ends at its n-th upward crossing of the reference position (located on the
#: dense output; the state there is the run's end), for the period of a conservative orbit
#: (:mod:`magfin.integrate.periodic_runs`); 0: it runs to its end time
P_STOP_CROSS = 16
N_PARAMS = 17

#: Trajectories one thread advances in lock-step: the length of the attempt loop that the
#: compiler vectorises (benchmarks/bench_sweep.py measures the choice).
BLOCK = 128


def chunk_bounds(n: int, chunks: int) -> NDArray[np.int64]:
    """Boundaries (chunks + 1,) splitting n trajectories into ``chunks`` near-equal chunks.

    Parameters
    ----------
    n : int
        Trajectories.
    chunks : int
        Chunks, >= 1.

    Returns
    -------
    ndarray of int, shape (chunks + 1,)
    """
    return (np.arange(chunks + 1, dtype=np.int64) * n) // chunks
