"""The serial batch kernel and the closed-loop kernel compiled ahead of time: a plain extension
module that a run loads without importing numba.

A cold process that integrates a few trajectories spends its time not in the kernel but in
numba: importing it (~0.26 s of CPU here) and setting up its CPU target when the first cached
kernel loads (~0.36 s), against a few milliseconds of work; ``magfin reproduce`` paid that in
both of its processes for the closed loop alone. numba's ahead-of-time compiler
(``numba.pycc.CC``, pending deprecation since numba 0.57 but present in 0.68) compiles
:func:`magfin.integrate.batch_kernel._kernel_serial` and
:func:`magfin.integrate.closed_loop_kernel.solve`, with everything they call, through the same
numba front end and LLVM as the JIT, into one extension module that needs only numpy at run
time.

:func:`build` (run at install by ``python -m magfin.integrate.warm``) writes it to
:data:`FOLDER` (``__pycache__`` next to this file, git-ignored, where numba keeps its cache too)
under a name that carries :func:`stamp`: a hash of the source files it is compiled from
(:data:`SOURCES`), its signature, numpy's version, the interpreter's tag and this CPU's model and
features (the module is compiled for this CPU, as the JIT compiles, so that both give the same
numbers). :func:`serial_kernel` and :func:`closed_loop_kernel` return the module's functions
when a module of the current stamp is there, else None: after an edit of a source, on another
CPU, without a C compiler at install or with a numba that no longer has ``pycc``, the callers use
the JIT kernels, with the same numbers, paying numba's fixed cost again (rerun
``python -m magfin.integrate.warm`` to rebuild).

The exported functions hold the GIL for their whole run (pycc's wrappers cannot release it, the
JIT's ``nogil`` kernel does): they serve the main thread only, so that threads sharing a process
(a threaded Dask worker) still run their kernels side by side on the JIT kernels.
"""

from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import os
import platform
import shutil
import sys
import tempfile
import threading
import warnings
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from magfin.core.kernel_cache import sources_digest

_PACKAGE = Path(__file__).resolve().parents[1]  # src/magfin

#: The files the compiled module is built from (relative to the package): the kernels, every
#: compiled function they call and the layouts and codes they read.
SOURCES = ("core/jit.py", "integrate/batch_kernel.py", "integrate/closed_loop_kernel.py",
           "integrate/closed_loop_law_kernels.py", "integrate/closed_loop_laws.py",
           "integrate/dop853_block.py", "integrate/dop853_step.py",
           "integrate/dop853_tableau.py", "integrate/kernel_layout.py",
           "integrate/trajectory_record.py")

#: Where :func:`build` writes the module and :func:`serial_kernel` looks for it.
FOLDER = Path(__file__).resolve().parent / "__pycache__"

#: The one signature a run needs: (x0, v0, te, p, cs, xs, grid, S, gx, gv, bounds) as
#: :mod:`magfin.integrate.batch` passes them, every array C-contiguous (with or without a time
#: grid and the orbit summaries alike: those are array sizes and entries of p).
SIGNATURE = ("void(f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[::1], f8[:, ::1], "
             "f8[:, ::1], f8[:, ::1], i8[::1])")

#: The closed loop's one signature, (y0, t_eval, t_end, rtol, atol, plant, code, lp, left,
#: right, max_nfev) to (samples, filled, status, time reached, contact time, side, contact state,
#: evaluations), as :func:`magfin.integrate.closed_loop_kernel.solve` has it.
CLOSED_LOOP_SIGNATURE = ("Tuple((f8[:, ::1], i8, i8, f8, f8, i8, f8[::1], i8))"
                         "(f8[::1], f8[::1], f8, f8, f8[::1], f8[::1], i8, f8[::1], f8, f8, f8)")

#: The CPU the module is compiled for: this one, as the JIT compiles (the same instructions, the
#: same numbers).
TARGET_CPU = "host"

_PREFIX = "_magfin_batch_aot_"
_SUFFIX = importlib.machinery.EXTENSION_SUFFIXES[0]
_loaded: dict[str, Any] = {}  # folder -> the loaded module, or None
_off: list[bool] = []  # inside jit_only()


def _cpu() -> str:
    """This CPU's model and feature flags (Linux: the first processor's in /proc/cpuinfo), else
    what :mod:`platform` says."""
    keys = ("model name", "flags", "Features", "CPU part")
    found: dict[str, str] = {}
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                key = line.split(":")[0].strip()
                if key in keys:
                    found.setdefault(key, line.strip())
                elif not line.strip() and found:  # the end of the first processor's block
                    break
    except OSError:
        pass
    if found:
        return "\n".join(found[k] for k in sorted(found))
    return f"{platform.machine()} {platform.processor()}"


def stamp() -> str:
    """The hash (16 hex digits) a module built now from the current sources would carry.

    Returns
    -------
    str
        sha256 of :data:`SOURCES`' bytes, :data:`SIGNATURE`, :data:`CLOSED_LOOP_SIGNATURE`,
        :data:`TARGET_CPU`, numpy's version, the interpreter's cache tag and :func:`_cpu`, its
        first 16 hex digits.
    """
    h = hashlib.sha256(sources_digest(_PACKAGE, SOURCES).encode())
    for part in (SIGNATURE, CLOSED_LOOP_SIGNATURE, TARGET_CPU, np.__version__,
                 str(sys.implementation.cache_tag), _cpu()):
        h.update(part.encode())
    return h.hexdigest()[:16]


def module_path(folder: Path | None = None) -> Path:
    """The file a module of the current :func:`stamp` has in ``folder`` (default
    :data:`FOLDER`), whether or not it exists.

    Parameters
    ----------
    folder : Path or None
        Folder of the module.

    Returns
    -------
    Path
    """
    return (FOLDER if folder is None else Path(folder)) / f"{_PREFIX}{stamp()}{_SUFFIX}"


