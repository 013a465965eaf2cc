"""The turning point of a smooth function between two samples of its value and its first two
derivatives: the quintic Hermite interpolant's extremum (the polish of a sampled orbit's
excursion in :mod:`magfin.dynamics.forced`).

On [t0, t0 + h] the interpolant matching x, x' and x'' at both ends is exact for quintics; for a
smooth x its error is at most h^6 max|x^(6)| / 46080 (the remainder x^(6)(xi) (t - t0)^3
(t - t0 - h)^3 / 6!, Burden & Faires, Numerical Analysis, sec. 3.4, largest at mid-interval).
"""

from __future__ import annotations

from collections.abc import Sequence

from magfin.core.brent import brentq


def quintic_extremum(h: float, x: Sequence[float], dx: Sequence[float],
                     ddx: Sequence[float]) -> float:
    """The interpolant's value where its derivative vanishes between the two samples.

    Parameters
    ----------
    h : float
        The samples' spacing (the unit of t), > 0.
    x, dx, ddx : sequence of two floats
        x, dx/dt and d2x/dt2 at t0 and t0 + h (x's unit, per unit of t, per unit of t^2); dx
        must change sign (or vanish) between them.

    Returns
    -------
    float
        x at the turning point (x's unit).
    """
    c1, c2 = h * dx[0], 0.5 * h * h * ddx[0]
    r0 = (x[1] - x[0]) - c1 - c2
    r1, r2 = h * dx[1] - c1 - 2 * c2, h * h * ddx[1] - 2 * c2
    c3, c4, c5 = 10 * r0 - 4 * r1 + 0.5 * r2, -15 * r0 + 7 * r1 - r2, 6 * r0 - 3 * r1 + 0.5 * r2
    s = brentq(lambda s: c1 + s * (2 * c2 + s * (3 * c3 + s * (4 * c4 + s * 5 * c5))),
               0.0, 1.0, xtol=1e-14)
    return x[0] + s * (c1 + s * (c2 + s * (c3 + s * (c4 + s * c5))))
