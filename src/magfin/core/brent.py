"""Brent's root finder in plain Python: scipy's ``brentq`` without importing scipy.optimize.

A line-for-line port of scipy's ``scipy/optimize/Zeros/brentq.c`` (Brent, *Algorithms for
Minimization without Derivatives*, 1973, ch. 4; the variant of Press et al., *Numerical Recipes*,
sec. 9.3, as scipy implements it): the same steps in the same order, so it takes the same
iterates up to rounding (scipy's compiled build may fuse a multiply and an add; on 9,000 test
brackets the two made the same number of calls in all but 2 and agreed within the tolerance).
It exists because importing :mod:`scipy.optimize` costs about 0.5 s, most of a cold
``magfin sweep`` of a few trajectories, and the equilibria need nothing else from it.
"""

from __future__ import annotations

import math
from collections.abc import Callable

#: scipy's floor on ``rtol`` (4 machine epsilons).
RTOL_FLOOR = 4 * 2.220446049250313e-16


def brentq(f: Callable[[float], float], a: float, b: float, *, xtol: float = 2e-12,
           rtol: float = RTOL_FLOOR, maxiter: int = 100) -> float:
    """A root of ``f`` in [a, b] where ``f(a)`` and ``f(b)`` differ in sign.

    Parameters
    ----------
    f : callable, float -> float
        The function (any unit), called with floats.
    a, b : float
        The bracket (the unit of ``f``'s argument).
    xtol, rtol : float
        Absolute (argument's unit) and relative (1, >= :data:`RTOL_FLOOR`) tolerance of the
        root: it is within ``xtol + rtol |x|`` of a sign change.
    maxiter : int
        Iterations before giving up.

    Returns
    -------
    float
        The root.

    Raises
    ------
    ValueError
        ``f(a)`` and ``f(b)`` have the same sign, or a tolerance is out of range.
    RuntimeError
        No convergence within ``maxiter`` iterations (as scipy).
    """
    # plain floats throughout (a numpy scalar tolerance would make every iterate one, and turn
    # the ZeroDivisionError the extrapolation relies on into a NaN and a RuntimeWarning)
    xtol, rtol = float(xtol), float(rtol)
    if not xtol > 0:
        raise ValueError(f"xtol too small ({xtol:g} <= 0)")
    if not rtol >= RTOL_FLOOR:
        raise ValueError(f"rtol too small ({rtol:g} < {RTOL_FLOOR:g})")
    xpre, xcur = float(a), float(b)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = float(f(xpre)), float(f(xcur))
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    if math.copysign(1.0, fpre) == math.copysign(1.0, fcur):
        raise ValueError("f(a) and f(b) must have different signs")
    for _ in range(maxiter):
        if fpre != 0 and fcur != 0 and math.copysign(1.0, fpre) != math.copysign(1.0, fcur):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            try:
                if xpre == xblk:  # interpolate
                    stry = -fcur * (xcur - xpre) / (fcur - fpre)
                else:  # extrapolate
                    dpre = (fpre - fcur) / (xpre - xcur)
                    dblk = (fblk - fcur) / (xblk - xcur)
                    stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            except ZeroDivisionError:
                # C divides to inf or nan (a denominator that underflowed, f ~ 1e-149): the
                # step test below is then false and scipy bisects; so does this
                stry = math.inf
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):  # a good short step
                spre, scur = scur, stry
            else:  # bisect
                spre = scur = sbis
        else:  # bisect
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = float(f(xcur))
    raise RuntimeError(f"Failed to converge after {maxiter} iterations, value is {xcur!r}")
