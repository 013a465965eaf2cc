"""numba's on-disk cache of magfin's kernels, dropped whole when any kernel source changed.

numba keys a cached function by its own file's modification time and size only. A kernel that
calls (or inlines) a function of another file keeps that function's old machine code when only
the other file changes, and a process that loads the stale entry can put the old code back into
the callee's dispatcher for every later compile in it: on this machine an edited
``trajectory_record.py`` came back through ``numpy_steps.py``'s cache that way, and an edited
``closed_loop_laws.py`` through ``closed_loop.py``'s. So the cache folder keeps a stamp, the
sha256 of every file compiled into the kernels (:data:`KERNEL_SOURCES`); when a process finds a
different stamp, it removes the folder's numba entries (``*.nbi``, ``*.nbc``) before any kernel
loads, and numba compiles them again from the current sources. An unchanged install never finds
a different stamp; a fresh clone has no entries to remove. The ahead-of-time module
(:mod:`magfin.integrate.aot`) has its own stamp in its name and is not touched.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

#: Files (relative to the package) compiled into numba's cached kernels: those that define
#: jitted functions and those whose module-level constants the kernels read.
#: ``tests/test_kernel_cache.py`` checks that every module importing ``magfin.core.jit`` is here.
KERNEL_SOURCES = ("core/jit.py", "integrate/batch_kernel.py", "integrate/closed_loop_kernel.py",
                  "integrate/closed_loop_law_kernels.py", "integrate/closed_loop_laws.py",
                  "integrate/dop853_block.py",
                  "integrate/dop853_step.py", "integrate/dop853_tableau.py",
                  "integrate/kernel_layout.py", "integrate/numpy_steps.py",
                  "integrate/trajectory_record.py")

#: Where numba caches the kernels when the package folder is writable: next to their sources.
PACKAGE = Path(__file__).resolve().parents[1]
STAMP_NAME = "magfin-kernels.stamp"


def sources_digest(root: Path = PACKAGE, sources: tuple[str, ...] = KERNEL_SOURCES) -> str:
    """sha256 (hex) of the sources' names and bytes, in order.

    Parameters
    ----------
    root : Path
        The package folder the names are relative to.
    sources : tuple of str
        The files.

    Returns
    -------
    str
        The hex digest; a missing file counts as empty.
    """
    h = hashlib.sha256()
    for rel in sources:
        h.update(rel.encode())
        try:
            h.update((root / rel).read_bytes())
        except OSError:
            h.update(b"")
    return h.hexdigest()


def clear_stale(folder: Path, digest: str) -> bool:
    """Remove the numba entries of ``folder`` unless its stamp is ``digest``; then stamp it.

    Parameters
    ----------
    folder : Path
        A ``__pycache__`` folder numba caches kernels in.
    digest : str
        The current :func:`sources_digest`.

    Returns
    -------
    bool
        True if entries were removed (or the folder was stamped for the first time).
    """
    stamp = folder / STAMP_NAME
    try:
        if stamp.read_text() == digest:
            return False
    except OSError:
        pass
    try:
        folder.mkdir(exist_ok=True)
        for entry in list(folder.glob("*.nbi")) + list(folder.glob("*.nbc")):
            entry.unlink(missing_ok=True)
        tmp = folder / f".{STAMP_NAME}.{os.getpid()}"
        tmp.write_text(digest)
        os.replace(tmp, stamp)
    except OSError:  # a read-only install: numba caches elsewhere, or not at all
        return False
    return True


def clear_stale_package_caches() -> bool:
    """:func:`clear_stale` for the kernels' cache folders in this package.

    Returns
    -------
    bool
        True if any folder's entries were removed.
    """
    digest = sources_digest()
    folders = sorted({(PACKAGE / rel).parent / "__pycache__" for rel in KERNEL_SOURCES})
    return any([clear_stale(f, digest) for f in folders])
