"""numba pieces the compiled kernels share: a cached ``njit`` and the power law's magnet term."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numba

from magfin.core.kernel_cache import clear_stale_package_caches

# before any kernel module decorates its functions (and numba loads their cache entries)
clear_stale_package_caches()


def jit(**options: Any) -> Callable[[Callable[..., Any]], Any]:
    """numba.njit with a cache when numba can find a writable cache directory.

    numba caches next to the source file, else in its user-wide cache, or in
    ``NUMBA_CACHE_DIR`` if set; when it finds none, decorating with ``cache=True`` raises, and
    the function is compiled without a cache.

    Parameters
    ----------
    **options : Any
        Keyword options passed on to ``numba.njit`` (e.g. ``fastmath=True``).

    Returns
    -------
    callable
        A decorator that compiles the function it is given.
    """
    def wrap(fn: Callable[..., Any]) -> Any:
        try:
            return numba.njit(cache=True, **options)(fn)
        except RuntimeError:  # numba: "cannot cache function ...: no locator available"
            return numba.njit(cache=False, **options)(fn)
    return wrap


@jit(inline="always")
def magnet_term(d: float, alpha: float) -> float:
    """sign(d) |d|^-alpha (m^-alpha), d the distance from a magnet (m).

    A product for the paper's alpha = 4 (a third the cost of a power). Branch-free in the sign:
    ``a - c * magnet_term(d)`` is bit for bit ``a - c |d|^-alpha`` for d > 0 and
    ``a + c |d|^-alpha`` for d < 0.
    """
    if alpha == 4.0:
        d2 = d * d
        return math.copysign(1.0 / (d2 * d2), d)
    return math.copysign(abs(d) ** (-alpha), d)
