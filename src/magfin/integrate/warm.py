"""Fill numba's cache with every compiled kernel magfin runs, at install (``make``'s set-up
step runs ``python -m magfin.integrate.warm``): no later run pays the JIT compile. Run as a
script, it also compiles the serial batch kernel and the closed loop ahead of time
(:func:`build_aot`), so that a small sweep, a controller's run and ``magfin reproduce`` do not
import numba at all.

numba caches a kernel next to its source file and keys it by that file's modification time;
:mod:`magfin.core.kernel_cache` drops the whole cache when any kernel source changes, so the
cache stays valid until those files change (a new checkout or an edit recompiles once).
The ahead-of-time module is keyed by a hash of its sources (:func:`magfin.integrate.aot.stamp`):
after an edit, runs use the JIT kernel until this script builds it again.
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
    from magfin.integrate import aot, closed_loop
    from magfin.integrate.batch import integrate_batch
    from magfin.integrate.kernel_layout import BLOCK

    out = {"closed loop": closed_loop.warm()}
    model = Model(k=200.0, c=(1e-9, 1e-9), positions=(-0.01, 0.01), gamma=1.0, drag=1.0)
    start = time.process_time()
    # more than one block: integrate_batch runs one block's work on the serial kernel
    x0 = np.linspace(-1e-3, 1e-3, BLOCK + 1)
    with aot.jit_only():  # the JIT's serial kernel too (threads, or no compiled module)
        for parallel in (False, True):
            for grid in (None, np.linspace(0.0, 0.05, 3)):
                for orbit in (False, True):
                    integrate_batch(model, x0, t_end=0.05, parallel=parallel, t_grid=grid,
                                    orbit=orbit)
    out["batch"] = time.process_time() - start
    return out


def build_aot() -> str:
    """Compile the serial batch kernel and the closed loop ahead of time
    (:func:`magfin.integrate.aot.build`), or say why not: without numba's ``pycc`` or a C
    compiler, runs use the JIT kernels.

    Returns
    -------
    str
        One line for the install's log: the module built and its cost (s), or the reason.
    """
    from magfin.integrate import aot

    start = time.perf_counter()
    try:
        path = aot.build()
    except Exception as exc:  # no pycc, no compiler, a read-only folder: the JIT serves
        return (f"kernels ahead of time: not built ({type(exc).__name__}: {exc}); runs "
                "use the JIT kernels")
    return (f"kernels ahead of time: {path.name} built in "
            f"{time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    for name, seconds in warm().items():
        print(f"numba kernel {name}: {seconds:.1f} CPU-s (compiled or loaded from the cache)")
    print(build_aot())
