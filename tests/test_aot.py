"""The serial batch kernel and the closed loop compiled ahead of time (magfin.integrate.aot): the
same summaries and runs as the JIT kernels, a fallback to the JIT when its stamp is stale, and a
small sweep and a closed loop that never import numba.

The comparison is against a second compilation of the same code: both are numba's lowering of
:func:`magfin.integrate.batch_kernel._kernel_serial` (and of
:func:`magfin.integrate.closed_loop_kernel.solve`) to LLVM, optimised for the same CPU without
fast-math flags (which alone would let LLVM reassociate or contract floating-point operations),
so the two must agree bit for bit; the JIT kernel's own accuracy is checked against scipy's
DOP853 in tests/test_batch.py.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from magfin.control.controllers import CONTROLLER_NAMES, build_controller
from magfin.control.loop import run_control
from magfin.control.reference import natural_reference
from magfin.design import Design
from magfin.design.files import load_design, paper_design
from magfin.dynamics.equilibria import analyse
from magfin.dynamics.simulate import DEFAULT_CONTACT
from magfin.integrate import aot
from magfin.integrate.batch import BatchResult, integrate_batch
from magfin.physics.contact import contact_positions
from magfin.physics.model import Model

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture()
def calls(monkeypatch: pytest.MonkeyPatch) -> list[int]:
    """Counts the runs on the compiled module (each call of aot.call_serial)."""
    seen: list[int] = []
    original = aot.call_serial

    def spy(kernel: Callable[..., None], *arrays: Any) -> None:
        seen.append(1)
        original(kernel, *arrays)

    monkeypatch.setattr(aot, "call_serial", spy)
    return seen


def _lopsided() -> Model:
    # off-centre, unequal magnets, biased, damped with drag, exponent 3.5: the general-law path
    return Model(k=400.0, c=(3.0e-8, 3.8e-8), positions=(-0.010, 0.011), alpha=3.5, gamma=1.5,
                 drag=20.0, bias=4e-10)


MODELS: dict[str, Callable[[], Model]] = {
    "paper": lambda: paper_design().model(),
    "pet_fin": lambda: load_design(EXAMPLES / "pet_fin.toml").model(),
    "lopsided": _lopsided,
}


def _run(model: Model, orbit: bool) -> BatchResult:
    lo, hi = contact_positions(model, DEFAULT_CONTACT)
    x0 = np.linspace(0.95 * lo, 0.95 * hi, 40)  # the outer ones reach contact
    return integrate_batch(model, x0, 0.02, 2.0, tolerance=1e-8, parallel=False, orbit=orbit,
                           t_grid=np.linspace(0.0, 2.0, 9))


def _assert_identical(a: BatchResult, b: BatchResult) -> None:
    da, db = a.to_dict(), b.to_dict()
    assert da.keys() == db.keys()
    for name in da:
        assert json.dumps(da[name]) == json.dumps(db[name]), name  # NaN as null: bit for bit


@pytest.mark.parametrize("orbit", [True, False])
@pytest.mark.parametrize("design", list(MODELS))
def test_aot_summaries_are_the_jit_ones(design: str, orbit: bool, aot_folder: Path,
                                        tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                        calls: list[int]) -> None:
    model = MODELS[design]()
    monkeypatch.setattr(aot, "FOLDER", aot_folder)
    compiled = _run(model, orbit)
    assert calls  # it ran on the module
    n_compiled = len(calls)
    monkeypatch.setattr(aot, "FOLDER", tmp_path)  # no module there: the JIT kernel
    jit = _run(model, orbit)
    assert len(calls) == n_compiled
    _assert_identical(compiled, jit)
    # the cases do what they say: contacts, finished runs, and orbits located (or not)
    assert np.any(jit.status == 1) and np.any(jit.status == 0)
    assert np.any(np.isfinite(jit.period)) == orbit


def _copy_sources(dest: Path) -> None:
    for rel in aot.SOURCES:
        (dest / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(aot._PACKAGE / rel, dest / rel)


def test_a_stale_stamp_falls_back_to_the_jit(aot_folder: Path, tmp_path: Path,
                                             monkeypatch: pytest.MonkeyPatch,
                                             calls: list[int]) -> None:
    folder = tmp_path / "modules"
    folder.mkdir()
    shutil.copy2(aot.module_path(aot_folder), folder)
    sources = tmp_path / "magfin"
    _copy_sources(sources)
    monkeypatch.setattr(aot, "_PACKAGE", sources)
    monkeypatch.setattr(aot, "FOLDER", folder)
    monkeypatch.setattr(aot, "_loaded", {})
    assert aot.serial_kernel() is not None  # the sources as built: the module serves
    model = MODELS["lopsided"]()
    fresh = _run(model, True)
    assert len(calls) > 0
    # an edit of a compiled function's file (here a comment: any change counts)
    with open(sources / "integrate" / "dop853_step.py", "a", encoding="utf-8") as f:
        f.write("# edited\n")
    monkeypatch.setattr(aot, "_loaded", {})
    assert aot.serial_kernel() is None
    n = len(calls)
    stale = _run(model, True)
    assert len(calls) == n  # the JIT kernel ran
    _assert_identical(fresh, stale)


def test_other_threads_get_the_jit_kernel(aot_folder: Path) -> None:
    # the module holds the GIL while it runs: threads sharing a process use the nogil JIT kernel
    assert aot.serial_kernel(aot_folder) is not None
    got: list[object] = []
    thread = threading.Thread(target=lambda: got.append(aot.serial_kernel(aot_folder)))
    thread.start()
    thread.join()
    assert got == [None]


_SWEEP = ("import contextlib, io, json, sys\n"
          "from pathlib import Path\n"
          "from magfin.integrate import aot\n"
          "aot.FOLDER = Path(sys.argv[1])\n"
          "from magfin.cli import main\n"
          "out = io.StringIO()\n"
          "with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):\n"
          "    main(['sweep', '--vary', 'initial_position=-3e-3:3e-3:10', '--json'])\n"
          "print(json.dumps({'numba': 'numba' in sys.modules, 'llvmlite': 'llvmlite' in "
          "sys.modules, 'out': json.loads(out.getvalue())}))\n")


def _sweep_in_a_fresh_process(folder: Path) -> dict[str, Any]:
    done = subprocess.run([sys.executable, "-c", _SWEEP, str(folder)], capture_output=True,
                          text=True, timeout=600, check=True)
    result: dict[str, Any] = json.loads(done.stdout)
    return result


def test_a_small_sweep_does_not_import_numba(aot_folder: Path, tmp_path: Path) -> None:
    compiled = _sweep_in_a_fresh_process(aot_folder)
    assert not compiled["numba"] and not compiled["llvmlite"]
    jit = _sweep_in_a_fresh_process(tmp_path)  # no module: numba's JIT kernel, same answer
    assert jit["numba"]
    assert compiled["out"] == jit["out"]
    assert compiled["out"]["trajectories"] == 10


def test_sources_hold_every_compiled_function_the_kernel_calls() -> None:
    # the stamp must change with any file numba compiles into the module: every magfin module
    # that defines a numba dispatcher, once the kernel is imported in a fresh process
    script = ("import sys, numba\n"
              "import magfin.integrate.batch_kernel, magfin.integrate.closed_loop_kernel\n"
              "from numba.core.dispatcher import Dispatcher\n"
              "for name, m in list(sys.modules.items()):\n"
              "    if name.startswith('magfin.') and any(isinstance(v, Dispatcher)\n"
              "                                          for v in vars(m).values()):\n"
              "        print(m.__file__)\n")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                          timeout=600, check=True)
    files = {Path(p).resolve().relative_to(aot._PACKAGE).as_posix()
             for p in done.stdout.split()}
    assert "integrate/batch_kernel.py" in files and "integrate/dop853_block.py" in files
    assert "integrate/closed_loop_kernel.py" in files
    assert "integrate/closed_loop_law_kernels.py" in files
    assert files <= set(aot.SOURCES)
    # the globals the kernels read: the batch layout, the law codes and status codes
    assert {"integrate/kernel_layout.py", "integrate/closed_loop_laws.py"} <= set(aot.SOURCES)


def _control_run(design: Design, name: str) -> Any:
    """A closed loop on the compiled kernel: ``name`` tracking a natural orbit of ``design``
    (2 mm, or 0.6 of its reach), 4 periods (the bias start 10, its ramp)."""
    model = design.model()
    an = analyse(model.replace(gamma=0.0))
    amplitude = min(2e-3, 0.6 * an.amplitude_limits[1])
    x0 = an.center.x if name == "bias-start" else an.center.x + 0.5 * amplitude
    ref = natural_reference(model, amplitude, x0, 0.0, contact_distance=design.contact,
                            analysis=an)
    ctl, _ = build_controller(name, model, ref, analysis=an)
    periods, last = (10.0, 1) if name == "bias-start" else (4.0, 2)
    return run_control(model, ctl, ref, x0, mass=design.mass, periods=periods,
                       last_periods=last, contact_distance=design.contact)


CONTROL_DESIGNS: dict[str, Callable[[], Design]] = {
    "paper": lambda: paper_design().override(damping_ratio=0.2),
    "pet_fin": lambda: load_design(EXAMPLES / "pet_fin.toml"),
    # the right magnet at 11.5 mm and a bias: a lopsided well, off-centre orbit
    "lopsided": lambda: paper_design().override(x2=0.0115, damping_ratio=0.1, bias=2e-10),
}


@pytest.mark.parametrize("name", CONTROLLER_NAMES)
@pytest.mark.parametrize("design", list(CONTROL_DESIGNS))
def test_aot_closed_loop_is_the_jit_one(design: str, name: str, aot_folder: Path,
                                        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # every law (its code and parameter layout) through both compilations: the same run to the
    # bit (the module holds the same lowering; the scipy path's agreement with the kernel is
    # tests/test_closed_loop_kernel.py's)
    seen: list[int] = []
    original = aot.closed_loop_kernel

    def spy(folder: Path | None = None) -> Any:
        kernel = original(folder)
        seen.append(kernel is not None)
        return kernel

    monkeypatch.setattr(aot, "closed_loop_kernel", spy)
    monkeypatch.setattr(aot, "FOLDER", aot_folder)
    compiled = _control_run(CONTROL_DESIGNS[design](), name)
    assert seen and all(seen)  # it ran on the module
    monkeypatch.setattr(aot, "FOLDER", tmp_path)  # no module there: the JIT kernel
    jit = _control_run(CONTROL_DESIGNS[design](), name)
    assert not seen[-1]
    for field in ("t", "x", "v", "states", "F_c"):
        np.testing.assert_array_equal(getattr(compiled, field), getattr(jit, field), field)
    assert compiled.events == jit.events


@pytest.mark.parametrize("design", list(CONTROL_DESIGNS))
def test_aot_free_run_is_the_jit_one(design: str, aot_folder: Path, tmp_path: Path,
                                     monkeypatch: pytest.MonkeyPatch) -> None:
    # the law FREE (simulate()'s free runs), released near the right saddle (or contact),
    # through both compilations: the same run to the bit; without the module simulate() runs
    # scipy instead of waiting for the JIT
    from magfin.dynamics.simulate import simulate
    from magfin.integrate.closed_loop import integrate_closed_loop
    from magfin.integrate.closed_loop_laws import free_law

    model = CONTROL_DESIGNS[design]().model()
    an = analyse(model)
    assert an.center is not None
    right = contact_positions(model, DEFAULT_CONTACT)[1]
    edge = min(an.saddle_right.x, right) if an.saddle_right is not None else right
    y0 = np.array([an.center.x + 0.9 * (edge - an.center.x), 0.0])
    t = np.linspace(0.0, 1.0, 2001)

    def run() -> Any:
        return integrate_closed_loop(model, free_law(), y0, 1.0, t_eval=t, rtol=1e-12,
                                     atol=np.full(2, 1e-16),
                                     contact=contact_positions(model, DEFAULT_CONTACT))

    monkeypatch.setattr(aot, "FOLDER", aot_folder)
    assert aot.closed_loop_kernel() is not None
    compiled = run()
    on_module = simulate(model, float(y0[0]), 0.0, 1.0, t_eval=t, detect_escape=False)
    monkeypatch.setattr(aot, "FOLDER", tmp_path)  # no module there: the JIT kernel
    assert aot.closed_loop_kernel() is None
    jit = run()
    np.testing.assert_array_equal(compiled.y, jit.y)
    assert compiled.nfev == jit.nfev and compiled.status == jit.status
    # simulate() ran on the module (a contact closes its record with the contact's state)
    np.testing.assert_array_equal(on_module.x[:compiled.y.shape[1]], compiled.y[0])
    on_scipy = simulate(model, float(y0[0]), 0.0, 1.0, t_eval=t, detect_escape=False)
    scipy_run = simulate(model, float(y0[0]), 0.0, 1.0, t_eval=t, detect_escape=False,
                         forcing=lambda t, x, v: 0.0)
    np.testing.assert_array_equal(on_scipy.x, scipy_run.x)  # scipy's path, not the JIT's


_CONTROL = ("import json, sys\n"
            "from pathlib import Path\n"
            "from magfin.integrate import aot\n"
            "aot.FOLDER = Path(sys.argv[1])\n"
            "from magfin.design.files import paper_design\n"
            "from magfin.studies.controller_comparison import compare_controllers\n"
            "table = compare_controllers(paper_design(), 2e-3, (0.1,), (0.5,), periods=4.0)\n"
            "print(json.dumps({'numba': 'numba' in sys.modules, 'llvmlite': 'llvmlite' in "
            "sys.modules, 'rows': len(table.rows)}))\n")


def test_a_closed_loop_does_not_import_numba(aot_folder: Path) -> None:
    # the controllers compared (every law on the compiled loop) in a fresh process: the module
    # serves them all, numba is never imported (the install's module, or one built here)
    done = subprocess.run([sys.executable, "-c", _CONTROL, str(aot_folder)], capture_output=True,
                          text=True, timeout=600, check=True)
    result = json.loads(done.stdout)
    assert result["rows"] > 0
    assert not result["numba"] and not result["llvmlite"]

