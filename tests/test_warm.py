"""The install step's numba warm-up (magfin.integrate.warm): it reaches every kernel a run uses,
so a fresh clone's first ``magfin reproduce`` or sweep loads them from the cache."""

from __future__ import annotations

import math

import pytest

from magfin.integrate import aot, batch_kernel, closed_loop_kernel
from magfin.integrate.warm import build_aot, warm


def test_warm_compiles_the_kernels_runs_use() -> None:
    seconds = warm()
    assert set(seconds) == {"closed loop", "batch"}
    assert all(math.isfinite(s) and s >= 0 for s in seconds.values())
    # each dispatcher now holds a compiled specialisation (from the cache or just compiled):
    # the closed loop's one signature and both batch drivers (the serial one too when the
    # install's ahead-of-time module is there: warm's runs ask for the JIT's)
    for dispatcher in (closed_loop_kernel.solve, batch_kernel.kernel_serial,
                       batch_kernel.kernel_parallel):
        assert len(dispatcher.signatures) >= 1, dispatcher


def test_build_aot_says_why_it_did_not_build(monkeypatch: pytest.MonkeyPatch) -> None:
    # no pycc in a later numba, or no C compiler: the install goes on, runs use the JIT kernel
    def no_pycc(folder: object = None) -> None:
        raise ImportError("No module named 'numba.pycc'")

    monkeypatch.setattr(aot, "build", no_pycc)
    line = build_aot()
    assert line.startswith("kernels ahead of time: not built (ImportError: No module")
    assert line.endswith("runs use the JIT kernels")

