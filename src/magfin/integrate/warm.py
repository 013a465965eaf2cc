"""Fill numba's cache with every compiled kernel magfin runs, at install (``make``'s set-up
step runs ``python -m magfin.integrate.warm``): no later run pays the JIT compile.

numba caches a kernel next to its source file and keys it by that file's modification time, so
the cache stays valid until magfin's files change (a new checkout or an edit recompiles once).
"""

from __future__ import annotations

import time

import numpy as np

from magfin.physics.model import Model


def warm() -> dict[str, float]:
    """Compile (or load) the closed-loop kernel and the batch kernel's variants (serial and
    parallel, with and without a time grid and the orbit summaries).

    Returns
    -------
    dict of str to float
        CPU-seconds (s) per kernel.
    """
    from magfin.integrate import closed_loop
    from magfin.integrate.batch import integrate_batch

    out = {"closed loop": closed_loop.warm()}
    model = Model(k=200.0, c=(1e-9, 1e-9), positions=(-0.01, 0.01), gamma=1.0, drag=1.0)
    start = time.process_time()
    x0 = np.linspace(-1e-3, 1e-3, 3)
    for parallel in (False, True):
        for grid in (None, np.linspace(0.0, 0.05, 3)):
            for orbit in (False, True):
                integrate_batch(model, x0, t_end=0.05, parallel=parallel, t_grid=grid,
                                orbit=orbit)
    out["batch"] = time.process_time() - start
    return out


if __name__ == "__main__":
    for name, seconds in warm().items():
        print(f"numba kernel {name}: {seconds:.1f} CPU-s (compiled or loaded from the cache)")
