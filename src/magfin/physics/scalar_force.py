"""The power-law model at one state in plain floats: the conservative force's derivatives
(:func:`magfin.physics.model.force_derivative`'s scalar path) and the acceleration closure of
:func:`magfin.physics.model.scalar_acceleration`.

A continuation step asks for thousands of single points, where numpy's per-call cost is most of
the work; this is the array path's arithmetic, term by term in the same order with libm's pow,
so the same double (tests/test_model.py).
"""

from __future__ import annotations

import math
from collections.abc import Callable


def scalar_force_derivative(terms: tuple[tuple[float, float, float], ...], k: float,
                            x: float, order: int) -> float | None:
    """d^n/dx^n of F(x) = sum_i f_i(x) - k x at one position, as
    :meth:`magfin.physics.forcelaw.PowerLaw.force` computes each term.

    Parameters
    ----------
    terms : tuple of (float, float, float)
        (x_i m, c_i N m^alpha kg^-1, alpha_i) of each magnet term
        (:attr:`magfin.physics.model.Model.power_terms`).
    k : float, s^-2
        Spring constant per unit mass.
    x : float, m
        Position.
    order : int
        Derivative order n >= 0.

    Returns
    -------
    float or None
        The derivative (m s^-2 m^-n); None at a magnet (d = 0) or for a non-finite x, where the
        array path's inf and NaN follow numpy's rules.
    """
    out = 0.0
    sign_power = order + 1
    for p, c, alpha in terms:
        d = x - p
        if c == 0:
            continue  # the law's zeros
        if d == 0 or not math.isfinite(d):
            return None
        rising = math.prod(alpha + j for j in range(order))
        s = (1.0 if d > 0 else -1.0) ** sign_power
        out = out + (-c * (-1) ** order * rising) * s * abs(d) ** -(alpha + order)
    if order == 0:
        out = out - k * x
    elif order == 1:
        out = out - k
    return out


def power_law_acceleration(k: float, gamma: float, drag: float, alpha: float,
                           pairs: tuple[tuple[float, float], ...]
                           ) -> Callable[[float, float], float]:
    """``a(x, v) = -k x - sum_i c_i sign(x - x_i) |x - x_i|^-alpha - gamma v - drag |v| v`` with
    the constants bound (~0.3 us a call, no numpy).

    Parameters
    ----------
    k : float, s^-2
        Spring constant per unit mass.
    gamma : float, s^-1
        Linear damping per unit mass.
    drag : float, 1/m
        Quadratic drag per unit mass.
    alpha : float
        The power law's exponent.
    pairs : tuple of (float, float)
        (x_i m, c_i N m^alpha kg^-1) of each magnet of nonzero effective constant.

    Returns
    -------
    callable
        ``a(x m, v m/s) -> m s^-2``.
    """
    copysign = math.copysign

    def power_law(x: float, v: float) -> float:
        f = -k * x
        for p, c in pairs:
            d = x - p
            f -= c * copysign(abs(d) ** -alpha, d)
        f -= gamma * v
        return f - drag * abs(v) * v if drag else f  # a - 0.0 is a: the same bits, cheaper
    return power_law
