"""numba's first compile or cache load without all of :mod:`scipy.linalg`.

When numba sets up its CPU target (the first call of any compiled function, a cached one
included), it imports ``numba.np.arraymath``, which checks at import that BLAS is there by
importing ``scipy.linalg.cython_blas``; importing that submodule runs ``scipy/linalg/__init__.py``
first, i.e. all of :mod:`scipy.linalg` with scipy's array-API layer (which walks numpy's namespace
and so imports ``numpy.f2py``, ``numpy.testing`` and ``unittest``): 0.19-0.24 s of CPU in a
cold process here, more than the compiled kernels themselves take to load. numba has no setting
that skips the check (numba 0.68; the ``NUMBA_*`` variables do not touch it).

:func:`preload_cython_blas` loads the extension module ``scipy.linalg.cython_blas`` itself (the
very module numba would get, from its own file: numba only needs it to exist, and takes BLAS's
function pointers from it if a compiled function ever calls BLAS) without running
``scipy.linalg``'s package ``__init__``; when :mod:`scipy.linalg` is imported later in the same
process it is imported in full, as usual, and gets its ``cython_blas`` attribute bound to the
module loaded here (a finder on ``sys.meta_path`` that removes itself once it has done so).
Anything unexpected (scipy absent, its files elsewhere, :mod:`scipy.linalg` or numba's target
already loaded) leaves the import to numba, as before.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import importlib.util
import os
import sys
from collections.abc import Sequence
from types import ModuleType
from typing import Any

_NAME = "scipy.linalg.cython_blas"


class _BindCythonBlas(importlib.abc.MetaPathFinder):
    """Finds nothing itself; when ``scipy.linalg`` is imported, wraps its loader so that the
    package gets the attribute ``cython_blas`` (the preloaded module), then leaves
    ``sys.meta_path``."""

    def find_spec(self, fullname: str, path: Sequence[str] | None,
                  target: ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        if fullname != "scipy.linalg":
            return None
        if self in sys.meta_path:
            sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        if spec is None or spec.loader is None:
            return spec
        spec.loader = _BindingLoader(spec.loader)
        return spec


class _BindingLoader(importlib.abc.Loader):
    def __init__(self, loader: Any) -> None:
        self.loader = loader

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return self.loader.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        self.loader.exec_module(module)
        blas = sys.modules.get(_NAME)
        if blas is not None and not hasattr(module, "cython_blas"):
            setattr(module, "cython_blas", blas)  # noqa: B010  (a module attribute)


def preload_cython_blas() -> bool:
    """Load ``scipy.linalg.cython_blas`` without :mod:`scipy.linalg` (see the module's text).

    Returns
    -------
    bool
        True when it was loaded here; False when it was there already, or left to numba.
    """
    if _NAME in sys.modules or "scipy.linalg" in sys.modules \
            or "numba.np.arraymath" in sys.modules:
        return False
    try:
        import scipy  # the package alone: its submodules load on first use
        folder = os.path.join(os.path.dirname(scipy.__file__), "linalg")
        files = [os.path.join(folder, "cython_blas" + s)
                 for s in importlib.machinery.EXTENSION_SUFFIXES]
        found = [f for f in files if os.path.isfile(f)]
        if not found:
            return False
        loader = importlib.machinery.ExtensionFileLoader(_NAME, found[0])
        spec = importlib.util.spec_from_file_location(_NAME, found[0], loader=loader)
        if spec is None:
            return False
        module = importlib.util.module_from_spec(spec)
        sys.modules[_NAME] = module
        try:
            loader.exec_module(module)
        except BaseException:
            del sys.modules[_NAME]
            raise
    except Exception:  # any surprise: numba imports it the usual way
        return False
    sys.meta_path.insert(0, _BindCythonBlas())
    return True