def serial_kernel(folder: Path | None = None) -> Callable[..., None] | None:
    """The compiled serial kernel if a module of the current stamp is in ``folder`` and the
    caller is the main thread (outside :func:`jit_only`), else None (the caller then uses the
    JIT kernel).

    Parameters
    ----------
    folder : Path or None
        Folder of the module (default :data:`FOLDER`).

    Returns
    -------
    callable or None
        ``kernel(x0, v0, te, p, cs, xs, grid, S, gx, gv, bounds)``, the arguments of
        :func:`magfin.integrate.batch_kernel.kernel_serial` (C-contiguous float64 arrays,
        int64 bounds); loaded once per process and folder.
    """
    return _function("kernel_serial", folder)


def closed_loop_kernel(folder: Path | None = None) -> Callable[..., Any] | None:
    """The compiled closed-loop kernel if a module of the current stamp is in ``folder`` and the
    caller is the main thread (outside :func:`jit_only`), else None (the caller then uses the
    JIT kernel).

    Parameters
    ----------
    folder : Path or None
        Folder of the module (default :data:`FOLDER`).

    Returns
    -------
    callable or None
        ``solve(y0, t_eval, t_end, rtol, atol, plant, code, lp, left, right, max_nfev)``, the
        arguments and results of :func:`magfin.integrate.closed_loop_kernel.solve` (arrays
        C-contiguous float64, ``code`` an int).
    """
    return _function("closed_loop_solve", folder)


def _function(name: str, folder: Path | None) -> Any:
    if _off or threading.current_thread() is not threading.main_thread():
        return None
    key = str(FOLDER if folder is None else folder)
    if key not in _loaded:
        _loaded[key] = _load(module_path(folder))
    return getattr(_loaded[key], name, None)


@contextmanager
def jit_only() -> Iterator[None]:
    """Within the block, :func:`serial_kernel` and :func:`closed_loop_kernel` return None: runs
    use the JIT kernels (to fill numba's cache with them, or to compare the two).

    Returns
    -------
    Iterator[None]
        A context manager's generator: the block runs at its one ``yield``.
    """
    _off.append(True)
    try:
        yield
    finally:
        _off.pop()


def _load(path: Path) -> Any:
    if not path.is_file():
        return None
    name = path.name[:-len(_SUFFIX)]
    try:
        loader = importlib.machinery.ExtensionFileLoader(name, str(path))
        spec = importlib.util.spec_from_file_location(name, path, loader=loader)
        if spec is None:
            return None
        module = importlib.util.module_from_spec(spec)
        loader.exec_module(module)
        if not (hasattr(module, "kernel_serial") and hasattr(module, "closed_loop_solve")):
            return None
    except (ImportError, OSError):  # unloadable: the JIT kernels instead
        return None
    return module


def build(folder: Path | None = None) -> Path:
    """Compile the serial batch kernel and the closed-loop kernel into one module in ``folder``
    (default :data:`FOLDER`) under the current stamp, replacing any module of an older stamp
    there. Needs numba with ``numba.pycc`` and a C compiler (a few seconds of gcc).

    Parameters
    ----------
    folder : Path or None
        Where to write the module.

    Returns
    -------
    Path
        The module written.

    Raises
    ------
    ImportError
        numba has no ``pycc``.
    Exception
        The compiler's or linker's error (setuptools' ``CompileError``/``LinkError``), or
        ``OSError``: the folder is not writable.
    """
    with warnings.catch_warnings():
        from numba.core.errors import NumbaPendingDeprecationWarning
        # numba announces pycc's deprecation (its replacement is not released in 0.68)
        warnings.filterwarnings("ignore", category=NumbaPendingDeprecationWarning,
                                message=r".*'pycc' module is pending deprecation")
        from numba.pycc import CC

    from magfin.integrate import batch_kernel, closed_loop_kernel

    target = module_path(folder)
    target.parent.mkdir(parents=True, exist_ok=True)
    name = target.name[:-len(_SUFFIX)]
    work = Path(tempfile.mkdtemp(prefix=".aot-build-", dir=target.parent))
    try:
        cc = CC(name, source_module=batch_kernel)
        cc.output_dir = str(work)
        cc.target_cpu = TARGET_CPU
        cc.export("kernel_serial", SIGNATURE)(batch_kernel._kernel_serial)
        cc.export("closed_loop_solve", CLOSED_LOOP_SIGNATURE)(closed_loop_kernel.solve.py_func)
        cc.compile()
        os.replace(work / cc.output_file, target)  # whole or not at all
    finally:
        shutil.rmtree(work, ignore_errors=True)
    for old in target.parent.glob(f"{_PREFIX}*{_SUFFIX}"):
        if old != target:
            old.unlink(missing_ok=True)
    _loaded.pop(str(target.parent), None)
    return target


def call_serial(kernel: Callable[..., None], *arrays: Any) -> None:
    """Call the compiled kernel with every argument C-contiguous, as its signature has them
    (a no-op on arrays that are; a strided time grid is copied).

    Parameters
    ----------
    kernel : callable
        From :func:`serial_kernel`.
    *arrays : ndarray
        x0, v0, te, p, cs, xs, grid (float64), S, gx, gv (outputs, float64, C-contiguous),
        bounds.
    """
    *inputs, S, gx, gv, bounds = arrays
    kernel(*(np.ascontiguousarray(a, dtype=np.float64) for a in inputs), S, gx, gv,
           np.ascontiguousarray(bounds, dtype=np.int64))
