"""The install step's numba warm-up (magfin.integrate.warm): it reaches every kernel a run uses,
so a fresh clone's first ``magfin reproduce`` or sweep loads them from the cache."""

from __future__ import annotations

import math

from magfin.integrate import batch_kernel, closed_loop
from magfin.integrate.warm import warm


def test_warm_compiles_the_kernels_runs_use() -> None:
    seconds = warm()
    assert set(seconds) == {"closed loop", "batch"}
    assert all(math.isfinite(s) and s >= 0 for s in seconds.values())
    # each dispatcher now holds a compiled specialisation (from the cache or just compiled):
    # the closed loop's one signature and both batch drivers
    for dispatcher in (closed_loop.solve, batch_kernel.kernel_serial,
                       batch_kernel.kernel_parallel):
        assert len(dispatcher.signatures) >= 1, dispatcher
