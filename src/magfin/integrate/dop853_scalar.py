"""One DOP853 step of a state (x, v) in plain Python floats: the step scipy's ``solve_ivp``
takes first, for loops that integrate many short intervals (a sampled controller holding its
force for one sample period), where building a solver per interval costs ten times the step.

The tableau is scipy's (:mod:`magfin.integrate.dop853_tableau`), the error norm that of
``scipy.integrate.DOP853._estimate_error_norm`` (Hairer, Norsett and Wanner, Solving Ordinary
Differential Equations I, II.10: the 5th- and 3rd-order estimates combined), so an accepted
step is the step ``solve_ivp(..., method="DOP853", first_step=h)`` accepts, up to the order of
the floating-point sums.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from magfin.integrate import dop853_tableau as _tab

_N = 12  # stages of the 8th-order step
_A = tuple(tuple(float(a) for a in _tab.A[s, :s]) for s in range(_N))
_B = tuple(float(b) for b in _tab.B)
_E3 = tuple(float(e) for e in _tab.E3)
_E5 = tuple(float(e) for e in _tab.E5)


def dop853_step(accel: Callable[[float, float], float], x: float, v: float, h: float,
                rtol: float, atol_x: float, atol_v: float) -> tuple[float, float, float]:
    """One step of x' = v, v' = accel(x, v) from (x, v) over h, and its error norm.

    Parameters
    ----------
    accel : callable
        (x, v) -> acceleration (m s^-2), plain floats (e.g.
        :func:`magfin.physics.scalar_rhs.scalar_acceleration` plus a held force).
    x, v : float
        The state (m, m/s).
    h : float, s
        The step (s), > 0.
    rtol : float
        Relative tolerance (-).
    atol_x, atol_v : float
        Absolute tolerances of x (m) and v (m/s).

    Returns
    -------
    (float, float, float)
        x and v after the step (m, m/s) and scipy's error norm (-): the step is accepted where
        it is below 1.
    """
    kx = [0.0] * (_N + 1)
    kv = [0.0] * (_N + 1)
    kx[0], kv[0] = v, accel(x, v)
    for s in range(1, _N):
        row = _A[s]
        xs = x + h * sum(a * k for a, k in zip(row, kx, strict=False) if a)
        vs = v + h * sum(a * k for a, k in zip(row, kv, strict=False) if a)
        kx[s], kv[s] = vs, accel(xs, vs)
    xn = x + h * sum(b * k for b, k in zip(_B, kx, strict=False) if b)
    vn = v + h * sum(b * k for b, k in zip(_B, kv, strict=False) if b)
    kx[_N], kv[_N] = vn, accel(xn, vn)
    sx = atol_x + max(abs(x), abs(xn)) * rtol
    sv = atol_v + max(abs(v), abs(vn)) * rtol
    e5x = sum(e * k for e, k in zip(_E5, kx, strict=True)) / sx
    e5v = sum(e * k for e, k in zip(_E5, kv, strict=True)) / sv
    e3x = sum(e * k for e, k in zip(_E3, kx, strict=True)) / sx
    e3v = sum(e * k for e, k in zip(_E3, kv, strict=True)) / sv
    n5, n3 = e5x * e5x + e5v * e5v, e3x * e3x + e3v * e3v
    if n5 == 0 and n3 == 0:
        return xn, vn, 0.0
    return xn, vn, abs(h) * n5 / math.sqrt((n5 + 0.01 * n3) * 2)
